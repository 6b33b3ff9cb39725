#include "core/teleop/pose_limiter.h"

#include <algorithm>
#include <cmath>

namespace pd::teleop {
namespace {

// One axis-free step of a velocity that chases `error` with a trapezoidal profile.
geo::Vec3 chase(const geo::Vec3& error, const geo::Vec3& v, double vmax, double amax, double dt) {
  const double e = error.norm();
  geo::Vec3 v_want = geo::Vec3::Zero();
  if (e > 1e-12) {
    // Fast enough to arrive, slow enough to stop on the target: v^2 = 2 a e, and never
    // overshoot within one step.
    const double speed = std::min({vmax, std::sqrt(2.0 * amax * e), e / dt});
    v_want = error / e * speed;
  }
  geo::Vec3 dv = v_want - v;
  const double dv_max = amax * dt;
  if (dv.norm() > dv_max) dv *= dv_max / dv.norm();
  return v + dv;
}

}  // namespace

PoseLimiter::PoseLimiter(PoseLimits limits, const geo::Pose& start) : limits_(limits), pose_(start) {}

void PoseLimiter::reset(const geo::Pose& pose) {
  pose_ = pose;
  v_.setZero();
  w_.setZero();
}

const geo::Pose& PoseLimiter::step(const geo::Pose& target, double dt) {
  if (dt <= 0) return pose_;
  v_ = chase(target.translation() - pose_.translation(), v_, limits_.max_speed, limits_.max_accel, dt);
  const geo::Vec3 rot_error = geo::log_rotation(target.linear() * pose_.linear().transpose());
  w_ = chase(rot_error, w_, limits_.max_angular_speed, limits_.max_angular_accel, dt);
  pose_ = geo::make_pose(geo::exp_rotation(w_ * dt) * pose_.linear(), pose_.translation() + v_ * dt);
  return pose_;
}

}  // namespace pd::teleop
