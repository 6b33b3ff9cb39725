#pragma once
// Structure warp's surface before the carving has one (paper, section II.2): the map points
// the newest frame sees, triangulated in its image (2D Delaunay), lifted to their 3D
// positions. Triangles that would bridge a depth jump (long, or seen edge-on) are left out, so
// the surface hugs the scene instead of stretching over its gaps.
#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/camera_model.h"
#include "core/geometry/pose.h"

namespace pd::predict {

struct PointSurface {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<uint32_t, 3>> triangles;
};

struct PointSurfaceConfig {
  double max_edge_m = 0.12;          // no triangle side longer than this
  double max_depth_ratio = 1.25;     // nor one whose vertices' depths differ by more than this factor
  float min_facing_cos = 0.26f;      // nor one seen more edge-on than 75 degrees
};

PointSurface triangulate_in_view(const std::vector<geo::Vec3>& points_world, const geo::Pose& T_world_camera,
                                 const geo::CameraIntrinsics& camera, const PointSurfaceConfig& config = {});

}  // namespace pd::predict
