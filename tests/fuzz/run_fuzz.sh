#!/usr/bin/env bash
# Builds the fuzz targets with clang's libFuzzer (and ASan/UBSan) and runs each for a
# bounded time; a crash, a sanitizer report or a broken property fails the run. The corpus
# is seeded with golden frames and files made by the project's own writers, and kept in the
# work folder between runs (docs/fuzzing.md lists the targets and their seeds).
#   tests/fuzz/run_fuzz.sh SOURCE_DIR WORK_DIR SECONDS_PER_TARGET [BUILD_DIR] [TARGET...]
# BUILD_DIR holds the generated protobuf code of the link (default: WORK_DIR's parent).
# TARGETs (e.g. map_file_fuzz) run only those; all are built. PD_FUZZ_JOBS compiles that many
# files at once (default 2); the fuzzers run one at a time.
set -euo pipefail
src=$(realpath "$1") work=$(realpath -m "$2") secs=${3:-15}
build_dir=$(realpath -m "${4:-$work/..}")
shift $(( $# < 4 ? $# : 4 ))
only=("$@")
[[ -f $build_dir/core/link/messages.pb.cc ]] || { echo "run_fuzz: $build_dir/core/link/messages.pb.cc missing (build first)"; exit 1; }
cxx=${PD_FUZZ_CXX:-clang++-19}
command -v "$cxx" >/dev/null || { echo "run_fuzz: $cxx not found (install clang-19 libclang-rt-19-dev: scripts/setup.sh deps)"; exit 1; }
jobs=${PD_FUZZ_JOBS:-2}
mkdir -p "$work/obj"
# -MMD: each object's dependency file names the project headers it includes (and the
# generated protobuf header), so an object is rebuilt exactly when one of them changes.
flags=(-std=c++23 -O1 -gline-tables-only -fsanitize=address,undefined -fno-sanitize-recover=undefined
       -I"$src" -I"$build_dir" -isystem /usr/include/eigen3 -isystem /usr/include/opencv4 -DNDEBUG -w -MMD)
# The code under test, in three archives, each target linking those it needs: the wire
# formats (f); the drivers, mocks, link, model replica and JPEG codec (a); the map and
# keyframe files, configurations and command line (b).
libs_f=("$src"/firmware_iface/{puck_protocol,puck_properties,phantom_hid_report,candump,can_error,safety_pendant,puck_traffic}.cpp
        "$src"/firmware_iface/{hid_descriptor,hid_recording}.cpp)
libs_a=("$src"/drivers/wam/wam_driver.cpp "$build_dir"/core/link/messages.pb.cc "$src"/core/site/model_sync.cpp   # the longest first
        "$src"/drivers/wam/{wam_config,wam_model,setpoint_limiter}.cpp
        "$src"/drivers/hid6dof/hid6dof_driver.cpp
        "$src"/mocks/wam/{sim_can_bus,sim_puck,sim_safety_puck,sim_arm}.cpp
        "$src"/core/link/{codec,frame_codec,clock_sync}.cpp "$src"/drivers/camera/jpeg_codec.cpp
        "$src"/core/geometry/{pose,camera_model}.cpp)
libs_b=("$src"/console/sim/rig_config.cpp "$src"/console/common/master_config.cpp "$src"/core/recon/{map,map_file}.cpp
        "$src"/core/store/{keyframe_store,checked_file}.cpp "$src"/core/io/bounded_file.cpp "$src"/console/common/cli.cpp)
# NAME SOURCE ARCHIVE [DEFINES...]: every target, built from tests/fuzz/SOURCE, in the order
# they run; it links ARCHIVE and those before it (f, then a, then b).
targets=("candump_fuzz candump_fuzz.cpp f"
         "puck_frame_fuzz puck_frame_fuzz.cpp f"
         "hid_descriptor_fuzz hid_descriptor_fuzz.cpp f"
         "hid_recording_fuzz hid_descriptor_fuzz.cpp f -DPD_FUZZ_RECORDING=1"
         "wam_driver_fuzz puck_frame_fuzz.cpp a -DPD_FUZZ_DRIVER=1"
         "hid_master_fuzz hid_master_fuzz.cpp a"
         "link_envelope_fuzz link_envelope_fuzz.cpp a"
         "model_replica_fuzz model_replica_fuzz.cpp a"
         "jpeg_fuzz jpeg_fuzz.cpp a"
         "map_file_fuzz map_file_fuzz.cpp b"
         "keyframe_store_fuzz keyframe_store_fuzz.cpp b"
         "config_fuzz config_fuzz.cpp b"
         "cli_fuzz cli_fuzz.cpp b")
# The targets that write their own seeds (PD_FUZZ_SEEDS=DIR), with the project's writers.
self_seeded=" model_replica_fuzz map_file_fuzz keyframe_store_fuzz jpeg_fuzz config_fuzz "

stale() {   # stale OUT INPUT: OUT is missing, older than INPUT or than a file its .d names
  local out=$1 in=$2 d
  [[ -f $out && -f ${out%.o}.d && ! $in -nt $out ]] || return 0
  for d in $(sed -e 's/^[^:]*://' -e 's/\\$//' "${out%.o}.d"); do
    [[ -e $d && ! $d -nt $out ]] || return 0
  done
  return 1
}
object_of() {   # object_of SOURCE
  local base
  base=$(basename "$1") && base=${base%.cpp} && base=${base%.cc}
  echo "$work/obj/$(basename "$(dirname "$1")")_$base.o"
}
running=0 failed=0
spawn() {   # spawn CMD...: in the background, at most $jobs at once
  while (( running >= jobs )); do
    wait -n || failed=1
    running=$((running - 1))
  done
  "$@" &
  running=$((running + 1))
}
drain() {   # drain WHAT: waits for every job; stops the run if one failed
  while (( running > 0 )); do
    wait -n || failed=1
    running=$((running - 1))
  done
  (( failed == 0 )) || { echo "run_fuzz: $1 failed"; exit 1; }
}
compile() {   # compile SOURCE OBJECT [FLAGS...]
  local in=$1 out=$2; shift 2
  "$cxx" "${flags[@]}" "$@" -c "$in" -o "$out.tmp.o" -MF "${out%.o}.d" && mv "$out.tmp.o" "$out"
}
archive() {   # archive FILE SOURCES...: the sources' objects (compiled) into FILE
  local a=$1 objs=() f; shift
  for f in "$@"; do objs+=("$(object_of "$f")"); done
  if [[ ! -f $a || -n $(find "${objs[@]}" -newer "$a" -print -quit) ]]; then
    rm -f "$a" && ar rcs "$a" "${objs[@]}"
  fi
}
compile_libs() {   # compile_libs SOURCES...: those out of date (instrumented for coverage only)
  local f o
  for f in "$@"; do
    o=$(object_of "$f")
    if stale "$o" "$f"; then
      echo "run_fuzz: compiling ${f#"$src"/}"
      spawn compile "$f" "$o" -fsanitize=fuzzer-no-link
    fi
  done
}
build_target() {   # build_target NAME SOURCE ARCHIVE [DEFINES...]: compiles and links it if out of date
  local name=$1 main=$2 which=$3; shift 3
  local o="$work/obj/main_$name.o" bin="$work/$name" archives=("$work/obj/libpdfuzz_f.a")
  [[ $which == f ]] || archives=("$work/obj/libpdfuzz_a.a" "${archives[@]}")
  [[ $which == b ]] && archives=("$work/obj/libpdfuzz_b.a" "${archives[@]}")
  if stale "$o" "$src/tests/fuzz/$main"; then
    echo "run_fuzz: compiling tests/fuzz/$main for $name"
    compile "$src/tests/fuzz/$main" "$o" -fsanitize=fuzzer "$@" || return 1
  fi
  [[ -x $bin && ! $o -nt $bin && -z $(find "${archives[@]}" -newer "$bin" -print -quit) ]] && return 0
  echo "run_fuzz: linking $name"
  "$cxx" "${flags[@]}" -fsanitize=fuzzer "$o" "${archives[@]}" -Wl,--as-needed -lfmt -lprotobuf -lturbojpeg -lopencv_imgcodecs \
    -lopencv_imgproc -lopencv_core -lz -o "$bin.tmp" && mv "$bin.tmp" "$bin"
}

# The first archive, $jobs files at a time. Then a builder in the background compiles and
# links each target in turn (and an archive, $jobs files at a time, when the first target
# needing it comes), while the fuzzers run one at a time as their targets are ready: the
# fuzzers' time is fixed, so building beside them shortens the run by what it overlaps.
compile_libs "${libs_f[@]}"
drain "compiling"
archive "$work/obj/libpdfuzz_f.a" "${libs_f[@]}"
echo "run_fuzz: the first archive at ${SECONDS}s"
rm -f "$work"/obj/*.ready "$work"/obj/stop
(
  set -e
  for t in "${targets[@]}"; do
    [[ -e $work/obj/stop ]] && exit 0
    read -r name main which defines <<<"$t"
    if [[ $which != f && ! -e $work/obj/$which.ready ]]; then
      running=0 failed=0
      declare -n tier="libs_$which"
      compile_libs "${tier[@]}"
      drain "compiling"
      archive "$work/obj/libpdfuzz_$which.a" "${tier[@]}"
      echo "run_fuzz: archive $which at ${SECONDS}s"
      touch "$work/obj/$which.ready"
    fi
    # shellcheck disable=SC2086
    build_target "$name" "$main" "$which" $defines
    touch "$work/obj/$name.ready"
  done
) &
builder=$!
stop_builder() { touch "$work/obj/stop"; wait "$builder" 2>/dev/null || true; }
trap stop_builder EXIT
await() {   # await NAME: until the builder has made the target; stops the run if it could not
  until [[ -e $work/obj/$1.ready ]]; do
    if ! kill -0 "$builder" 2>/dev/null; then
      [[ -e $work/obj/$1.ready ]] && return 0
      echo "run_fuzz: building $1 failed"
      exit 1
    fi
    sleep 0.2
  done
}

# Seeds: the golden lines and frames of the unit tests, in each target's input format.
for t in "${targets[@]}"; do
  read -r name _ <<<"$t"
  mkdir -p "$work/corpus/${name%_fuzz}"
done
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
# Command lines (arguments split at NUL): flags of every kind, inline values, a positional.
printf -- '--gain\x001.5\x00--name=camera\x00--verbose\x00--seed\x0042\x00--size=640x480\x00--mode\x00plane' > "$work/corpus/cli/seed1"
printf -- 'replay\x00--size\x001x8192\x00--mode=auto\x00--gain=-2.5\x00file.log' > "$work/corpus/cli/seed2"
# The model updates, map files, keyframe stores, JPEGs and configurations: made by the
# targets themselves with the project's writers (so they follow any change of format), before
# each runs whenever its binary is new.
# Dictionaries for the text formats: their keys and the values at their bounds.
printf '%s\n' '"\"arm\""' '"\"model\""' '"\"carrier6\""' '"\"reach_m\""' '"\"hand_eye\""' '"\"translation_m\""' \
  '"\"rotation_deg\""' '"\"home\""' '"\"eye_m\""' '"\"target_m\""' '"\"camera\""' '"\"fps\""' '"\"noise_sigma\""' \
  '"\"blur_sigma_px\""' '"\"teleop\""' '"\"translation_scale\""' '"\"rotation_scale\""' '"\"link\""' '"\"up_share\""' \
  '"\"jpeg_quality\""' '"\"predict\""' '"\"plane_depth_fraction_of_reach\""' '"\"recon\""' '"\"enabled\""' \
  '"\"kinematic_noise\""' '"\"sigma_m\""' '"\"sigma_deg\""' '"\"hand_eye_error_m\""' '"\"hand_eye_error_deg\""' \
  '"\"devices\""' '"\"default\""' '"\"046d:*\""' '"\"256f:c635\""' '"\"axes\""' '"\"gain\""' '"\"dead_band\""' \
  '"\"clutch_button\""' '"\"vx\""' '"\"wz\""' '"\"+X\""' '"\"-Rz\""' '"true"' '"false"' '"null"' '"1e400"' '"-0.0"' \
  '"4294967297"' '"18446744073709551615"' '"-9223372036854775808"' '"0.9"' '"1e-320"' '"[1, 2, 3]"' '"{}"' \
  > "$work/config.dict"
printf '%s\n' '"--gain"' '"--name"' '"--verbose"' '"--seed"' '"--size"' '"--mode"' '"="' '"\x00"' '"x"' '"auto"' \
  '"plane"' '"structure"' '"model"' '"inf"' '"nan"' '"1e309"' '"-2.5"' '"1e6"' '"9223372036854775807"' \
  '"9223372036854775808"' '"8192"' '"8193"' '"0x10"' '"1e-400"' > "$work/cli.dict"
declare -A options=([config_fuzz]="-dict=$work/config.dict" [cli_fuzz]="-dict=$work/cli.dict")

# Readable stacks in any report.
for s in /usr/lib/llvm-19/bin/llvm-symbolizer "$(command -v llvm-symbolizer || true)"; do
  [[ -x $s ]] && export ASAN_SYMBOLIZER_PATH=$s && break
done
for entry in "${targets[@]}"; do
  read -r t _ <<<"$entry"
  if (( ${#only[@]} )) && [[ ! " ${only[*]} " == *" $t "* ]]; then continue; fi
  name=${t%_fuzz}
  await "$t"
  if [[ $self_seeded == *" $t "* && ( ! -e $work/obj/$t.seeded || $work/$t -nt $work/obj/$t.seeded ) ]]; then
    PD_FUZZ_SEEDS="$work/corpus/$name" "$work/$t" > "$work/$t.seeds.log" 2>&1 ||
      { echo "run_fuzz: $t could not write its seeds:"; cat "$work/$t.seeds.log"; exit 1; }
    touch "$work/obj/$t.seeded"
  fi
  echo "run_fuzz: $t for ${secs}s (at ${SECONDS}s)"
  rc=0
  # shellcheck disable=SC2086
  (cd "$work" && "./$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      ${options[$t]:-} "corpus/$name" > "$work/$t.log" 2>&1) || rc=$?
  grep -E "^stat::(number_of_executed_units|new_units_added)" "$work/$t.log" || true
  # On any finding libFuzzer exits non-zero and writes crash-*/leak-*/timeout-* files.
  if (( rc != 0 )); then
    echo "run_fuzz: $t failed (exit $rc):"
    grep -E "ERROR|SUMMARY|runtime error|PROPERTY BROKEN|Test unit written" "$work/$t.log" | head -20
    exit 1
  fi
done
await "${targets[-1]%% *}"   # everything built, whichever ran
echo "run_fuzz: no findings (${SECONDS}s in all)"
