#!/usr/bin/env bash
# Runs test binaries inside a QEMU guest on Debian's own kernel, which has the modules the
# host kernel lacks (vcan, uhid and vivid here): fetches the kernel package through apt (cached in the build
# folder), builds an initramfs (busybox, the CAN, HID and video modules, the binaries and the libraries
# ldd lists), boots it with TCG, streams the guest's console, and exits with the guests'
# tests' status. A guest that hangs is killed after a bound; anything missing fails loudly.
#   tests/kernel/run_vm.sh BUILD_DIR TIMEOUT_S [tool:PROGRAM]... [data:DIR]... TEST_BINARY...
# tool:PROGRAM goes to the guest's /tools (with its libraries) for the tests to run; it is not
# itself a test. data:DIR is copied to the guest's /data/NAME (NAME: the folder's own name), for
# the tests to read. The tools no one here wrote, the oracles (can-utils' candump, cansend and cangen;
# v4l-utils' v4l2-ctl), come from Debian's packages, fetched and unpacked like the kernel and
# put in /tools too. At the end the guests' gtest results are summed up in CTest's words.
set -euo pipefail
build=$(realpath "$1") bound=$2
shift 2
work="$build/kernel"
mkdir -p "$work"
need() { command -v "$1" >/dev/null || { echo "run_vm: $1 not found (scripts/setup.sh deps installs it)"; exit 1; }; }
for t in qemu-system-x86_64 busybox cpio depmod modprobe apt-cache apt-get dpkg gzip strip; do need "$t"; done

# The kernel and the base archive are shared by concurrent runs: built once, under a lock.
exec 9>"$work/.lock"
flock 9
# The kernel: the version Debian's linux-image-amd64 points at, unpacked once.
pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
[[ -n $pkg ]] || { echo "run_vm: apt knows no linux-image-amd64 (apt-get update?)"; exit 1; }
ver=${pkg#linux-image-}
kdir="$work/$ver"
if [[ ! -f $kdir/boot/vmlinuz-$ver ]]; then
  echo "run_vm: fetching $pkg"
  rm -rf "$kdir" "$work"/*.deb
  (cd "$work" && apt-get download "$pkg" 2>&1 | grep -v "^W: Download is performed unsandboxed" || true)
  deb=$(ls "$work"/"$pkg"_*.deb 2>/dev/null | head -1)
  [[ -n $deb ]] || { echo "run_vm: could not download $pkg"; exit 1; }
  dpkg -x "$deb" "$kdir"
  depmod -b "$kdir" "$ver"
  rm -f "$deb"
fi

# The base archive: busybox and the modules in load order (cached with the kernel, per list).
modules=(vcan can-raw uhid hid-generic vivid)
base="$kdir/base-$(echo "${modules[*]}" | md5sum | cut -c1-8).cpio.gz"
if [[ ! -f $base ]]; then
  root=$(mktemp -d)
  mkdir -p "$root"/{bin,proc,sys,dev,tmp,modules}
  cp "$(command -v busybox)" "$root/bin/busybox"
  : > "$root/modules.order"
  # One module a call: modprobe takes further words as the first one's parameters.
  for m in $(for mod in "${modules[@]}"; do modprobe -d "$kdir" -S "$ver" --show-depends "$mod"; done |
             awk '/^insmod/ {print $2}'); do
    name=$(basename "$m")
    [[ -f $root/modules/$name ]] && continue
    cp "$m" "$root/modules/$name"
    echo "modules/$name" >> "$root/modules.order"
  done
  (cd "$root" && find . | cpio -o -H newc --quiet | gzip -1) > "$base"
  rm -rf "$root"
fi

# The oracles' packages, unpacked once (per package version) beside the kernel.
oracle_pkgs=(can-utils v4l-utils libv4l-0 libv4lconvert0)
oracle_bins=(usr/bin/candump usr/bin/cansend usr/bin/cangen usr/bin/v4l2-ctl)
versions=$(for p in "${oracle_pkgs[@]}"; do apt-cache policy "$p" | awk '/Candidate:/ {print $2}'; done | tr '\n' ' ')
oracles="$work/oracles-$(echo "${oracle_pkgs[*]} $versions" | md5sum | cut -c1-8)"
if [[ ! -x $oracles/usr/bin/v4l2-ctl ]]; then
  echo "run_vm: fetching ${oracle_pkgs[*]} for the guest"
  rm -rf "$oracles" && mkdir -p "$oracles/debs"
  (cd "$oracles/debs" && apt-get download "${oracle_pkgs[@]}" 2>&1 | grep -v "^W: Download is performed unsandboxed" || true)
  for p in "${oracle_pkgs[@]}"; do
    deb=$(ls "$oracles/debs/${p}"_*.deb 2>/dev/null | head -1)
    [[ -n $deb ]] || { echo "run_vm: could not download $p"; exit 1; }
    dpkg -x "$deb" "$oracles"
  done
  rm -rf "$oracles/debs"
fi
for b in "${oracle_bins[@]}"; do [[ -x $oracles/$b ]] || { echo "run_vm: $b missing from ${oracle_pkgs[*]}"; exit 1; }; done

flock -u 9

# This run's files: its own folder, so that runs can go side by side.
run=$(mktemp -d "$work/run.XXXXXX")
# The test archive: the binaries, their libraries, and /init.
root=$(mktemp -d)
trap 'rm -rf "$root" "$run"' EXIT
mkdir -p "$root/tests" "$root/tools"
# The unpacked libraries first, for ldd to find what the oracles link (libv4l2, libv4lconvert).
oracle_libs="$oracles/usr/lib/x86_64-linux-gnu"
oracle_args=()
for b in "${oracle_bins[@]}"; do oracle_args+=("tool:$oracles/$b"); done
for arg in "${oracle_args[@]}" "$@"; do
  if [[ $arg == data:* ]]; then
    dir=${arg#data:}
    [[ -d $dir ]] || { echo "run_vm: $dir: not a folder"; exit 1; }
    mkdir -p "$root/data" && cp -r "$dir" "$root/data/$(basename "$dir")"
    continue
  fi
  bin=${arg#tool:}
  [[ -x $bin ]] || { echo "run_vm: $bin: not an executable"; exit 1; }
  if [[ $arg == tool:* ]]; then dest=$root/tools; else dest=$root/tests; fi
  cp "$bin" "$dest/"
  # The initramfs unpacks into the guest's memory: debug information (most of a binary
  # here) stays outside.
  strip --strip-debug "$dest/$(basename "$bin")"
  for lib in $(LD_LIBRARY_PATH="$oracle_libs" ldd "$bin" | awk '/=>/ {print $3} /^\t\// {print $1}'); do
    # An unpacked library goes where the guest's loader looks for it: under /usr/lib.
    dest_lib=${lib#"$oracles"}
    mkdir -p "$root$(dirname "$dest_lib")"
    cp -L "$lib" "$root$dest_lib"
  done
done
cat > "$root/init" <<'INIT'
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/bin
# The oracles' unpacked libraries sit under /usr/lib; no ld.so.cache says so.
export LD_LIBRARY_PATH=/lib/x86_64-linux-gnu:/usr/lib/x86_64-linux-gnu
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mount -t debugfs debugfs /sys/kernel/debug || echo "PD-VM: no debugfs"
for m in $(cat /modules.order); do insmod "/$m" || echo "PD-VM: insmod $m failed"; done
ip link add dev vcan0 type vcan && ip link set vcan0 up || echo "PD-VM: no vcan0"
rc=0
for t in /tests/*; do
  echo "PD-VM: running $t"
  "$t" --gtest_color=no || rc=1
done
echo "PD-VM-RESULT $rc"
poweroff -f
INIT
chmod +x "$root/init"
(cd "$root" && find . | cpio -o -H newc --quiet | gzip -1) > "$run/tests.cpio.gz"
cat "$base" "$run/tests.cpio.gz" > "$run/initrd.img"

log="$run/console.log"
echo "run_vm: booting $ver (TCG), console in $log"
set +e
timeout "$bound" qemu-system-x86_64 -accel tcg -m 1536 -smp 2 -nographic -no-reboot \
  -kernel "$kdir/boot/vmlinuz-$ver" -initrd "$run/initrd.img" \
  -append "console=ttyS0 panic=-1 quiet loglevel=3" > "$log" 2>&1
q=$?
set -e
cp "$log" "$work/console-$(basename "${@: -1}").log" 2>/dev/null || true
grep -v "^\s*$" "$log" | grep -vE "^\[ *[0-9.]+\]" || true
if (( q == 124 )); then echo "run_vm: the guest did not finish within ${bound}s"; exit 1; fi
result=$(grep -a "PD-VM-RESULT" "$log" | tail -1 | awk '{print $2}' | tr -d '\r')
[[ -n $result ]] || { echo "run_vm: the guest ended without a result (qemu exit $q)"; exit 1; }
# CTest's summary over the guests' gtest results.
passed=$(grep -a -oE "^\[  PASSED  \] [0-9]+ test" "$log" | awk '{s += $4} END {print s + 0}')
failed=$(grep -a -cE "^\[  FAILED  \] [A-Za-z].*\(" "$log" || true)
total=$((passed + failed))
if (( total > 0 )); then
  echo "run_vm: $(( 100 * passed / total ))% tests passed, $failed tests failed out of $total (in the guest)"
  grep -a -E "^\[  FAILED  \] [A-Za-z].*\(" "$log" | sed 's/^/run_vm:   /' || true
else
  echo "run_vm: no test results in the guest's console"
  exit 1
fi
exit "$result"
