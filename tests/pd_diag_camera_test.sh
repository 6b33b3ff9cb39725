#!/usr/bin/env bash
# pd-diag camera list/info/grab on the simulated elbow camera (this host has no V4L2 devices;
# the V4L2 backend itself is tested against vivid in the QEMU guest), and their errors.
set -uo pipefail
diag=$1 make_chessboards=$2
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

# Calibration on chessboards rendered through the elbow camera's known lens (fx 522, fy 521,
# cx 322.3, cy 237.6), with a blank image among them; hand-eye on pose pairs of a known mount.
"$make_chessboards" "$tmp/cal" || fail "make_chessboards"
cp "$tmp/frames/frame_00000.png" "$tmp/cal/scene.png"   # a view with no board in it
out=$("$diag" camera calibrate --pattern chessboard:9x6 --square 0.025 --out "$tmp/cam.yml" "$tmp"/cal/*.png) \
  || fail "calibrate: $out"
grep -q "scene.png: rejected (no 9x6 board found)" <<<"$out" || fail "calibrate: the scene view was not rejected: $out"
grep -q "^6 of 7 views, RMS reprojection error 0\.[0-2]" <<<"$out" || fail "calibrate: RMS: $out"
grep -qE "^fx 52[0-4]\.[0-9]+ fy 5(19|2[0-3])\.[0-9]+ cx 32[0-4]\.[0-9]+ cy 23[6-9]\.[0-9]+" <<<"$out" || fail "calibrate: intrinsics: $out"
grep -q "camera_matrix" "$tmp/cam.yml" && grep -q "distortion_coefficients" "$tmp/cam.yml" || fail "calibrate: YAML keys"
out=$("$diag" camera handeye "$tmp/cal/pairs.txt") || fail "handeye: $out"
grep -q "^T_elbow_camera: t 0.0300[0-9] -0.0500[0-9] 0.1200[0-9] m  rotation vector 0.1000[0-9]* -1.6000[0-9]* 0.0500" <<<"$out" \
  || fail "handeye: $out"
echo "1 2 3" > "$tmp/bad.txt"
expect_rc 1 "bad.txt: line 1: expected 12 numbers" camera handeye "$tmp/bad.txt"
expect_rc 1 "found in 0 of 1 images" camera calibrate --pattern chessboard:9x6 --square 0.025 --out "$tmp/x.yml" "$tmp/cal/scene.png"
expect_rc 2 "--pattern" camera calibrate --square 0.025 --out "$tmp/x.yml" "$tmp/cal/scene.png"
expect_rc 2 "chessboard:COLSxROWS" camera calibrate --pattern chessboard:9 --square 0.025 --out "$tmp/x.yml" "$tmp/cal/scene.png"
expect_rc 1 "not an image" camera calibrate --pattern chessboard:9x6 --square 0.025 --out "$tmp/x.yml" "$tmp/cal/pairs.txt"

expect_rc 1 "/dev/video77: open: No such file or directory" camera grab /dev/video77 -n 1 --out "$tmp/x"
expect_rc 1 "/dev/null: VIDIOC_QUERYCAP" camera info /dev/null
expect_rc 2 "-n: 0 is outside" camera grab sim -n 0 --out "$tmp/x"
expect_rc 2 "--out" camera grab sim -n 1
expect_rc 2 "expected DEVICE" camera info
expect_rc 1 "not a /dev/videoN node" camera udev-rule /dev/null
expect_rc 2 "unknown command" camera snap
echo "pd-diag camera: all good"
