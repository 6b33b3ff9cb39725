#!/usr/bin/env bash
# pd-diag can dump/send and wam probe/get/set, on the simulated WAM (the same commands as on
# the real bus), and their errors: usage exits 2 naming the argument, runtime failures 1.
set -uo pipefail
diag=$1
source "$(dirname "$0")/diag_expect.sh"

out=$("$diag" wam probe --bus sim) || fail "probe failed"
[[ $(grep -c "RESET (monitor firmware)" <<<"$out") -eq 4 ]] || fail "probe: four pucks in RESET expected: $out"
grep -q "^ 10 safety .* READY" <<<"$out" || fail "probe: no safety puck: $out"
[[ $("$diag" wam probe --bus sim:wam7 --json | grep -c '"stat":"RESET"') -eq 7 ]] || fail "probe --json wam7"

[[ $("$diag" wam get --bus sim 10 VL2) == "10 VL2 = 0" ]] || fail "get VL2"
[[ $("$diag" wam set --bus sim 10 VL2 4096) == "10 VL2 = 4096" ]] || fail "set VL2"
expect_rc 1 "has no property P" wam get --bus sim 3 P       # asleep: the monitor has no P
expect_rc 2 "refused" wam set --bus sim 3 T 100
expect_rc 2 "refused" wam set --bus sim 10 ZERO 1
expect_rc 2 "refused" wam set --bus sim 10 VL2 0
expect_rc 2 "refused" wam set --bus sim 2 PIDX 3
expect_rc 2 "BOGUS" wam get --bus sim 3 BOGUS
expect_rc 2 "ID" wam get --bus sim 40 STAT
expect_rc 2 "expected ID PROP" wam get --bus sim 3
expect_rc 2 "--bus" wam probe
expect_rc 2 "tcp:x" can dump --bus tcp:x
expect_rc 1 "can0" can dump --bus socketcan:can0 --count 1
expect_rc 2 "--count" can dump --bus sim --count zero
expect_rc 2 "ID#DATA" can send --bus sim 12345

reply=$("$diag" can send --bus sim 003#05) || fail "send"
grep -q "sim0 466#850000000000 R" <<<"$reply" || fail "send: no STAT reply from puck 3: $reply"

# A healthy bus: discovery, wake, configuration, then the 500 Hz cycle; every line decodes.
"$diag" can dump --bus sim --duration 1.3 > "${TMPDIR:-/tmp}/pd_diag_dump.$$" || fail "dump"
trap 'rm -f "${TMPDIR:-/tmp}/pd_diag_dump.$$"' EXIT
decoded=$("$diag" can decode < "${TMPDIR:-/tmp}/pd_diag_dump.$$") || fail "dump does not decode"
grep -q "host -> safety puck: SET VL2 = 6144" <<<"$decoded" || fail "no safety limit set"
grep -q "host -> group 4: SET MODE = 2" <<<"$decoded" || fail "no torque mode"
[[ $(grep -c "puck 4 -> group 3: position" <<<"$decoded") -gt 50 ]] || fail "too few cycles"
grep -q "host -> group 1: torques" <<<"$decoded" || fail "no torques"
[[ $("$diag" can dump --bus sim --count 7 | wc -l) -eq 7 ]] || fail "--count"
echo "pd-diag wam and can on the simulated bus: ok"
