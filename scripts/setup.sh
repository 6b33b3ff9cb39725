#!/usr/bin/env bash
# One-stop set-up on a fresh Debian 12 machine (as root, or a user with sudo):
#   scripts/setup.sh sim    install packages, build, run pd-sim with its defaults (writes pd-sim-out/)
#   scripts/setup.sh test   install packages, build, run every test, then the sanitizer stages
#                           (scripts/sanitize.sh asan, then tsan) (CI runs this)
#   scripts/setup.sh window install packages, build, open the operator's window on the mock rig
#                           (pd-remote and pd-console --window; needs a desktop: DISPLAY set)
#   scripts/setup.sh deps   install packages only
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git
  libeigen3-dev libopencv-dev libprotobuf-dev protobuf-compiler libfmt-dev nlohmann-json3-dev
  libegl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri
  libgtest-dev libgmock-dev libbenchmark-dev
  clang-19 libclang-rt-19-dev
  libcgal-dev
  libhidapi-dev
  libturbojpeg0-dev
  libzmq3-dev cppzmq-dev
  libceres-dev zlib1g-dev
  qemu-system-x86 busybox-static kmod cpio iproute2
  libglfw3-dev libimgui-dev
  xvfb xdotool imagemagick
)

as_root() { if [[ $(id -u) -eq 0 ]]; then "$@"; else sudo "$@"; fi; }

install_deps() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    echo "setup: installing ${missing[*]}"
    as_root apt-get update -qq
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
}

build() {
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
  # Two cores, 24 GiB: two jobs at a time.
  cmake --build build -j "${PD_JOBS:-2}"
}

case "${1:-}" in
  deps) install_deps ;;
  sim)
    install_deps
    build
    build/bin/pd-sim   # its defaults: the standard 10 s run, output in pd-sim-out/
    ;;
  test)
    install_deps
    build
    ctest --test-dir build --output-on-failure -j "${PD_JOBS:-2}"
    # The sanitizer stages, each in its own build folder (build-asan, build-tsan; docs/testing.md).
    bash scripts/sanitize.sh asan
    bash scripts/sanitize.sh tsan
    ;;
  window)
    if [[ -z "${DISPLAY:-}" && -z "${WAYLAND_DISPLAY:-}" ]]; then
      echo "setup: window: no desktop here (DISPLAY is not set); run it from a desktop session, or under" >&2
      echo "       'xvfb-run -s \"-screen 0 1280x1024x24\" scripts/setup.sh window' to try it headless" >&2
      exit 1
    fi
    install_deps
    build
    scripts/mock-rig-window.sh
    ;;
  *)
    echo "usage: scripts/setup.sh sim|test|window|deps" >&2
    exit 2
    ;;
esac
