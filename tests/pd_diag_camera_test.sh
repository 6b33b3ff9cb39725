#!/usr/bin/env bash
# pd-diag camera list/info/grab on the simulated elbow camera (this host has no V4L2 devices;
# the V4L2 backend itself is tested against vivid in the QEMU guest), and their errors.
set -uo pipefail
diag=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/diag_expect.sh"

out=$("$diag" camera list 2>/dev/null) || fail "list failed"
grep -q "^sim .* simulated elbow camera .* RGB3" <<<"$out" || fail "list: no simulated camera: $out"
"$diag" camera info sim | grep -q "RGB3 640x480 at 30 Hz, fx " || fail "info sim"

out=$("$diag" camera grab sim -n 3 --out "$tmp/frames") || fail "grab sim"
[[ $(grep -c "seq [0-9]* 640x480" <<<"$out") -eq 3 ]] || fail "grab: three frames expected: $out"
for k in 0 1 2; do
  f="$tmp/frames/frame_0000$k.png"
  [[ -s $f ]] || fail "grab: $f missing"
  # PNG signature, then IHDR's width and height (big-endian) at bytes 16-23.
  [[ $(od -An -tx1 -N8 "$f" | tr -d ' \n') == 89504e470d0a1a0a ]] || fail "grab: $f is not a PNG"
  [[ $(od -An -tu1 -j16 -N8 "$f" | tr -s ' ' | sed 's/^ //') == "0 0 2 128 0 0 1 224" ]] || fail "grab: $f is not 640x480"
done
"$diag" camera grab sim -n 1 --size 320x240 --out "$tmp/small" | grep -q "320x240" || fail "grab --size"

expect_rc 1 "/dev/video77: open: No such file or directory" camera grab /dev/video77 -n 1 --out "$tmp/x"
expect_rc 1 "/dev/null: VIDIOC_QUERYCAP" camera info /dev/null
expect_rc 2 "-n: 0 is outside" camera grab sim -n 0 --out "$tmp/x"
expect_rc 2 "--out" camera grab sim -n 1
expect_rc 2 "expected DEVICE" camera info
expect_rc 2 "unknown command" camera snap
echo "pd-diag camera: all good"
