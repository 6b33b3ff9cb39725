#pragma once
// What the WAM driver believes about the arm it drives: which pucks, the transmission,
// limits and the nominal dynamics its joint controller compensates.
#include <chrono>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace pd::drivers {

struct WamConfig {
  std::string name;
  std::vector<int> puck_ids;        // joint i is driven through motor (puck) i
  Eigen::MatrixXd j2mp;             // motor angle = j2mp * joint position
  std::vector<double> joint_min, joint_max;
  std::vector<double> joint_speed_max;
  std::vector<double> inertia;      // nominal joint-space inertia, for the computed torque
  std::vector<double> damping;      // nominal viscous friction
  double bandwidth_hz = 12.0;       // closed-loop natural frequency of the joint controller
  std::chrono::microseconds period{2000};     // 500 Hz
  std::chrono::microseconds reply_timeout{800};
  std::chrono::milliseconds watchdog{20};     // hold position when no set-point for this long
  int max_missed_cycles = 5;        // consecutive cycles with missing replies before Fault

  // Barrett's 4-DOF WAM (no wrist), as on our Segway.
  static WamConfig wam4();
  // The simulated 6-DOF camera carrier of the paper's user study: a gantry (x, y, z)
  // with a yaw-pitch-roll wrist, driven by six pucks through lead screws and gears.
  static WamConfig carrier6();
};

}  // namespace pd::drivers
