#include "mocks/wam/sim_arm.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace pd::mocks {

SimArmSpec SimArmSpec::wam4() {
  SimArmSpec s;
  for (int i = 1; i <= 4; ++i) s.pucks.push_back({.id = i, .firmware = 200, .cts = 4096, .ipnm = 2700, .pidx = i});
  s.j2mp.resize(4, 4);
  s.j2mp << -42.0, 0, 0, 0, 0, 28.25, -16.8155, 0, 0, -28.25, -16.8155, 0, 0, 0, 0, -18.0;
  s.inertia = {0.9, 1.2, 0.25, 0.1};
  s.damping = {0.5, 0.5, 0.3, 0.2};
  s.joint_min = {-2.6, -2.0, -2.8, -0.9};
  s.joint_max = {2.6, 2.0, 2.8, 3.1};
  s.joint_speed_max = {3.0, 3.0, 3.0, 3.0};
  s.q0 = {0.0, -1.9, 0.0, 3.0};
  return s;
}

SimArmSpec SimArmSpec::carrier6(std::vector<double> q0) {
  SimArmSpec s;
  for (int i = 1; i <= 6; ++i)
    s.pucks.push_back({.id = i, .firmware = 200, .cts = 4096, .ipnm = 20000, .pidx = i <= 4 ? i : i - 4});
  const double screw = 2.0 * std::numbers::pi / 0.020, gear = 20.0;
  s.j2mp = Eigen::MatrixXd::Zero(6, 6);
  s.j2mp.diagonal() << screw, screw, screw, gear, gear, gear;
  s.inertia = {6.0, 6.0, 6.0, 0.05, 0.05, 0.05};
  s.damping = {4.0, 4.0, 4.0, 0.02, 0.02, 0.02};
  s.joint_min = {-0.8, -0.8, 0.2, -3.1, -1.2, -1.2};
  s.joint_max = {0.8, 0.8, 1.4, 3.1, 1.2, 1.2};
  s.joint_speed_max = {1.0, 1.0, 1.0, 3.0, 3.0, 3.0};
  s.q0 = std::move(q0);
  return s;
}

SimArm::SimArm(SimArmSpec spec) : spec_(std::move(spec)) {
  for (const auto& p : spec_.pucks) {
    pucks_.push_back(std::make_unique<SimPuck>(p));
    bus_.attach(*pucks_.back());
  }
  q_ = spec_.q0;
  q_.resize(pucks_.size(), 0.0);
  qd_.assign(pucks_.size(), 0.0);
  publish_positions();
}

void SimArm::publish_positions() {
  Eigen::Map<const Eigen::VectorXd> q(q_.data(), dof());
  const Eigen::VectorXd motor = spec_.j2mp * q;
  for (int i = 0; i < dof(); ++i) {
    const double counts = motor[i] * pucks_[i]->get(fw::puck::Property::CTS) / (2.0 * std::numbers::pi);
    pucks_[i]->set_position_counts(static_cast<int32_t>(std::lround(counts)));
  }
}

void SimArm::step(double dt) {
  const int n = dof();
  Eigen::VectorXd motor_torque(n);
  for (int i = 0; i < n; ++i) motor_torque[i] = pucks_[i]->motor_torque();
  const Eigen::VectorXd joint_torque = spec_.j2mp.transpose() * motor_torque;
  for (int i = 0; i < n; ++i) {
    const double qdd = (joint_torque[i] - spec_.damping[i] * qd_[i]) / spec_.inertia[i];
    qd_[i] = std::clamp(qd_[i] + qdd * dt, -spec_.joint_speed_max[i], spec_.joint_speed_max[i]);
    q_[i] += qd_[i] * dt;
    // Hard stops: the joint cannot pass them.
    if (q_[i] < spec_.joint_min[i] || q_[i] > spec_.joint_max[i]) {
      q_[i] = std::clamp(q_[i], spec_.joint_min[i], spec_.joint_max[i]);
      qd_[i] = 0.0;
    }
  }
  publish_positions();
}

}  // namespace pd::mocks
