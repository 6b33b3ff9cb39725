#pragma once
// Position-control teleoperation: master stylus motion, scaled and expressed in the camera's
// frame, moves the desired camera pose. Holding the clutch button frees the master (the
// camera stays); releasing it re-anchors, so the operator can reposition the hand.
#include "core/geometry/pose.h"

namespace pd::teleop {

struct TeleopConfig {
  double translation_scale = 4.0;   // camera metres per master metre
  double rotation_scale = 1.0;
  // Master base axes (x right, y up, z toward the operator) in camera axes (x right, y down,
  // z forward): pushing the stylus away moves the camera forward.
  geo::Mat3 R_camera_master = geo::rot_x(3.14159265358979323846);
};

class TeleopMapping {
 public:
  TeleopMapping(TeleopConfig config, const geo::Pose& initial_camera);
  // One master sample; returns the desired camera pose.
  const geo::Pose& update(const geo::Pose& stylus, bool clutch_pressed);
  const geo::Pose& desired() const { return desired_; }
  bool engaged() const { return engaged_; }
  // The stylus pose that would command `camera` from the current anchors (the inverse map,
  // for scripted operators and tests).
  geo::Pose stylus_for(const geo::Pose& camera) const;
  // Anchors as if the master had just engaged at `stylus` with the camera at `camera`.
  void anchor(const geo::Pose& stylus, const geo::Pose& camera);

 private:
  TeleopConfig config_;
  geo::Pose desired_;
  geo::Pose anchor_stylus_ = geo::Pose::Identity();
  geo::Pose anchor_camera_;
  bool engaged_ = false;
};

}  // namespace pd::teleop
