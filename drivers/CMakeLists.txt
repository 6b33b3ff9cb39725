# Device interfaces, transports and drivers. Uses firmware_iface (and Eigen for the
# WAM transmission), nothing of core or mocks.
add_library(pd_drivers STATIC
  can/socketcan_bus.cpp
  hid/hidraw_device.cpp
  camera/camera_driver.cpp
  wam/wam_config.cpp
  wam/wam_driver.cpp
  phantom/phantom_driver.cpp)
target_link_libraries(pd_drivers PUBLIC pd_firmware_iface Eigen3::Eigen)
