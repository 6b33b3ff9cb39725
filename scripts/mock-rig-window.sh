#!/usr/bin/env bash
# The operator's window on the mock rig: pd-remote (the simulated arm, camera and
# reconstruction) and pd-console --window joined over loopback with a 300 ms round trip, as
# on the real link. Closing the window (or Esc) ends both. Extra arguments go to pd-console
# (e.g. --fullscreen, --trial, --window-size 1280x960); PD_SIZE=1280x720 sets the camera's
# (and so the view's) size on both.
set -euo pipefail
cd "$(dirname "$0")/.."
keys=${PD_KEYS:-keys}
mkdir -p "$keys"
for who in remote console; do
  [[ -f "$keys/$who.key" ]] || build/bin/pd-diag keygen "$keys/$who"
done
# Two programs rendering on llvmpipe: each in its own thread rather than fighting over the cores.
export LP_NUM_THREADS=${LP_NUM_THREADS:-0}
port=${PD_PORT:-5570}
build/bin/pd-remote --key "$keys/remote.key" --allow "$keys/console.pub" --listen "tcp://127.0.0.1:$port" \
  --add-delay 0.15 --size "${PD_SIZE:-640x480}" &
remote=$!
trap 'kill $remote 2>/dev/null; wait $remote 2>/dev/null || true' EXIT
build/bin/pd-console --key "$keys/console.key" --server-key "$keys/remote.pub" --connect "tcp://127.0.0.1:$port" \
  --add-delay 0.15 --size "${PD_SIZE:-640x480}" --window --out pd-console-out "$@"
