#pragma once
// Teleoperation: the master moves the desired camera pose, in the camera's own frame.
// - Position control (the Phantom): stylus motion since the clutch was released, scaled,
//   moves the camera from where it was then. Holding the clutch frees the master (the camera
//   stays); releasing it re-anchors, so the operator can reposition the hand.
// - Rate control (a SpaceMouse): deflection sets the camera's velocity; holding the clutch
//   stops it.
// For the physical 4-DOF WAM only the master's first three DOF (translation) drive the arm,
// as in the paper; for the simulated 6-DOF carrier, all six.
#include "core/geometry/pose.h"

namespace pd::teleop {

enum class TeleopDofs { all_six, translation_only };

struct TeleopConfig {
  double translation_scale = 4.0;   // camera metres per master metre
  double rotation_scale = 1.0;
  // Rate control: camera speed at full deflection.
  double rate_speed = 0.10;           // m/s
  double rate_angular_speed = 0.35;   // rad/s
  TeleopDofs dofs = TeleopDofs::all_six;
  // Master base axes (x right, y up, z toward the operator) in camera axes (x right, y down,
  // z forward): pushing the stylus away moves the camera forward.
  geo::Mat3 R_camera_master = geo::rot_x(3.14159265358979323846);
};

class TeleopMapping {
 public:
  TeleopMapping(TeleopConfig config, const geo::Pose& initial_camera);
  // One position-master sample; returns the desired camera pose.
  const geo::Pose& update(const geo::Pose& stylus, bool clutch_pressed);
  // Rate control over `dt` seconds: `rate` is (vx vy vz wx wy wz) in [-1, 1] in the master frame.
  const geo::Pose& update_rate(const Eigen::Matrix<double, 6, 1>& rate, bool clutch_pressed, double dt);
  const geo::Pose& desired() const { return desired_; }
  bool engaged() const { return engaged_; }
  // Forget the anchor: the next unclutched position sample re-anchors where the camera is
  // (after a reconnect the stylus may have moved while nobody was looking).
  void disengage() { engaged_ = false; }
  // Start again from where the camera is now (the arm's reported pose after a (re)connection):
  // what the operator did meanwhile, unseen, must not move it.
  void reset(const geo::Pose& camera) {
    desired_ = camera;
    engaged_ = false;
  }
  // The stylus pose that would command `camera` from the current anchors (the inverse map,
  // for scripted operators and tests).
  geo::Pose stylus_for(const geo::Pose& camera) const;
  // Anchors as if the master had just engaged at `stylus` with the camera at `camera`.
  void anchor(const geo::Pose& stylus, const geo::Pose& camera);
  const TeleopConfig& config() const { return config_; }

 private:
  TeleopConfig config_;
  geo::Pose desired_;
  geo::Pose anchor_stylus_ = geo::Pose::Identity();
  geo::Pose anchor_camera_;
  bool engaged_ = false;
};

}  // namespace pd::teleop
