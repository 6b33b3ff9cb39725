# Device interfaces and the drivers behind them. Uses firmware_iface (and Eigen for the WAM
# transmission), nothing of core or mocks.
add_library(pd_drivers STATIC
  camera/camera_driver.cpp
  camera/jpeg_codec.cpp
  camera/camera_connection.cpp
  wam/wam_config.cpp
  wam/wam_model.cpp
  wam/setpoint_limiter.cpp
  wam/arm_loop.cpp
  wam/wam_driver.cpp
  hid/hid_connection.cpp
  phantom/phantom_kinematics.cpp
  phantom/phantom_driver.cpp
  hid6dof/hid6dof_driver.cpp)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
target_link_libraries(pd_drivers PUBLIC pd_firmware_iface Eigen3::Eigen Threads::Threads PRIVATE PkgConfig::TURBOJPEG)

# The real Linux transports, in a library of their own: only the programs link it, so the
# core cannot reach a backend even by accident.
add_library(pd_linux_backends STATIC
  can/socketcan_bus.cpp
  hid/hidapi_backend.cpp
  hid/uhid_device.cpp
  hid/uhid_replay.cpp
  v4l2/v4l2_source.cpp)
pkg_check_modules(HIDAPI REQUIRED IMPORTED_TARGET hidapi-hidraw)
target_link_libraries(pd_linux_backends PUBLIC pd_drivers PRIVATE PkgConfig::HIDAPI)
# The per-pixel format conversion only vectorizes with -O3's cost model (as the plane warp).
set_source_files_properties(camera/camera_driver.cpp PROPERTIES COMPILE_OPTIONS "-O3")
