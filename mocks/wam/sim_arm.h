#pragma once
// The simulated arm: pucks on a simulated CAN bus, driving joint dynamics (inertia, viscous
// friction, hard joint stops, motor speed limits) through the transmission. This is the
// physical truth the driver must discover over the wire; it shares no state with the driver.
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "mocks/wam/sim_can_bus.h"
#include "mocks/wam/sim_puck.h"

namespace pd::mocks {

struct SimArmSpec {
  std::vector<SimPuckSpec> pucks;   // joint i is driven by motor i
  Eigen::MatrixXd j2mp;             // motor angle = j2mp * joint position
  std::vector<double> inertia, damping;
  std::vector<double> joint_min, joint_max, joint_speed_max;
  std::vector<double> q0;           // where the arm rests at power-up

  // Barrett's 4-DOF WAM.
  static SimArmSpec wam4();
  // The paper's simulated 6-DOF camera carrier.
  static SimArmSpec carrier6(std::vector<double> q0);
};

class SimArm {
 public:
  explicit SimArm(SimArmSpec spec);
  SimCanBus& bus() { return bus_; }
  // Advances the physics by dt under the torques the pucks were last sent.
  void step(double dt);
  const std::vector<double>& q() const { return q_; }
  const std::vector<double>& qd() const { return qd_; }
  SimPuck& puck(int joint) { return *pucks_[joint]; }
  int dof() const { return static_cast<int>(q_.size()); }

 private:
  void publish_positions();
  SimArmSpec spec_;
  SimCanBus bus_;
  std::vector<std::unique_ptr<SimPuck>> pucks_;
  std::vector<double> q_, qd_;
};

}  // namespace pd::mocks
