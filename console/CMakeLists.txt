# The programs, and the simulation that pd-sim runs (a library, so tests can drive it).
add_library(pd_sim STATIC
  sim/standard_motion.cpp
  sim/scripted_operator.cpp
  sim/rig_sim.cpp
  sim/metrics_writer.cpp
  sim/rig_config.cpp
  common/cli.cpp)
target_link_libraries(pd_sim PUBLIC pd_site pd_mocks pd_render nlohmann_json::nlohmann_json)
target_include_directories(pd_sim PUBLIC ${PROJECT_SOURCE_DIR})

add_executable(pd-sim sim/pd_sim_main.cpp)
target_link_libraries(pd-sim PRIVATE pd_sim)

add_executable(pd-diag diag/pd_diag_main.cpp)
target_link_libraries(pd-diag PRIVATE pd_firmware_iface)
