#pragma once
// Moves a camera pose toward a target with bounded linear and angular speed and
// acceleration, so the arm never carries the camera faster than it may (the paper's
// simulated WAM: 30 cm/s and 45 deg/s) and set-points stay smooth for the joint controller.
#include "core/geometry/pose.h"

namespace pd::teleop {

struct PoseLimits {
  double max_speed = 0.30;                 // m/s
  double max_angular_speed = 0.785398;     // rad/s (45 deg/s)
  double max_accel = 1.5;                  // m/s^2
  double max_angular_accel = 3.0;          // rad/s^2
};

class PoseLimiter {
 public:
  PoseLimiter(PoseLimits limits, const geo::Pose& start);
  const geo::Pose& step(const geo::Pose& target, double dt);
  const geo::Pose& pose() const { return pose_; }
  const geo::Vec3& velocity() const { return v_; }           // world frame, m/s
  const geo::Vec3& angular_velocity() const { return w_; }   // world frame, rad/s
  void reset(const geo::Pose& pose);

 private:
  PoseLimits limits_;
  geo::Pose pose_;
  geo::Vec3 v_ = geo::Vec3::Zero();
  geo::Vec3 w_ = geo::Vec3::Zero();
};

}  // namespace pd::teleop
