#!/usr/bin/env bash
# Builds the fuzz targets with clang's libFuzzer (and ASan/UBSan) and runs each for a
# bounded time; a crash, a sanitizer report or a broken property fails the run. The corpus
# is seeded with golden frames and kept in the build folder between runs.
#   tests/fuzz/run_fuzz.sh SOURCE_DIR WORK_DIR SECONDS_PER_TARGET [BUILD_DIR]
# BUILD_DIR holds the generated protobuf code of the link (default: WORK_DIR's parent).
set -euo pipefail
src=$(realpath "$1") work=$(realpath -m "$2") secs=${3:-15}
build_dir=$(realpath -m "${4:-$work/..}")
[[ -f $build_dir/core/link/messages.pb.cc ]] || { echo "run_fuzz: $build_dir/core/link/messages.pb.cc missing (build first)"; exit 1; }
cxx=${PD_FUZZ_CXX:-clang++-19}
command -v "$cxx" >/dev/null || { echo "run_fuzz: $cxx not found (install clang-19 libclang-rt-19-dev: scripts/setup.sh deps)"; exit 1; }
mkdir -p "$work"
flags=(-std=c++23 -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=undefined
       -I"$src" -I"$build_dir" -isystem /usr/include/eigen3 -isystem /usr/include/opencv4 -DNDEBUG -w)
libs=("$src"/firmware_iface/{puck_protocol,puck_properties,phantom_hid_report,candump,can_error,safety_pendant,puck_traffic}.cpp
      "$src"/firmware_iface/{hid_descriptor,hid_recording}.cpp
      "$src"/drivers/wam/{wam_driver,wam_config,wam_model,setpoint_limiter}.cpp
      "$src"/drivers/hid6dof/hid6dof_driver.cpp
      "$src"/mocks/wam/{sim_can_bus,sim_puck,sim_safety_puck,sim_arm}.cpp
      "$src"/core/link/{codec,frame_codec,clock_sync}.cpp "$src"/core/site/model_sync.cpp "$src"/drivers/camera/jpeg_codec.cpp
      "$src"/core/geometry/{pose,camera_model}.cpp "$build_dir"/core/link/messages.pb.cc)
headers_changed() {   # headers_changed FILE: a header under the tested folders is newer than FILE
  [[ -n $(find "$src/firmware_iface" "$src/drivers" "$src/mocks/wam" "$src/core/link" "$src/core/geometry" \
             "$src/core/site" "$src/core/predict" \
             "$build_dir/core/link" -newer "$1" \( -name '*.h' -o -name '*.def' \) -print -quit) ]]
}
# The libraries once, instrumented for coverage (fuzzer-no-link); each target links them.
objs=()
mkdir -p "$work/obj"
for f in "${libs[@]}"; do
  o="$work/obj/$(basename "$(dirname "$f")")_$(basename "${f%.cpp}").o"
  if [[ ! -f $o || $f -nt $o ]] || headers_changed "$o"; then
    echo "run_fuzz: compiling ${f#$src/}"
    "$cxx" "${flags[@]}" -fsanitize=fuzzer-no-link -c "$f" -o "$o"
  fi
  objs+=("$o")
done
build() {   # build NAME MAIN.cpp [defines...]
  local name=$1 main=$2; shift 2
  local bin="$work/$name"
  if [[ -x $bin && ! $main -nt $bin ]] && ! headers_changed "$bin" && [[ -z $(find "$work/obj" -newer "$bin" -print -quit) ]]; then
    return
  fi
  echo "run_fuzz: linking $name"
  "$cxx" "${flags[@]}" -fsanitize=fuzzer "$@" "$main" "${objs[@]}" -lfmt -lprotobuf -lturbojpeg -lopencv_core -o "$bin.tmp" && mv "$bin.tmp" "$bin"
}
build candump_fuzz "$src/tests/fuzz/candump_fuzz.cpp"
build puck_frame_fuzz "$src/tests/fuzz/puck_frame_fuzz.cpp"
build wam_driver_fuzz "$src/tests/fuzz/puck_frame_fuzz.cpp" -DPD_FUZZ_DRIVER=1
build hid_descriptor_fuzz "$src/tests/fuzz/hid_descriptor_fuzz.cpp"
build hid_recording_fuzz "$src/tests/fuzz/hid_descriptor_fuzz.cpp" -DPD_FUZZ_RECORDING=1
build hid_master_fuzz "$src/tests/fuzz/hid_master_fuzz.cpp"
build link_envelope_fuzz "$src/tests/fuzz/link_envelope_fuzz.cpp"

# Seeds: the golden lines and frames of the unit tests, in each target's input format.
mkdir -p "$work/corpus/candump" "$work/corpus/puck_frame" "$work/corpus/wam_driver" "$work/corpus/hid_descriptor" \
  "$work/corpus/hid_recording" "$work/corpus/hid_master" "$work/corpus/link_envelope"
# Link: a command envelope (schema 1, sequence 3, a pose) and a frame envelope with a tiny raw image.
printf '\x08\x01\x18\x03\x52\x0d\x08\x07\x12\x09\x21\x00\x00\x00\x00\x00\x00\xf0\x3f' > "$work/corpus/link_envelope/seed1"
printf '\x08\x01\x18\x04\x5a\x14\x08\x01\x2a\x04\x08\x02\x10\x01\x30\x00\x3a\x06\x01\x02\x03\x04\x05\x06' > "$work/corpus/link_envelope/seed2"
# A model snapshot of one point at the origin (schema 3).
printf '\x08\x03\x8a\x01\x13\x18\x01\x22\x01\x01\x2a\x0c\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00' > "$work/corpus/link_envelope/seed3"
# HID: the boot mouse with a report; the split SpaceMouse's descriptor with two reports; a recording.
printf '\x19\x05\x01\x09\x02\xa1\x01\x09\x01\xa1\x00\x05\x09\x19\x01\x29\x03\x15\x00\x25\x01\x95\x03\x75\x01\x81\x02\x95\x01\x75\x05\x81\x01\x05\x01\x09\x30\x09\x31\x15\x81\x25\x7f\x75\x08\x95\x02\x81\x06\xc0\xc0\x05\xfb\x64' > "$work/corpus/hid_descriptor/seed1"
printf '\x31\x05\x01\x09\x08\xa1\x01\x85\x01\x16\xa2\xfe\x26\x5e\x01\x09\x30\x09\x31\x09\x32\x09\x33\x09\x34\x09\x35\x75\x10\x95\x06\x81\x02\x05\x09\x19\x01\x29\x02\x15\x00\x25\x01\x75\x01\x95\x02\x81\x02\xc0\x0d\x01\x2d\x00\x00\x00\x28\x00\x00\x00\x00\x00\xee\xff\x01\xee' > "$work/corpus/hid_master/seed1"
printf '# pd-hid-recording 1\n# device 046d:c626 serial "" product "x"\n# descriptor 05010908A101C0\n(0.024000) 012D0000002800\n' > "$work/corpus/hid_recording/seed1"
printf '(1700000000.000100) can0 123#DEADBEEF' > "$work/corpus/candump/seed1"
printf '(0.000000) can0 463#012345 R' > "$work/corpus/candump/seed2"
printf '(1.000000) can0 20000040#0000000000000000' > "$work/corpus/candump/seed3"
printf '(2.000001) can0 123#R4 T' > "$work/corpus/candump/seed4"
# GET P to the WAM group; a position reply from puck 3 to group 3 (left out as real, so
# also a SET reply and a packed torque frame); a bus-off error frame.
printf '\x04\x04\x00\x01\x30\x00\x00\x00\x00\x00\x00\x00\x60\x00\x00\x06\x80\x00\xc8\x00\x00\x00\x00\x00\x01\x04\x00\x08\xaa\x00\x07\xff\xf7\xff\xe0\x01\x40\x00\x04\x08\x00\x00\x00\x00\x00\x00\x00\x00' > "$work/corpus/puck_frame/seed1"
cp "$work/corpus/puck_frame/seed1" "$work/corpus/wam_driver/seed1"

# Readable stacks in any report.
for s in /usr/lib/llvm-19/bin/llvm-symbolizer "$(command -v llvm-symbolizer || true)"; do
  [[ -x $s ]] && export ASAN_SYMBOLIZER_PATH=$s && break
done
for t in candump_fuzz puck_frame_fuzz wam_driver_fuzz hid_descriptor_fuzz hid_recording_fuzz hid_master_fuzz link_envelope_fuzz; do
  name=${t%_fuzz}
  echo "run_fuzz: $t for ${secs}s"
  rc=0
  (cd "$work" && "./$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      "corpus/$name" > "$work/$t.log" 2>&1) || rc=$?
  grep -E "^stat::(number_of_executed_units|new_units_added)" "$work/$t.log" || true
  # On any finding libFuzzer exits non-zero and writes crash-*/leak-*/timeout-* files.
  if (( rc != 0 )); then
    echo "run_fuzz: $t failed (exit $rc):"
    grep -E "ERROR|SUMMARY|runtime error|Test unit written" "$work/$t.log" | head -20
    exit 1
  fi
done
echo "run_fuzz: no findings"
