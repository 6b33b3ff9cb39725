#!/usr/bin/env bash
# pd-sim --can-log writes the simulated bus in candump -L format; pd-diag can decode must
# decode every line of it, and must name the line of anything that is not puck traffic.
set -euo pipefail
sim=$1 diag=$2
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$sim" --duration 0.3 --can-log --out "$out" > /dev/null 2>&1
lines=$(wc -l < "$out/can.log")
(( lines > 500 )) || { echo "can.log has only $lines lines"; exit 1; }
"$diag" can decode < "$out/can.log" > "$out/decoded.txt"
[[ $(wc -l < "$out/decoded.txt") -eq $lines ]] || { echo "decoded line count differs"; exit 1; }
grep -q "host -> puck 1: SET STAT = 2" "$out/decoded.txt" || { echo "no wake of puck 1"; exit 1; }
grep -q "host -> group 4: SET MODE = 2" "$out/decoded.txt" || { echo "no torque mode"; exit 1; }
grep -q "puck 6 -> group 3: position" "$out/decoded.txt" || { echo "no position from puck 6"; exit 1; }
"$diag" can decode --json < "$out/can.log" > "$out/decoded.json"
# Discovery comes first: GET STAT to puck 1.
head -1 "$out/decoded.json" | grep -q '"to":1,"group":false,"kind":"get","property":"STAT"' || { echo "json: $(head -1 "$out/decoded.json")"; exit 1; }
grep -q '"kind":"set","property":"STAT","property_id":5,"value":2' "$out/decoded.json" || { echo "json: no wake"; exit 1; }
# Garbage: exit 1, the line named on stderr, the good lines still decoded.
printf '(0.000000) can0 003#850002000000\nnot a candump line\n(0.000001) can0 404#30\n' > "$out/mixed.log"
if "$diag" can decode < "$out/mixed.log" > "$out/mixed.txt" 2> "$out/mixed.err"; then
  echo "garbage was accepted"; exit 1
fi
grep -q "line 2:" "$out/mixed.err" || { echo "bad line not named"; cat "$out/mixed.err"; exit 1; }
[[ $(wc -l < "$out/mixed.txt") -eq 2 ]] || { echo "good lines lost"; exit 1; }
# What can-utils writes besides classic frames: CAN FD lines are read and said to be no puck
# traffic, candump -d's DROPCOUNT and '#' lines pass through, and none of it is an error.
printf '%s\n' "DROPCOUNT: dropped 3 CAN frames on 'can0' socket (total drops 3)" '(0.000001) can0 123##1AABB' \
  '# a note' '(0.000002) can0 003#850002000000' > "$out/canutils.log"
"$diag" can decode < "$out/canutils.log" > "$out/canutils.txt" 2> "$out/canutils.err" || { echo "can-utils lines refused"; cat "$out/canutils.err"; exit 1; }
grep -qx "DROPCOUNT: dropped 3 CAN frames on 'can0' socket (total drops 3)" "$out/canutils.txt" || { echo "DROPCOUNT not passed through"; exit 1; }
grep -q "123  CAN FD frame, 2 bytes, bit-rate switch: not puck traffic" "$out/canutils.txt" || { echo "CAN FD line not shown"; cat "$out/canutils.txt"; exit 1; }
grep -qx "# a note" "$out/canutils.txt" || { echo "comment not passed through"; exit 1; }
"$diag" can decode --json < "$out/canutils.log" > "$out/canutils.json" 2>/dev/null
grep -q '"kind":"canfd"' "$out/canutils.json" || { echo "json: no canfd"; exit 1; }
# Not a log at all: stopped at once with the line named, not read until memory runs out.
if timeout 20 "$diag" can decode < /dev/zero > /dev/null 2> "$out/zero.err"; then echo "/dev/zero accepted"; exit 1; fi
grep -q "line 1: longer than 1024 characters: the input is not a candump log" "$out/zero.err" || { echo "/dev/zero: $(cat "$out/zero.err")"; exit 1; }
echo "pd-diag can decode: $lines lines decoded"
