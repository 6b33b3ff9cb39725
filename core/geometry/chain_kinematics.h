#pragma once
// A serial arm's kinematics up to a camera on one of its links: standard Denavit-Hartenberg
// rows (Rz(q) Tz(d) Tx(a) Rx(alpha)) for the joints up to that link, the base in the world,
// the camera in that link's frame. The inverse is damped least squares on the camera pose
// from the seed, within the joint limits: the nearest pose the arm can take, which for an
// elbow camera on four joints is in general not the one asked for.
#include <vector>

#include "core/geometry/arm_kinematics.h"

namespace pd::geo {

struct ChainJoint {
  double alpha = 0, a = 0, d = 0;   // standard DH, rad and m
  double q_min = -3.14, q_max = 3.14;
};

struct ChainSolveConfig {
  int iterations = 100;
  double damping = 0.05;            // of the least squares step (m)
  double rotation_weight_m = 0.2;   // a radian of camera turn counts as this much position
  double max_step_rad = 0.1;        // per iteration, in any joint
  // Residuals above these are no solution (empty); below, the nearest pose is returned.
  double max_position_error_m = 0.03, max_rotation_error_rad = 0.15;
};

class ChainKinematics final : public ArmKinematics {
 public:
  // `joints`: the chain up to the camera's link; the arm has `dof` joints in all (those past
  // the camera's link do not move it, and solve() keeps them at the seed).
  ChainKinematics(std::vector<ChainJoint> joints, int dof, Pose T_world_base, Pose T_link_camera, double reach,
                  ChainSolveConfig solve = {});
  int dof() const override { return dof_; }
  Pose camera_pose(std::span<const double> q) const override;
  std::optional<std::vector<double>> solve(const Pose& camera, std::span<const double> seed) const override;
  double reach() const override { return reach_; }

 private:
  std::vector<ChainJoint> joints_;
  int dof_;
  Pose T_world_base_, T_link_camera_;
  double reach_;
  ChainSolveConfig solve_;
};

}  // namespace pd::geo
