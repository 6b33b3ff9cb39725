#pragma once
// A point from two views with known poses (linear triangulation, then checks).
#include <optional>

#include <Eigen/Core>

#include "core/geometry/pose.h"

namespace pd::recon {

struct Triangulated {
  geo::Vec3 X;
  double parallax_rad = 0;   // angle between the two rays at the point
  double error_a = 0, error_b = 0;   // reprojection errors on the normalized plane
  double depth_a = 0, depth_b = 0;
};

// xa, xb: undistorted normalized coordinates in cameras T_world_a and T_world_b. Empty when the
// rays are parallel or the point is behind either camera.
std::optional<Triangulated> triangulate(const geo::Pose& T_world_a, const Eigen::Vector2d& xa,
                                        const geo::Pose& T_world_b, const Eigen::Vector2d& xb);

// E with x_b^T E x_a = 0 for rays x_a, x_b (normalized) of one point seen from a and b:
// E x_a is x_a's epipolar line on b's normalized plane.
geo::Mat3 essential_matrix(const geo::Pose& T_world_a, const geo::Pose& T_world_b);

// Distance of xb from the epipolar line of xa, on b's normalized plane.
double epipolar_distance(const geo::Pose& T_world_a, const Eigen::Vector2d& xa, const geo::Pose& T_world_b,
                         const Eigen::Vector2d& xb);

}  // namespace pd::recon
