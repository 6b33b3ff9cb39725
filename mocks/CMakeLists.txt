# The other side of each transport, speaking the real wire formats through firmware_iface.
add_library(pd_mocks STATIC
  wam/sim_can_bus.cpp
  wam/sim_puck.cpp
  wam/sim_safety_puck.cpp
  wam/sim_arm.cpp
  wam/puck_server.cpp
  hid/sim_hid_peripheral.cpp
  hid/sim_spacemouse.cpp
  phantom/sim_phantom_bridge.cpp
  scene/synthetic_scene.cpp
  scene/scene_renderer.cpp
  camera/sim_camera_source.cpp
  camera/chessboard_view.cpp)
target_link_libraries(pd_mocks PUBLIC pd_firmware_iface pd_drivers pd_geometry pd_render pd_opencv)
