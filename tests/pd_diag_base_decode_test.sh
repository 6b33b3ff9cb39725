#!/usr/bin/env bash
# pd-diag base decode: candump lines of the Segway RMP's bus -> each message in SI units, as
# can decode does the pucks'; what is no RMP message is named on stderr and the exit is 1; a
# wrong --model is a usage error.
set -euo pipefail
diag=$1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
fail() { echo "base decode: $*"; exit 1; }
# Frames of a logged RMP (Orca's CAN log, as firmware_iface's golden vectors), a command, a
# DROPCOUNT note.
cat > "$out/base.log" <<'LOG'
(1700000000.000000) can1 401#0007000200020008
(1700000000.010000) can1 403#BF8FFFFF8F09FFFF
DROPCOUNT: dropped 2 CAN frames on 'can1' socket (total drops 2)
(1700000000.020000) can1 406#00010000018D0130
LOG
"$diag" base decode < "$out/base.log" > "$out/base.txt" || fail "a good log exited $?"
[[ $(wc -l < "$out/base.txt") -eq 4 ]] || fail "not a line out per line in: $(cat "$out/base.txt")"
grep -q "can1 401  RMP -> host: attitude: pitch 0.897 deg" "$out/base.txt" || fail "attitude: $(cat "$out/base.txt")"
grep -q "wheel travel: left -0.4967 m, right -0.8707 m" "$out/base.txt" || fail "wheel travel (rmp200 factors)"
grep -q "UI battery 6.36 V, base battery 76.00 V" "$out/base.txt" || fail "power"
grep -qx "DROPCOUNT: dropped 2 CAN frames on 'can1' socket (total drops 2)" "$out/base.txt" || fail "DROPCOUNT not passed"
# The model's scale factors apply: an RMP 100 counts 40181 per metre, not 33215.
"$diag" base decode --json --model rmp100 < "$out/base.log" > "$out/base.json" || fail "json exited $?"
grep -q '"kind":"wheel_travel","model":"rmp100","left_m":-0.41' "$out/base.json" || fail "json: $(cat "$out/base.json")"
grep -q '"time":1700000000.000000,"interface":"can1","id":"0x401"' "$out/base.json" || fail "json context"
# Not RMP traffic: named by line, exit 1, the good lines still decoded.
printf '(1.000000) can1 401#0007000200020008\n(1.000001) can1 777#00\n' > "$out/mixed.log"
if "$diag" base decode < "$out/mixed.log" > "$out/mixed.txt" 2> "$out/mixed.err"; then fail "a bad frame was accepted"; fi
grep -q "line 2:" "$out/mixed.err" || fail "the bad line is not named: $(cat "$out/mixed.err")"
[[ $(wc -l < "$out/mixed.txt") -eq 1 ]] || fail "the good line was lost"
# Usage errors.
set +e
"$diag" base decode --model rmp9 < /dev/null 2> "$out/model.err"; rc=$?
set -e
[[ $rc -eq 2 ]] && grep -q -- "--model: 'rmp9'" "$out/model.err" || fail "--model rmp9: rc $rc, $(cat "$out/model.err")"
echo "pd-diag base decode: ok"
