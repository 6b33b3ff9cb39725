#!/usr/bin/env bash
# pd-sim, run as a program: exit 0, metrics.json with the contract's keys, frames written;
# a run too short for any frame to arrive writes null figures, not zeros; a failed run
# leaves no stale metrics.json behind.
set -euo pipefail
sim=$1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
check_keys() {
  python3 - "$1" "$2" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
for k in ("duration_s", "delay_s", "frames", "modes", "timing"):
    assert k in m, k
for mode in ("delayed", "plane", "structure", "model", "shown"):
    for k in ("psnr_db", "ssim", "psnr_db_moving", "ssim_moving"):
        assert k in m["modes"][mode], (mode, k)
for k in ("predict_ms_p50", "predict_ms_p99", "render_ms_p50", "render_ms_p99"):
    assert k in m["timing"], k
for mode in ("delayed", "plane", "structure", "model"):
    assert mode in m["mode_share"], mode
    assert mode in m["timing"]["render_ms_p50"] and mode in m["timing"]["render_ms_p99"], mode
assert abs(sum(m["mode_share"].values()) - (1.0 if m["frames"] else 0.0)) < 1e-9, m["mode_share"]
for k in ("ate_cm", "point_err_cm", "points", "keyframes", "tracking_ms_p50", "tracking_ms_p99", "lost_frames",
          "mesh_facets"):
    assert k in m["recon"], k
if sys.argv[2] == "empty":
    assert m["frames"] == 0 and m["modes"]["plane"]["psnr_db"] is None, m["modes"]
else:
    assert m["frames"] > 20 and m["modes"]["plane"]["psnr_db"] > 10, m
PY
}
"$sim" --duration 1.5 --out "$out/run" > "$out/stdout" 2> "$out/stderr"
check_keys "$out/run/metrics.json" full
ls "$out"/run/frames/frame_*.png > /dev/null
grep -q "wrote $out/run/metrics.json" "$out/stdout"
"$sim" --duration 0.1 --out "$out/run" > /dev/null 2>&1
check_keys "$out/run/metrics.json" empty
if ls "$out"/run/frames/frame_*.png > /dev/null 2>&1; then echo "stale frames kept"; exit 1; fi
# A failing run (home pose outside the arm) exits 1 and leaves no metrics.json.
echo '{"arm": {"home": {"eye_m": [0, 0, 2.5]}}}' > "$out/bad.json"
set +e
"$sim" --config "$out/bad.json" --duration 0.5 --out "$out/run" > /dev/null 2> "$out/err"
rc=$?
set -e
[[ $rc -eq 1 ]] || { echo "bad home: exit $rc, expected 1"; exit 1; }
grep -q "arm.home" "$out/err"
[[ ! -e "$out/run/metrics.json" ]] || { echo "stale metrics.json kept after a failed run"; exit 1; }
echo "pd-sim metrics contract: ok"
