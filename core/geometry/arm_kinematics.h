#pragma once
// Arm kinematics up to the camera: joint positions to the camera pose (through the
// hand-eye transform) and back.
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/geometry/pose.h"

namespace pd::geo {

class ArmKinematics {
 public:
  virtual ~ArmKinematics() = default;
  virtual int dof() const = 0;
  virtual Pose camera_pose(std::span<const double> q) const = 0;
  // Joint positions that put the camera at `camera` (or as near as the arm allows),
  // starting from `seed`; empty when no solution is near.
  virtual std::optional<std::vector<double>> solve(const Pose& camera, std::span<const double> seed) const = 0;
  // Distance from the base to the farthest point the camera can reach, for defaults
  // such as the plane warp's depth.
  virtual double reach() const = 0;
};

// The simulated 6-DOF camera carrier: gantry x, y, z (m) then wrist yaw, pitch, roll (rad),
// camera looking down (-z world) at zero wrist angles, offset by the hand-eye transform.
class GantryKinematics final : public ArmKinematics {
 public:
  explicit GantryKinematics(Pose T_flange_camera = Pose::Identity(), double reach = 1.0);
  int dof() const override { return 6; }
  Pose camera_pose(std::span<const double> q) const override;
  std::optional<std::vector<double>> solve(const Pose& camera, std::span<const double> seed) const override;
  double reach() const override { return reach_; }

 private:
  Pose T_flange_camera_;
  double reach_;
};

}  // namespace pd::geo
