#pragma once
// The plane that the plane-warp mode transfers the image through (paper, section II.1):
// at first parallel to the frame's image plane at a default depth (80% of the arm's reach),
// refit to known scene points as soon as there are any.
#include <optional>
#include <span>

#include "core/geometry/pose.h"

namespace pd::predict {

struct Plane {
  geo::Vec3 normal = geo::Vec3::UnitZ();   // unit, world frame
  double offset = 0.0;                      // normal . X = offset for points X on the plane
  double distance_to(const geo::Vec3& X) const { return normal.dot(X) - offset; }
};

// The plane at `depth` along the camera's optical axis, parallel to its image plane.
Plane fronto_parallel_plane(const geo::Pose& T_world_camera, double depth);

// Fits a plane to scene points as seen from `T_world_camera`: three or more points that span
// a plane give the least-squares plane; fewer (or collinear ones) keep the fronto-parallel
// orientation at their median depth. Empty when no point lies in front of the camera.
std::optional<Plane> fit_plane(std::span<const geo::Vec3> points_world, const geo::Pose& T_world_camera);

}  // namespace pd::predict
