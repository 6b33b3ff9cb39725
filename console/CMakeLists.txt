# The programs, and the simulation that pd-sim runs (a library, so tests can drive it).
add_library(pd_cli STATIC common/cli.cpp common/program.cpp)
target_link_libraries(pd_cli PUBLIC fmt::fmt)
target_include_directories(pd_cli PUBLIC ${PROJECT_SOURCE_DIR})

# The operator's master configuration (per-device axis mapping of 6-DOF controllers).
add_library(pd_master_config STATIC common/master_config.cpp)
target_link_libraries(pd_master_config PUBLIC pd_drivers fmt::fmt PRIVATE nlohmann_json::nlohmann_json pd_io)
target_include_directories(pd_master_config PUBLIC ${PROJECT_SOURCE_DIR})

# The operator's display: the window (GLFW, EGL), the late latch, the HUD (Dear ImGui), the
# alignment task. Debian's libimgui.a carries a desktop-GL backend; the window's context is
# OpenGL ES 3 (as the renderer's), so the GLES build of the same backend source, which
# libimgui-dev ships with its examples, is compiled here.
set(IMGUI_BACKEND_SOURCES /usr/share/doc/libimgui-dev/examples/backends)
if(NOT EXISTS ${IMGUI_BACKEND_SOURCES}/imgui_impl_opengl3.cpp)
  message(FATAL_ERROR "${IMGUI_BACKEND_SOURCES}/imgui_impl_opengl3.cpp is missing: install libimgui-dev "
                      "(scripts/setup.sh deps), with its documentation (a dpkg path-exclude for /usr/share/doc drops it)")
endif()
add_library(pd_display STATIC
  display/timewarp.cpp
  display/console_keys.cpp
  display/alignment_task.cpp
  display/hud.cpp
  display/hud_layout.cpp
  display/console_display.cpp
  display/window_display.cpp
  display/offscreen_display.cpp
  ${IMGUI_BACKEND_SOURCES}/imgui_impl_opengl3.cpp)
target_compile_definitions(pd_display PRIVATE IMGUI_IMPL_OPENGL_ES3)
set_source_files_properties(${IMGUI_BACKEND_SOURCES}/imgui_impl_opengl3.cpp PROPERTIES
  INCLUDE_DIRECTORIES /usr/include/imgui/backends COMPILE_OPTIONS "-w")
target_link_libraries(pd_display PUBLIC pd_render pd_geometry pd_drivers pd_opencv fmt::fmt nlohmann_json::nlohmann_json
  PkgConfig::GLFW PkgConfig::IMGUI)
target_include_directories(pd_display PUBLIC ${PROJECT_SOURCE_DIR})

add_library(pd_sim STATIC
  sim/standard_motion.cpp
  sim/scripted_operator.cpp
  sim/rig_sim.cpp
  sim/mock_remote_rig.cpp
  sim/mock_operator_rig.cpp
  sim/view_scoring.cpp
  sim/metrics_writer.cpp
  sim/recon_evaluation.cpp
  sim/kinematic_noise.cpp
  sim/statistics.cpp
  sim/rig_config.cpp
  sim/alignment_targets.cpp)
target_link_libraries(pd_sim PUBLIC pd_site pd_remote_model pd_mocks pd_render pd_recon pd_carve_follower pd_cli pd_display nlohmann_json::nlohmann_json
  PRIVATE pd_io)
target_include_directories(pd_sim PUBLIC ${PROJECT_SOURCE_DIR})

add_executable(pd-sim sim/pd_sim_main.cpp)
target_link_libraries(pd-sim PRIVATE pd_sim)

# pd-mockd: the mock WAM served on a real CAN interface, as its own process.
add_executable(pd-mockd mockd/pd_mockd_main.cpp)
target_link_libraries(pd-mockd PRIVATE pd_cli pd_linux_backends pd_mocks)

# pd-diag: the same tools on the real bus (SocketCAN) and on the simulated WAM.
add_executable(pd-diag diag/pd_diag_main.cpp diag/diag_bus.cpp diag/can_tool.cpp diag/candump_decode.cpp diag/wam_tool.cpp
  diag/hid_tool.cpp diag/diag_hid.cpp diag/camera_tool.cpp diag/keygen_tool.cpp diag/base_tool.cpp)
target_link_libraries(pd-diag PRIVATE pd_cli pd_linux_backends pd_mocks pd_master_config pd_sim pd_calib pd_link_net pd_io)

# The two sites as two programs over the network link (ZeroMQ, CURVE).
add_library(pd_link_flags STATIC common/link_flags.cpp)
target_link_libraries(pd_link_flags PUBLIC pd_cli pd_link_net)
# The real remote rig: the WAM on SocketCAN, the elbow camera on V4L2, the WAM's kinematics.
add_library(pd_wam_rig STATIC remote/wam_rig.cpp)
target_link_libraries(pd_wam_rig PUBLIC pd_geometry pd_linux_backends)
target_include_directories(pd_wam_rig PUBLIC ${PROJECT_SOURCE_DIR})
# pd-remote's parts (options, set-up, start, run, shutdown and its report), a library that
# tests drive without a process; the program is their main.
add_library(pd_remote_program STATIC remote/remote_program.cpp)
target_link_libraries(pd_remote_program PUBLIC pd_sim pd_link_flags pd_wam_rig)
target_include_directories(pd_remote_program PUBLIC ${PROJECT_SOURCE_DIR})
add_executable(pd-remote remote/pd_remote_main.cpp)
target_link_libraries(pd-remote PRIVATE pd_remote_program)
# pd-console's parts (options, set-up, run, shutdown and report) and its window, a library
# that tests drive without a process; the program is their main.
add_library(pd_console_program STATIC operator/console_program.cpp operator/console_window.cpp operator/mode_keys.cpp)
target_link_libraries(pd_console_program PUBLIC pd_sim pd_link_flags pd_display pd_opencv_video)
target_include_directories(pd_console_program PUBLIC ${PROJECT_SOURCE_DIR})
add_executable(pd-console operator/pd_console_main.cpp)
target_link_libraries(pd-console PRIVATE pd_console_program)
