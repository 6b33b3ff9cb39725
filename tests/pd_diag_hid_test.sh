#!/usr/bin/env bash
# pd-diag hid list/descriptor/dump/record/replay on the simulated bench (the same commands as
# on the real devices), and their errors: usage exits 2 naming the argument, runtime failures 1.
set -uo pipefail
diag=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/diag_expect.sh"

out=$("$diag" hid list --backend sim) || fail "list failed"
[[ $(wc -l <<<"$out") -eq 3 ]] || fail "list: three devices expected: $out"
grep -q "^1209:0001  serial PD-SIM-0001 .* usage ff00:0001" <<<"$out" || fail "list: no bridge: $out"
grep -q "^046d:c626 .* usage 0001:0008" <<<"$out" || fail "list: no SpaceNavigator: $out"
[[ $("$diag" hid list --backend sim --json | grep -c '"vendor_id":"256f","product_id":"c635","serial":"SMC0042"') -eq 1 ]] \
  || fail "list --json"

# The descriptor: items with offsets, fields with their bit positions.
out=$("$diag" hid descriptor 1209:0001 --backend sim) || fail "descriptor failed"
grep -q "^  0000  06 00 FF        Usage Page (Vendor 0xFF00)" <<<"$out" || fail "descriptor: first item: $out"
grep -q "input   report 1   bits   32+6x32  data var abs       logical -2147483648..2147483647  encoder1" <<<"$out" \
  || fail "descriptor: encoders: $out"
grep -q "output  report 2   bits    0+3x16  data var abs       logical -3300..3300 unit cm g s^-2 e2  force1 force2 force3" \
  <<<"$out" || fail "descriptor: forces: $out"
"$diag" hid descriptor 256f:c635 --backend sim --json | grep -q '"kind":"input","report_id":1,"bit_offset":0,"bit_size":16,"count":6,"usages":\["X","Y","Z","Rx","Ry","Rz"\]' \
  || fail "descriptor --json: combined SpaceMouse axes"
# From a file: hex text (as usbhid-dump prints it) or raw bytes.
printf '05 01 09 02 A1 01 09 01 A1 00 05 09 19 01 29 03 15 00 25 01 95 03 75 01 81 02 95 01 75 05 81 01\n05 01 09 30 09 31 15 81 25 7F 75 08 95 02 81 06 C0 C0\n' > "$tmp/mouse.hex"
out=$("$diag" hid descriptor --file "$tmp/mouse.hex") || fail "descriptor --file"
grep -q "bits    8+2x8   data var rel       logical -127..127  X Y" <<<"$out" || fail "descriptor --file: X Y: $out"
printf "$(tr -d ' \n' < "$tmp/mouse.hex" | sed 's/../\\x&/g')" > "$tmp/mouse.bin"
[[ $(stat -c %s "$tmp/mouse.bin") -eq 50 ]] || fail "the raw descriptor file is not 50 bytes"
"$diag" hid descriptor --file "$tmp/mouse.bin" | grep -q "X Y" || fail "descriptor --file raw"
printf '05 01 A1 01 C0 C0\n' > "$tmp/bad.hex"
expect_rc 1 "byte 5: End Collection without an open Collection" hid descriptor --file "$tmp/bad.hex"
expect_rc 1 "cannot read" hid descriptor --file "$tmp/none"

# dump: reports decoded through the device's own descriptor, one a line.
out=$("$diag" hid dump 1209:0001 --backend sim --count 3) || fail "dump bridge"
[[ $(wc -l <<<"$out") -eq 3 ]] || fail "dump --count 3: $out"
grep -q "^(0.002000) report 1: sequence=2 status.homed=1 .* Button 3=1 encoder1=1000 encoder2=-2000" <<<"$out" \
  || fail "dump: bridge fields: $out"
out=$("$diag" hid dump 046d:c626 --backend sim --count 2) || fail "dump SpaceNavigator"
grep -q "^(0.152000) report 1: X=245 Y=0 Z=40$" <<<"$out" || fail "dump: split translation: $out"
grep -q "^(0.152000) report 2: Rx=0 Ry=0 Rz=-98$" <<<"$out" || fail "dump: split rotation: $out"
out=$("$diag" hid dump 046d:c626 --backend sim --count 50 --master) || fail "dump --master"
grep -q "rate v +0.8" <<<"$out" || fail "dump --master: no deflection: $out"
# A per-device mapping: vx from -X.
echo '{"devices": {"046d:c626": {"axes": {"vx": "-X"}, "dead_band": 0}}}' > "$tmp/master.json"
out=$("$diag" hid dump 046d:c626 --backend sim --count 1 --master --master-config "$tmp/master.json") || fail "--master-config"
grep -q "rate v -0.700 " <<<"$out" || fail "--master-config: $out"
echo '{"devices": {"046d:c626": {"axes": {"vq": "-X"}}}}' > "$tmp/bad.json"
expect_rc 1 "devices.046d:c626.axes.vq: unknown axis" hid dump 046d:c626 --backend sim --master --master-config "$tmp/bad.json"

# record, then replay: the same lines as the live dump.
"$diag" hid record 046d:c626 --backend sim --count 60 --out "$tmp/sm.rec" 2>/dev/null || fail "record"
[[ ! -e $tmp/sm.rec.partial ]] || fail "record left its partial file"
"$diag" hid dump 046d:c626 --backend sim --count 60 > "$tmp/live.txt"
"$diag" hid replay "$tmp/sm.rec" > "$tmp/replayed.txt" || fail "replay"
diff -q "$tmp/live.txt" "$tmp/replayed.txt" >/dev/null || fail "replay differs from the live dump"
"$diag" hid record 1209:0001 --backend sim --count 100 --out "$tmp/ph.rec" 2>/dev/null || fail "record bridge"
"$diag" hid replay "$tmp/ph.rec" --master --json | tail -1 | grep -q '"sequence":99,.*"homed":true' || fail "replay --master"
head -3 "$tmp/ph.rec" > "$tmp/cut.rec"
echo "(0.000000) 01ZZ" >> "$tmp/cut.rec"
expect_rc 1 "line 4: report" hid replay "$tmp/cut.rec"

# To the kernel: this host has no uhid (the QEMU guest tests that path); the message says so.
if [[ ! -e /dev/uhid ]]; then expect_rc 1 "/dev/uhid: open" hid replay "$tmp/sm.rec" --uhid; fi
expect_rc 2 "--uhid: plays to the kernel" hid replay "$tmp/sm.rec" --uhid --master

expect_rc 2 "unknown command" hid frob
expect_rc 2 "--backend" hid list --backend usb
expect_rc 2 "expected DEVICE" hid dump --backend sim
expect_rc 2 "DEVICE" hid dump 12:34 --backend sim
expect_rc 2 "--count" hid dump 1209:0001 --backend sim --count 0
expect_rc 2 "--out" hid record 1209:0001 --backend sim
expect_rc 2 "--master-config: needs --master" hid dump 1209:0001 --backend sim --master-config x
expect_rc 1 "no such device" hid dump 9999:0001 --backend sim
echo "pd-diag hid: all good"
