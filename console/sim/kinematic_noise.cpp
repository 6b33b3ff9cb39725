#include "console/sim/kinematic_noise.h"

#include <numbers>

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

}  // namespace pd::sim
