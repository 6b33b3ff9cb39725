#!/usr/bin/env bash
# The sanitizer stages (docs/testing.md); scripts/setup.sh test runs both after the plain ctest.
#   scripts/sanitize.sh asan   AddressSanitizer, LeakSanitizer and UBSan: the unit, integration and
#                              host shell tests, in build-asan/
#   scripts/sanitize.sh tsan   ThreadSanitizer: the tests that start threads, in build-tsan/
# Each configures its own build folder (-O1 -g1: a fast compile, line numbers in the reports),
# builds what its tests need with PD_JOBS jobs (2) and runs them under ctest; any finding fails
# its test. Extra arguments go to ctest (e.g. -R ZmqLink).
set -euo pipefail
cd "$(dirname "$0")/.."

stage=${1:-}
shift || true
jobs=${PD_JOBS:-2}
supp=$PWD/tests/sanitizers

configure() {   # configure DIR SANITIZERS [LEFT_OUT]
  cmake -S . -B "$1" -G Ninja -DPD_SANITIZE="$2" -DPD_NO_SANITIZE="${3:-}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG"
}

case "$stage" in
  asan)
    # UBSan's vptr, alignment and null checks together cost about 40% more compile time than
    # ASan alone (each one alone saves little); ASan reports a null dereference itself.
    configure build-asan address,undefined vptr,alignment,null
    # No benchmarks and no kernel-VM binaries in a sanitizer build (tests/CMakeLists.txt).
    cmake --build build-asan -j "$jobs"
    export ASAN_OPTIONS="detect_leaks=1:strict_init_order=1:detect_stack_use_after_return=0:check_initialization_order=1"
    export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
    export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$supp/ubsan.supp"
    # Not here: the fuzz targets (their own clang build with ASan and UBSan, run by the plain
    # ctest), and two runs whose subject is a figure at full speed, not what the code does:
    # the two sites' standard run against pd-sim's figures (205 s here, and the console then
    # sees too little of the motion to compare) and pd-sim's hierarchy of modes (220 s, the
    # same code as PdSim.SameSeedSameFiguresAndTheMetricsContract, which runs).
    left_out='^fuzz_|^TwoSites\.TheStandardRunAgreesWithPdSim$|^PdSim\.EachModeUpTheHierarchyBeatsTheOneBelowWhileMoving$'
    ctest --test-dir build-asan --output-on-failure -j "$jobs" -E "$left_out" "$@"
    ;;
  tsan)
    # The tests that start threads, and what they run: the link's I/O thread (ZmqLink), the
    # arm's control loop (ArmLoopThread), the mapping thread (MapFile's load beside it, the
    # reconstruction on the bench), pd-console's threads in process (ConsoleProgramRun) and
    # pd-remote's in process (RemoteProgramTest) and both as programs (TwoSites, but for the
    # standard run, as in the ASan stage).
    targets=(network_link_test wam_rig_test recon_test recon_sim_test console_program_test remote_program_test
             two_sites_test)
    tests='^(ZmqLink|ArmLoopThread|ConsoleProgramRun|RemoteProgramTest)\.'
    # Not the two that time a latency (a round trip within 15 ms of the delay added; the arm
    # held within 20 ms of the console's end): at TSan's 5-15 times slower pace they measure
    # the sanitizer. Nor the remote killed and restarted: its console's fixed 22 s can end
    # before the restarted remote's snapshot has come (failed once in three TSan runs); its
    # threads are those of AFive (the reconnection) and RemoteProgramTest (the map's saver).
    tests+='|^TwoSites\.(AConsoleWithAnUnlisted|AFive|Messages)'
    tests+='|^MapFile\.AFailedLoadKeepsTheMapAndAGoodOneResetsReaders$'
    tests+='|^ReconOnTheBench\.WithAMappingThreadAndAMapSavedAndLoaded$'
    configure build-tsan thread
    cmake --build build-tsan -j "$jobs" --target "${targets[@]}"
    export TSAN_OPTIONS="suppressions=$supp/tsan.supp:second_deadlock_stack=1"
    ctest --test-dir build-tsan --output-on-failure -j "$jobs" -R "$tests" -E '^ZmqLink\.AddedDelayShowsInTheRoundTrip$' "$@"
    ;;
  *)
    echo "usage: scripts/sanitize.sh asan|tsan [ctest arguments]" >&2
    exit 2
    ;;
esac
