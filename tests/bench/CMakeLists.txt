add_executable(plane_warp_bench plane_warp_bench.cpp)
target_link_libraries(plane_warp_bench PRIVATE pd_predict benchmark::benchmark)

add_executable(wam_cycle_bench wam_cycle_bench.cpp)
target_link_libraries(wam_cycle_bench PRIVATE pd_mocks pd_drivers benchmark::benchmark)

add_executable(wam_loop_bench wam_loop_bench.cpp)
target_link_libraries(wam_loop_bench PRIVATE pd_mocks pd_drivers)

add_executable(carve_bench carve_bench.cpp)
target_link_libraries(carve_bench PRIVATE pd_carve pd_test_support)

add_executable(master_hid_bench master_hid_bench.cpp)
target_link_libraries(master_hid_bench PRIVATE pd_drivers benchmark::benchmark)

add_executable(master_loop_bench master_loop_bench.cpp)
target_link_libraries(master_loop_bench PRIVATE pd_site pd_mocks)

add_executable(camera_decode_bench camera_decode_bench.cpp)
target_link_libraries(camera_decode_bench PRIVATE pd_drivers pd_opencv benchmark::benchmark)

add_executable(recon_bench recon_bench.cpp)
target_link_libraries(recon_bench PRIVATE pd_test_motion_camera benchmark::benchmark)

add_executable(model_render_bench model_render_bench.cpp)
target_link_libraries(model_render_bench PRIVATE pd_predict pd_mocks)

add_executable(link_bench link_bench.cpp)
target_link_libraries(link_bench PRIVATE pd_link_net pd_sim)

add_executable(model_sync_bench model_sync_bench.cpp)
target_link_libraries(model_sync_bench PRIVATE pd_site)

add_executable(console_window_bench console_window_bench.cpp)
target_link_libraries(console_window_bench PRIVATE pd_display)
