#include "core/predict/scene_plane.h"

#include <algorithm>
#include <vector>

#include <Eigen/SVD>

namespace pd::predict {

Plane fronto_parallel_plane(const geo::Pose& T_world_camera, double depth) {
  const geo::Vec3 axis = T_world_camera.linear().col(2);
  return {axis, axis.dot(T_world_camera.translation()) + depth};
}

std::optional<Plane> fit_plane(std::span<const geo::Vec3> points, const geo::Pose& T_world_camera) {
  std::vector<double> depths;
  const geo::Pose T_camera_world = T_world_camera.inverse();
  for (const auto& p : points) {
    const double z = (T_camera_world * p).z();
    if (z > 0) depths.push_back(z);
  }
  if (depths.empty()) return std::nullopt;
  if (points.size() >= 3) {
    geo::Vec3 mean = geo::Vec3::Zero();
    for (const auto& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    Eigen::MatrixXd A(points.size(), 3);
    for (size_t i = 0; i < points.size(); ++i) A.row(i) = (points[i] - mean).transpose();
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinV);
    const auto& s = svd.singularValues();
    // The second direction must be well spread, else the points are (nearly) on a line.
    if (s[1] > 1e-3 * std::max(s[0], 1e-12) && s[1] > 1e-6) {
      geo::Vec3 n = svd.matrixV().col(2).normalized();
      // Face the camera, so the warp knows which side is in front.
      if (n.dot(T_world_camera.linear().col(2)) < 0) n = -n;
      return Plane{n, n.dot(mean)};
    }
  }
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  return fronto_parallel_plane(T_world_camera, depths[depths.size() / 2]);
}

}  // namespace pd::predict
