# Wire formats only: pure functions, no I/O; std and fmt only.
add_library(pd_firmware_iface STATIC
  puck_protocol.cpp
  puck_properties.cpp
  phantom_hid_report.cpp
  hid_descriptor.cpp
  spacemouse_hid.cpp
  hid_recording.cpp
  candump.cpp
  can_error.cpp
  safety_pendant.cpp
  puck_traffic.cpp
  segway_rmp.cpp
  rmp_traffic.cpp)
target_include_directories(pd_firmware_iface PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pd_firmware_iface PUBLIC fmt::fmt)
