#!/usr/bin/env bash
# The two-site soak (not run in CI): pd-remote and pd-console on loopback for a long run with
# loss, jitter, link cuts and console kills; memory and descriptors sampled; exit 1 naming why.
#   tests/soak/soak.sh --bin build/bin --minutes 30 --out soak-out
#   tests/soak/soak.sh --bin build/bin --minutes 4 --flap-every 40 --kill-every 120 --out soak-short
# tests/soak/soak.sh --help lists every parameter; tests/soak/README.md says how to read the result.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
py="$(command -v python3 || true)"
[ -n "$py" ] || { echo "soak: python3 is needed" >&2; exit 2; }
exec "$py" "$here/soak.py" "$@"
