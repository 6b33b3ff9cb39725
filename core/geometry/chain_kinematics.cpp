#include "core/geometry/chain_kinematics.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

namespace pd::geo {
namespace {

Pose dh(const ChainJoint& j, double q) {
  Pose T = Pose::Identity();
  T.rotate(Eigen::AngleAxisd(q, Vec3::UnitZ()));
  T.translate(Vec3(0, 0, j.d));
  T.translate(Vec3(j.a, 0, 0));
  T.rotate(Eigen::AngleAxisd(j.alpha, Vec3::UnitX()));
  return T;
}

}  // namespace

ChainKinematics::ChainKinematics(std::vector<ChainJoint> joints, int dof, Pose T_world_base, Pose T_link_camera,
                                 double reach, ChainSolveConfig solve)
    : joints_(std::move(joints)),
      dof_(std::max(dof, static_cast<int>(joints_.size()))),
      T_world_base_(T_world_base),
      T_link_camera_(T_link_camera),
      reach_(reach),
      solve_(solve) {}

Pose ChainKinematics::camera_pose(std::span<const double> q) const {
  Pose T = T_world_base_;
  for (size_t i = 0; i < joints_.size(); ++i) T = T * dh(joints_[i], i < q.size() ? q[i] : 0.0);
  return T * T_link_camera_;
}

std::optional<std::vector<double>> ChainKinematics::solve(const Pose& target, std::span<const double> seed) const {
  const int n = static_cast<int>(joints_.size());
  std::vector<double> q(seed.begin(), seed.end());
  q.resize(static_cast<size_t>(dof_), 0.0);
  // A joint the seed has outside its limits (an arm resting on its stops) may stay there: the
  // range widens to include it, as the driver's set-point limiter lets it.
  std::vector<double> lo(n), hi(n);
  for (int i = 0; i < n; ++i) {
    lo[i] = std::min(joints_[i].q_min, q[i]);
    hi[i] = std::max(joints_[i].q_max, q[i]);
  }
  if (!target.matrix().allFinite() || !std::all_of(q.begin(), q.end(), [](double v) { return std::isfinite(v); }))
    return std::nullopt;
  const double w = solve_.rotation_weight_m;
  Eigen::Matrix<double, 6, 1> e;
  auto error = [&](const Pose& T) {
    e.head<3>() = target.translation() - T.translation();
    e.tail<3>() = w * log_rotation(target.linear() * T.linear().transpose());
  };
  Eigen::MatrixXd J(6, n);
  for (int it = 0; it < solve_.iterations; ++it) {
    // The geometric Jacobian: joint i turns about frame i-1's z through its origin.
    std::vector<Pose> frames{T_world_base_};
    for (int i = 0; i < n; ++i) frames.push_back(frames.back() * dh(joints_[i], q[i]));
    const Pose T = frames.back() * T_link_camera_;
    error(T);
    if (e.head<3>().norm() < 1e-6 && e.tail<3>().norm() < 1e-6 * w) break;
    for (int i = 0; i < n; ++i) {
      const Vec3 z = frames[i].linear().col(2);
      J.block<3, 1>(0, i) = z.cross(T.translation() - frames[i].translation());
      J.block<3, 1>(3, i) = w * z;
    }
    const double l2 = solve_.damping * solve_.damping;
    const Eigen::VectorXd dq = J.transpose() * (J * J.transpose() + l2 * Eigen::Matrix<double, 6, 6>::Identity()).ldlt().solve(e);
    // Small steps: the answer stays on the seed's branch.
    const double scale = std::min(1.0, solve_.max_step_rad / std::max(dq.cwiseAbs().maxCoeff(), 1e-12));
    double moved = 0;
    for (int i = 0; i < n; ++i) {
      const double before = q[i];
      q[i] = std::clamp(q[i] + scale * dq[i], lo[i], hi[i]);
      moved += std::abs(q[i] - before);
    }
    if (moved < 1e-10) break;   // at the nearest the arm (and its limits) allows
  }
  error(camera_pose(q));
  if (e.head<3>().norm() > solve_.max_position_error_m || e.tail<3>().norm() / w > solve_.max_rotation_error_rad)
    return std::nullopt;
  return q;
}

}  // namespace pd::geo
