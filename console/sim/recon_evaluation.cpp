#include "console/sim/recon_evaluation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

namespace pd::sim {

double trajectory_error_m(const std::vector<geo::Vec3>& estimated, const std::vector<geo::Vec3>& truth) {
  const size_t n = std::min(estimated.size(), truth.size());
  if (n < 3) return std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix3Xd a(3, n), b(3, n);
  for (size_t i = 0; i < n; ++i) {
    a.col(static_cast<long>(i)) = estimated[i];
    b.col(static_cast<long>(i)) = truth[i];
  }
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, false);
  const Eigen::Matrix3Xd aligned = (T.topLeftCorner<3, 3>() * a).colwise() + T.topRightCorner<3, 1>();
  return std::sqrt((aligned - b).colwise().squaredNorm().mean());
}

std::vector<double> point_errors_m(const recon::MapSnapshot& map, const mocks::SyntheticScene& scene) {
  std::vector<double> e;
  e.reserve(map.points.size());
  for (const auto& p : map.points) e.push_back(scene.distance_to_surface(p.X));
  return e;
}

}  // namespace pd::sim
