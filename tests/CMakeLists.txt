find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
include(GoogleTest)

function(pd_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main ${PD_TEST_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

set(PD_TEST_LIBS pd_firmware_iface)
pd_test(firmware_iface_test unit/puck_protocol_test.cpp unit/phantom_hid_report_test.cpp unit/candump_test.cpp
  unit/puck_traffic_test.cpp unit/safety_pendant_test.cpp unit/can_error_test.cpp
  unit/hid_descriptor_test.cpp unit/hid_recording_test.cpp unit/udev_rules_test.cpp
  unit/segway_rmp_test.cpp unit/rmp_traffic_test.cpp)
target_compile_definitions(firmware_iface_test PRIVATE PD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

set(PD_TEST_LIBS pd_geometry pd_teleop pd_link)
pd_test(core_test unit/geometry_test.cpp unit/teleop_test.cpp unit/link_test.cpp)

add_library(pd_test_support STATIC support/carving_workload.cpp)
target_link_libraries(pd_test_support PUBLIC Eigen3::Eigen pd_carve)
target_include_directories(pd_test_support PUBLIC ${PROJECT_SOURCE_DIR})

set(PD_TEST_LIBS pd_carve pd_test_support)
pd_test(carve_test unit/carve_test.cpp)

set(PD_TEST_LIBS pd_carve_follower pd_test_support)
pd_test(map_follower_test unit/map_follower_test.cpp)

set(PD_TEST_LIBS pd_predict)
pd_test(predict_test unit/plane_warp_test.cpp unit/image_quality_test.cpp unit/mode_selector_test.cpp
        unit/point_surface_test.cpp)

set(PD_TEST_LIBS pd_mocks pd_drivers)
pd_test(drivers_mocks_test unit/wam_driver_test.cpp unit/wam_model_test.cpp unit/phantom_driver_test.cpp unit/camera_driver_test.cpp
  unit/phantom_kinematics_test.cpp unit/hid6dof_driver_test.cpp unit/hid_connection_test.cpp
  unit/mjpeg_decode_test.cpp unit/realtime_stamps_test.cpp)

set(PD_TEST_LIBS pd_mocks pd_drivers)
pd_test(wam_rig_test integration/wam_rig_test.cpp)

set(PD_TEST_LIBS pd_mocks pd_drivers pd_link)
pd_test(garbage_input_test unit/garbage_input_test.cpp)

set(PD_TEST_LIBS pd_linux_backends)
pd_test(linux_backends_test unit/linux_backends_test.cpp)

set(PD_TEST_LIBS pd_mocks pd_predict)
pd_test(render_test integration/scene_render_test.cpp integration/camera_mock_test.cpp
        integration/model_render_test.cpp)

set(PD_TEST_LIBS pd_sim pd_display)
pd_test(display_test unit/display_test.cpp unit/hud_layout_test.cpp)

# pd-console's parts without a process: its options, its mode keys and HUD reason, its set-up,
# run and report against a remote end of the link in the test itself.
set(PD_TEST_LIBS pd_console_program)
pd_test(console_program_test unit/console_program_test.cpp integration/console_program_run_test.cpp)

set(PD_TEST_LIBS pd_site pd_mocks pd_wam_rig)
pd_test(remote_site_test integration/remote_site_test.cpp)
pd_test(model_sync_test unit/model_sync_test.cpp)
pd_test(master_hid_test integration/master_hid_test.cpp)

set(PD_TEST_LIBS pd_wam_rig)
pd_test(wam_kinematics_test unit/wam_kinematics_test.cpp)

set(PD_TEST_LIBS pd_calib pd_mocks)
pd_test(calibration_test unit/calibration_test.cpp)

set(PD_TEST_LIBS pd_master_config pd_mocks)
pd_test(master_config_test unit/master_config_test.cpp)

set(PD_TEST_LIBS pd_store)
pd_test(keyframe_store_test unit/keyframe_store_test.cpp)
add_executable(keyframe_store_writer support/keyframe_store_writer.cpp)
target_link_libraries(keyframe_store_writer PRIVATE pd_store)
add_dependencies(keyframe_store_test keyframe_store_writer)

set(PD_TEST_LIBS pd_sim)
pd_test(pd_sim_test integration/pd_sim_test.cpp unit/rig_config_test.cpp unit/scripted_operator_test.cpp)

# The program's own contract: usage errors exit 2 with one line naming the flag.
add_test(NAME pd_sim_cli_bad_value COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-sim>
  -DARGS=--duration\;abc -DEXPECT_RC=2 -DEXPECT_TEXT=--duration -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_sim_cli_unknown_flag_rc COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-sim>
  -DARGS=--bogus -DEXPECT_RC=2 -DEXPECT_TEXT=--bogus -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_sim_cli_bad_size COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-sim>
  -DARGS=--size\;640by480 -DEXPECT_RC=2 -DEXPECT_TEXT=--size -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)

add_test(NAME pd_sim_cli_bad_mode COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-sim>
  -DARGS=--mode\;holographic -DEXPECT_RC=2 -DEXPECT_TEXT=--mode -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_sim_cli_bad_config COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-sim>
  -DARGS=--config\;/nonexistent/rig.json -DEXPECT_RC=2 -DEXPECT_TEXT=--config -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_sim_cli_help COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-sim>
  -DARGS=--help -DEXPECT_RC=0 -DEXPECT_STDOUT=--save-frames -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
# The program's output contract: metrics.json with its keys, null where no frame was scored.
add_test(NAME pd_sim_writes_the_metrics_contract COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pd_sim_metrics_test.sh
  $<TARGET_FILE:pd-sim>)

# pd-diag can decode: a real pd-sim CAN log decodes line for line; garbage names its line.
add_test(NAME pd_diag_decodes_a_pd_sim_can_log COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pd_diag_can_decode_test.sh
  $<TARGET_FILE:pd-sim> $<TARGET_FILE:pd-diag>)
add_test(NAME pd_diag_base_decodes_the_rmps_traffic COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pd_diag_base_decode_test.sh
  $<TARGET_FILE:pd-diag>)
add_test(NAME pd_diag_wam_and_can_on_the_simulated_bus COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pd_diag_wam_test.sh
  $<TARGET_FILE:pd-diag>)
add_test(NAME pd_diag_hid_on_the_simulated_bench COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pd_diag_hid_test.sh
  $<TARGET_FILE:pd-diag>)
add_executable(make_chessboards support/make_chessboards.cpp)
target_link_libraries(make_chessboards PRIVATE pd_mocks fmt::fmt)
add_test(NAME pd_diag_camera_on_the_simulated_camera COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pd_diag_camera_test.sh
  $<TARGET_FILE:pd-diag> $<TARGET_FILE:make_chessboards>)
# pd-mockd: usage errors exit 2 naming the flag; an interface that is not there exits 1 naming it.
add_test(NAME pd_mockd_cli_needs_a_bus COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-mockd>
  -DARGS= -DEXPECT_RC=2 -DEXPECT_TEXT=--bus -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_mockd_cli_bad_arm COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-mockd>
  -DARGS=--bus\;socketcan:vcan0\;--arm\;wam5 -DEXPECT_RC=2 -DEXPECT_TEXT=--arm -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_mockd_cli_bad_heartbeat COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-mockd>
  -DARGS=--bus\;socketcan:vcan0\;--heartbeat-ms\;0 -DEXPECT_RC=2 -DEXPECT_TEXT=--heartbeat-ms -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_mockd_help COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-mockd>
  -DARGS=--help -DEXPECT_RC=0 -DEXPECT_STDOUT=--heartbeat-ms -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_mockd_missing_interface COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-mockd>
  -DARGS=--bus\;socketcan:pdnocan0 -DEXPECT_RC=1 -DEXPECT_TEXT=pdnocan0 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_diag_cli_unknown_tool COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-diag>
  -DARGS=frobnicate -DEXPECT_RC=2 -DEXPECT_TEXT=frobnicate -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_diag_cli_unknown_flag COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-diag>
  -DARGS=can\;decode\;--xml -DEXPECT_RC=2 -DEXPECT_TEXT=--xml -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)

# Not in a sanitizer build (PD_SANITIZE): the benchmarks, and the kernel-VM tests' binaries,
# which run in the QEMU guest without the sanitizers' runtimes (docs/testing.md).
if(NOT PD_SANITIZE)
add_subdirectory(bench)

# The real SocketCAN, hidapi and V4L2 backends against a real kernel: Debian's, in a QEMU
# guest with vcan0, uhid and vivid (the host kernel has none of them). The binaries are built here and run
# only in the guest, one boot for both.
add_executable(kernel_socketcan_test kernel/socketcan_vcan_test.cpp)
target_link_libraries(kernel_socketcan_test PRIVATE GTest::gtest_main pd_linux_backends pd_mocks)
add_executable(kernel_hidapi_test kernel/hidapi_uhid_test.cpp)
target_link_libraries(kernel_hidapi_test PRIVATE GTest::gtest_main pd_linux_backends)
add_executable(kernel_v4l2_test kernel/v4l2_vivid_test.cpp)
target_link_libraries(kernel_v4l2_test PRIVATE GTest::gtest_main pd_linux_backends)
# pd-remote on its real backends (the WAM on vcan0 with pd-mockd's pucks, the camera on vivid),
# with the test as its console over the network link.
add_executable(kernel_pd_remote_test kernel/pd_remote_wam_test.cpp)
target_link_libraries(kernel_pd_remote_test PRIVATE GTest::gtest_main pd_wam_rig pd_link_net)
# The kernel's own tools as oracles: can-utils against pd-diag's CAN tools.
add_executable(kernel_can_oracle_test kernel/can_oracle_test.cpp)
target_link_libraries(kernel_can_oracle_test PRIVATE GTest::gtest_main pd_firmware_iface)
# v4l2-ctl against pd-diag camera info, and vivid's colour bars through our YUYV decode.
add_executable(kernel_v4l2_oracle_test kernel/v4l2_oracle_test.cpp)
target_link_libraries(kernel_v4l2_oracle_test PRIVATE GTest::gtest_main pd_linux_backends)
# The kernel's HID report-descriptor parser (debugfs rdesc on uhid devices) against ours, on a
# corpus of real devices' descriptors (tests/data/hid-descriptors, copied to the guest's /data).
add_executable(kernel_hid_oracle_test kernel/hid_oracle_test.cpp)
target_link_libraries(kernel_hid_oracle_test PRIVATE GTest::gtest_main pd_linux_backends)
add_test(NAME kernel_vm_socketcan_hidapi_and_v4l2
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kernel/run_vm.sh ${CMAKE_BINARY_DIR} 420 tool:$<TARGET_FILE:pd-mockd> tool:$<TARGET_FILE:pd-diag>
    tool:$<TARGET_FILE:pd-remote>
    $<TARGET_FILE:kernel_socketcan_test> $<TARGET_FILE:kernel_hidapi_test> $<TARGET_FILE:kernel_v4l2_test>
    data:${CMAKE_CURRENT_SOURCE_DIR}/data/hid-descriptors
    $<TARGET_FILE:kernel_pd_remote_test> $<TARGET_FILE:kernel_can_oracle_test> $<TARGET_FILE:kernel_v4l2_oracle_test>
    $<TARGET_FILE:kernel_hid_oracle_test>)
# Alone: the guest's emulated CPU keeps the WAM's real-time cycle only when nothing else
# competes for the host's cores.
set_tests_properties(kernel_vm_socketcan_hidapi_and_v4l2 PROPERTIES TIMEOUT 600 COST 5000 RUN_SERIAL TRUE)
# The harness must fail when a guest test fails.
add_executable(kernel_harness_canary_test kernel/harness_canary_test.cpp)
target_link_libraries(kernel_harness_canary_test PRIVATE GTest::gtest_main)
add_test(NAME kernel_vm_reports_a_failing_guest_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kernel/run_vm.sh ${CMAKE_BINARY_DIR} 120
    $<TARGET_FILE:kernel_harness_canary_test>)
set_tests_properties(kernel_vm_reports_a_failing_guest_test PROPERTIES WILL_FAIL TRUE TIMEOUT 300 COST 4000)
endif()

# libFuzzer targets for every input that crosses a trust boundary, built with clang (Debian's
# clang-19) and run for a bounded time each: the frame, candump and error-frame decoders, the
# WAM driver's cycle, HID descriptors, recordings and the 6-DOF master, link envelopes, the
# console's model replica, JPEG frames, map files, the keyframe store's files, the rig and
# master configurations and the command line (docs/fuzzing.md). The test keeps its first name.
set(PD_FUZZ_SECONDS 15 CACHE STRING "seconds each fuzz target runs under ctest")
add_test(NAME fuzz_frames_candump_wam_driver_hid_and_link
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzz.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/fuzz ${PD_FUZZ_SECONDS}
    ${CMAKE_BINARY_DIR})
# COST: start it first, so that its build overlaps the other tests instead of trailing them.
set_tests_properties(fuzz_frames_candump_wam_driver_hid_and_link PROPERTIES TIMEOUT 900 COST 10000)

set(PD_TEST_LIBS pd_recon)
pd_test(recon_test unit/recon_test.cpp)
set(PD_TEST_LIBS pd_remote_model)
pd_test(map_keeper_test unit/map_keeper_test.cpp)
add_executable(map_check support/map_check.cpp)
target_link_libraries(map_check PRIVATE pd_recon pd_store)
# pd-remote killed at 50 random moments while it stores keyframes: none reported stored is lost.
# 10 in a sanitizer build, where each takes three times as long (the 50 run in the plain one).
if(PD_SANITIZE)
  set(PD_REMOTE_KILLS 10)
else()
  set(PD_REMOTE_KILLS 50)
endif()
add_test(NAME remote_kill_loses_no_stored_keyframe
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/integration/remote_kill_test.py ${CMAKE_BINARY_DIR}/bin
    $<TARGET_FILE:map_check> ${CMAKE_BINARY_DIR}/remote-kill-test --kills ${PD_REMOTE_KILLS})
set_tests_properties(remote_kill_loses_no_stored_keyframe PROPERTIES TIMEOUT 900 COST 3000)
# The mock camera along the standard motion, for the reconstruction's test and bench.
add_library(pd_test_motion_camera STATIC support/standard_motion_camera.cpp)
target_link_libraries(pd_test_motion_camera PUBLIC pd_sim)

set(PD_TEST_LIBS pd_test_motion_camera)
pd_test(recon_sim_test integration/recon_sim_test.cpp)

# The network link on loopback (CURVE, ZAP, handshake, order, clocks, congestion, outage).
add_library(pd_test_tcp_proxy STATIC support/tcp_proxy.cpp)
target_include_directories(pd_test_tcp_proxy PUBLIC ${PROJECT_SOURCE_DIR})
set(PD_TEST_LIBS pd_link_net pd_test_tcp_proxy PkgConfig::ZMQ)
pd_test(network_link_test integration/network_link_test.cpp)

# pd-remote and pd-console as two processes on loopback (each test starts its own; they
# measure timing, so nothing else runs beside them).
# pd-remote's parts without a process: options, set-up failures, a short run keeping its map.
set(PD_TEST_LIBS pd_remote_program)
pd_test(remote_program_test integration/remote_program_test.cpp)
add_executable(two_sites_test integration/two_sites_test.cpp)
target_link_libraries(two_sites_test PRIVATE GTest::gtest_main pd_test_tcp_proxy fmt::fmt nlohmann_json::nlohmann_json)
target_compile_definitions(two_sites_test PRIVATE PD_SIM="$<TARGET_FILE:pd-sim>" PD_REMOTE="$<TARGET_FILE:pd-remote>"
  PD_CONSOLE="$<TARGET_FILE:pd-console>" PD_DIAG="$<TARGET_FILE:pd-diag>")
add_dependencies(two_sites_test pd-sim pd-remote pd-console pd-diag)
gtest_discover_tests(two_sites_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
# pd-console's window under Xvfb against pd-remote (timing-sensitive as the two-site tests).
add_executable(console_window_test integration/console_window_test.cpp)
target_link_libraries(console_window_test PRIVATE GTest::gtest_main pd_display pd_opencv_video fmt::fmt nlohmann_json::nlohmann_json)
target_include_directories(console_window_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(console_window_test PRIVATE PD_SIM="$<TARGET_FILE:pd-sim>" PD_REMOTE="$<TARGET_FILE:pd-remote>"
  PD_CONSOLE="$<TARGET_FILE:pd-console>" PD_DIAG="$<TARGET_FILE:pd-diag>")
add_dependencies(console_window_test pd-sim pd-remote pd-console pd-diag)
gtest_discover_tests(console_window_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
# pd-remote, pd-console and pd-diag keygen: usage errors exit 2 naming the flag.
add_test(NAME pd_remote_cli_needs_a_key COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-remote>
  -DARGS=--allow\;x.pub -DEXPECT_RC=2 -DEXPECT_TEXT=--key -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_remote_cli_bad_key_file COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-remote>
  -DARGS=--key\;/nonexistent/remote.key\;--allow\;x.pub -DEXPECT_RC=2 -DEXPECT_TEXT=/nonexistent/remote.key -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_remote_cli_bad_delay COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-remote>
  -DARGS=--add-delay\;soon -DEXPECT_RC=2 -DEXPECT_TEXT=--add-delay -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_remote_cli_real_rig_needs_a_camera COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-remote>
  -DARGS=--can\;vcan0 -DEXPECT_RC=2 -DEXPECT_TEXT=--camera -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_remote_cli_unknown_arm COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-remote>
  -DARGS=--arm\;puma560 -DEXPECT_RC=2 -DEXPECT_TEXT=puma560 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_console_cli_needs_the_server_key COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-console>
  -DARGS=--key\;/nonexistent/console.key -DEXPECT_RC=2 -DEXPECT_TEXT=--key -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_console_cli_unknown_flag COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-console>
  -DARGS=--teleport -DEXPECT_RC=2 -DEXPECT_TEXT=--teleport -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_console_cli_help COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-console>
  -DARGS=--help -DEXPECT_RC=0 -DEXPECT_STDOUT=--server-key -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME pd_diag_keygen_needs_a_base COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-diag>
  -DARGS=keygen -DEXPECT_RC=2 -DEXPECT_TEXT=BASE -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)

# Issue 29: the files people name and the output the programs write, where a mistake or a full
# disk ended a program with an uncaught exception (exit 134); each is now one clear line and
# exit status 2 (a flag's value) or 1 (a runtime failure), or counted and reported.
set(PD_TEST_LIBS pd_io pd_cli pd_link_flags pd_master_config pd_sim pd_display)
pd_test(input_files_and_output_test unit/input_files_and_output_test.cpp)
# pd_expect_exit(NAME PROGRAM RC TEXT ARGS...): expect_exit.cmake's check, one line naming TEXT.
function(pd_expect_exit name program rc text)
  list(JOIN ARGN "\\;" args)
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:${program}> -DARGS=${args} -DEXPECT_RC=${rc}
    -DEXPECT_TEXT=${text} -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
  # The old behaviour of some cases was an endless read: fail them in a minute, not ctest's default.
  set_tests_properties(${name} PROPERTIES TIMEOUT 60)
endfunction()
# pd_expect_help(NAME TEXT ARGS...): pd-diag ARGS exits 0 with TEXT on stdout.
function(pd_expect_help name text)
  list(JOIN ARGN "\\;" args)
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pd-diag> -DARGS=${args} -DEXPECT_RC=0
    -DEXPECT_STDOUT=${text} -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
  set_tests_properties(${name} PROPERTIES TIMEOUT 60)
endfunction()
# A folder where a file belongs (this source folder serves), and files with no end.
pd_expect_exit(pd_sim_cli_config_is_a_folder pd-sim 2 "is a folder, not a rig configuration"
  --config ${CMAKE_CURRENT_SOURCE_DIR})
pd_expect_exit(pd_remote_cli_config_is_a_folder pd-remote 2 "is a folder, not a rig configuration"
  --config ${CMAKE_CURRENT_SOURCE_DIR})
pd_expect_exit(pd_console_cli_config_is_a_folder pd-console 2 "is a folder, not a rig configuration"
  --config ${CMAKE_CURRENT_SOURCE_DIR})
pd_expect_exit(pd_sim_cli_config_endless pd-sim 2 "/dev/zero: larger than 1 MiB" --config /dev/zero)
pd_expect_exit(pd_diag_hid_descriptor_file_is_a_folder pd-diag 1 "is a folder, not a report descriptor"
  hid descriptor --file ${CMAKE_CURRENT_SOURCE_DIR})
pd_expect_exit(pd_diag_hid_descriptor_file_endless pd-diag 1 "/dev/zero: larger than 1 MiB: too large for a report descriptor"
  hid descriptor --file /dev/zero)
pd_expect_exit(pd_diag_hid_descriptor_file_too_large pd-diag 1 "not a report descriptor (the kernel takes at most 4096)"
  hid descriptor --file ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt)
pd_expect_exit(pd_diag_hid_replay_endless pd-diag 1 "/dev/zero: not a pd-diag hid recording" hid replay /dev/zero)
pd_expect_exit(pd_diag_hid_replay_a_folder pd-diag 1 "is a folder, not a pd-diag hid recording"
  hid replay ${CMAKE_CURRENT_SOURCE_DIR})
pd_expect_exit(pd_diag_hid_dump_missing_master_config pd-diag 1 "/nonexistent/master.json: cannot read: No such file"
  hid dump --backend sim 046d:c626 --master --master-config /nonexistent/master.json --count 1)
# Endpoints: a port out of 1-65535 (ZeroMQ would take it modulo 65536) or no endpoint at all.
pd_expect_exit(pd_remote_cli_listen_port_out_of_range pd-remote 2 "--listen: 'tcp://127.0.0.1:99999': the port '99999'"
  --listen tcp://127.0.0.1:99999)
pd_expect_exit(pd_remote_cli_listen_malformed pd-remote 2 "--listen: '127.0.0.1:5570' is not an endpoint"
  --listen 127.0.0.1:5570)
pd_expect_exit(pd_console_cli_connect_port_out_of_range pd-console 2 "--connect: 'tcp://robot.local:0': the port '0'"
  --connect tcp://robot.local:0)
pd_expect_exit(pd_console_cli_connect_without_port pd-console 2 "--connect: 'tcp://robot.local': no port"
  --connect tcp://robot.local)
# pd-diag: every tool answers --help with its own usage; camera alone lists its six commands.
pd_expect_help(pd_diag_keygen_help "keygen BASE" keygen --help)
pd_expect_help(pd_diag_can_help "can send" can --help)
pd_expect_help(pd_diag_wam_help "wam probe" wam --help)
pd_expect_help(pd_diag_hid_help "hid replay FILE" hid --help)
pd_expect_help(pd_diag_camera_help "camera udev-rule" camera --help)
pd_expect_help(pd_diag_can_decode_help "can decode [--json]" can decode --help)
pd_expect_exit(pd_diag_camera_lists_its_six_commands pd-diag 2
  "needs a command: list, info, grab, calibrate, handeye or udev-rule" camera)
# Endless or folder inputs to the hand-eye calibration, and pd-sim's --out where a file is.
pd_expect_exit(pd_diag_camera_handeye_endless_file pd-diag 1 "/dev/zero: larger than 1 MiB: too large for a file of pose pairs"
  camera handeye /dev/zero)
pd_expect_exit(pd_diag_camera_handeye_folder pd-diag 1 "is a folder, not a file of pose pairs"
  camera handeye ${CMAKE_CURRENT_SOURCE_DIR})
pd_expect_exit(pd_sim_cli_out_is_a_file pd-sim 2 "--out: ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt: is a file, not a folder"
  --out ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt)
# The cases that need keys, files or a run of pd-remote (tests/pd_cli_inputs_test.sh).
foreach(case keygen_makes_its_folder keygen_refuses_a_base_without_a_name public_key_given_as_secret_key
        key_files_that_are_folders_or_endless map_folder_checked_at_the_start trace_that_cannot_be_written
        output_that_cannot_be_written
        hid_outputs_and_configs_that_are_folders every_diag_command_answers_help)
  add_test(NAME pd_cli_${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pd_cli_inputs_test.sh ${case}
    $<TARGET_FILE:pd-diag> $<TARGET_FILE:pd-remote> $<TARGET_FILE:pd-console>)
  set_tests_properties(pd_cli_${case} PROPERTIES TIMEOUT 120)
endforeach()
