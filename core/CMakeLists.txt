# The PD engine. Knows devices only through drivers' interfaces; never a backend.
add_library(pd_geometry STATIC
  geometry/pose.cpp
  geometry/camera_model.cpp
  geometry/arm_kinematics.cpp
  geometry/chain_kinematics.cpp)
target_link_libraries(pd_geometry PUBLIC Eigen3::Eigen)
target_include_directories(pd_geometry PUBLIC ${PROJECT_SOURCE_DIR})

# Reading the files people name on the command line, bounded, each mistake a clear error.
add_library(pd_io STATIC io/bounded_file.cpp)
target_link_libraries(pd_io PUBLIC fmt::fmt)
target_include_directories(pd_io PUBLIC ${PROJECT_SOURCE_DIR})

add_library(pd_teleop STATIC
  teleop/teleop_mapping.cpp
  teleop/pose_limiter.cpp)
target_link_libraries(pd_teleop PUBLIC pd_geometry pd_drivers)

add_subdirectory(link)

add_library(pd_render STATIC
  render/egl_context.cpp
  render/gl_program.cpp
  render/offscreen_target.cpp
  render/lens_camera.cpp)
target_link_libraries(pd_render PUBLIC PkgConfig::EGL PkgConfig::GLES fmt::fmt pd_geometry)
target_include_directories(pd_render PUBLIC ${PROJECT_SOURCE_DIR})

add_library(pd_predict STATIC
  predict/scene_plane.cpp
  predict/plane_warp.cpp
  predict/image_quality.cpp
  predict/predictor.cpp
  predict/keyframe_ranking.cpp
  predict/model_renderer.cpp
  predict/mode_selector.cpp
  predict/point_surface.cpp
  predict/view_pipeline.cpp)
target_link_libraries(pd_predict PUBLIC pd_geometry pd_drivers pd_opencv pd_render)
# The warp's per-pixel loops only vectorize with the full cost model (-O2's "very cheap"
# model refuses loops of unknown length).
set_source_files_properties(predict/plane_warp.cpp PROPERTIES COMPILE_OPTIONS "-O3")

# Free-space carving on CGAL's Delaunay triangulation: CGAL stays inside this library's one
# translation unit (its headers cost a minute a file).
find_package(CGAL REQUIRED)
add_library(pd_carve STATIC carve/carver.cpp)
# Its walks' plane tests are most of a keyframe's carving time; -O3 runs them in about 10%
# fewer instructions.
# Not in a sanitizer build, which keeps its -O1 (a fraction of -O3's compile time).
if(NOT PD_SANITIZE)
  set_source_files_properties(carve/carver.cpp PROPERTIES COMPILE_OPTIONS "$<$<NOT:$<CONFIG:Debug>>:-O3>")
elseif(PD_SANITIZE MATCHES "undefined")
  # CGAL 5.5's segment traverser negates orientations it has not computed yet (its own comment
  # says so, Triangulation_segment_traverser_3_impl.h:518; the traverser was reworked for CGAL
  # 6): UBSan's enum and signed-overflow checks fire inside CGAL's headers. Recoverable in this
  # file alone, so that tests/sanitizers/ubsan.supp can name those headers; any other finding
  # still halts the test (UBSAN_OPTIONS=halt_on_error=1).
  set_source_files_properties(carve/carver.cpp PROPERTIES COMPILE_OPTIONS
    "-fsanitize-recover=enum,signed-integer-overflow")
endif()
target_link_libraries(pd_carve PUBLIC Eigen3::Eigen fmt::fmt PRIVATE CGAL::CGAL)
target_include_directories(pd_carve PUBLIC ${PROJECT_SOURCE_DIR})

# Camera and hand-eye calibration (OpenCV's calib3d).
add_library(pd_calib STATIC calib/camera_calibration.cpp)
target_link_libraries(pd_calib PUBLIC pd_geometry pd_opencv opencv_calib3d fmt::fmt)

add_library(pd_site STATIC
  site/remote_site.cpp
  site/operator_site.cpp
  site/model_sync.cpp)
target_link_libraries(pd_site PUBLIC pd_teleop pd_link pd_predict pd_drivers)

# Online reconstruction (tracking, mapping, keyframes). Ceres stays inside pose_solver.cpp and
# bundle_adjustment.cpp (its headers are heavy).
find_package(Ceres REQUIRED)
find_package(ZLIB REQUIRED)
# Files that survive a crash: checked, durable files and the keyframe store's tiers.
add_library(pd_store STATIC
  store/checked_file.cpp
  store/keyframe_store.cpp)
target_link_libraries(pd_store PUBLIC pd_geometry pd_drivers pd_opencv fmt::fmt PRIVATE ZLIB::ZLIB)

add_library(pd_recon STATIC
  recon/features.cpp
  recon/triangulation.cpp
  recon/pose_solver.cpp
  recon/bundle_adjustment.cpp
  recon/keyframe_policy.cpp
  recon/map.cpp
  recon/map_file.cpp
  recon/tracker.cpp
  recon/mapper.cpp
  recon/reconstruction.cpp)
target_link_libraries(pd_recon PUBLIC pd_geometry pd_drivers pd_opencv opencv_features2d opencv_calib3d fmt::fmt
  PRIVATE pd_store Ceres::ceres)

# The carving that follows the reconstruction's events.
add_library(pd_carve_follower STATIC carve/map_follower.cpp)
target_link_libraries(pd_carve_follower PUBLIC pd_carve pd_recon)

# The remote site's model (reconstruction and carving) in the form the link carries.
add_library(pd_remote_model STATIC site/remote_model.cpp site/map_keeper.cpp)
target_link_libraries(pd_remote_model PUBLIC pd_site pd_carve_follower pd_store)
