#include "console/sim/recon_evaluation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Geometry>

namespace pd::sim {

NoisyKinematics::NoisyKinematics(KinematicNoise noise, uint64_t seed) : noise_(noise), rng_(seed * 2654435761u + 17) {
  // A fixed direction for the hand-eye error, so that runs with one seed compare.
  const geo::Vec3 dt = geo::Vec3(0.6, -0.48, 0.64).normalized() * noise_.hand_eye_error_m;
  const geo::Vec3 dr = geo::Vec3(-0.36, 0.8, 0.48).normalized() * noise_.hand_eye_error_deg * std::numbers::pi / 180.0;
  hand_eye_error_ = geo::make_pose(geo::exp_rotation(dr), dt);
}

geo::Pose NoisyKinematics::report(const geo::Pose& T_world_camera) {
  std::normal_distribution<double> n(0.0, 1.0);
  const double sr = noise_.sigma_deg * std::numbers::pi / 180.0;
  const geo::Vec3 dt(n(rng_) * noise_.sigma_m, n(rng_) * noise_.sigma_m, n(rng_) * noise_.sigma_m);
  const geo::Vec3 dr(n(rng_) * sr, n(rng_) * sr, n(rng_) * sr);
  const geo::Pose T = T_world_camera * hand_eye_error_;
  return geo::make_pose(geo::exp_rotation(dr) * T.linear(), T.translation() + dt);
}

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

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double idx = p * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(idx);
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (idx - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

double median(std::vector<double> v) { return percentile(std::move(v), 0.5); }

}  // namespace pd::sim
