#pragma once
// What the core sees of an arm (ros2_control style): an explicit lifecycle, state and
// command as plain data, joint space only. Kinematics live in core/geometry.
#include <cstdint>
#include <expected>
#include <string>
#include <vector>

#include "drivers/clock.h"

namespace pd::drivers {

enum class ArmLifecycle { Unconfigured, Configured, Active, Fault };

struct ArmState {
  TimePoint time{};
  std::vector<double> q;    // joint positions (rad, or m for prismatic joints)
  std::vector<double> qd;   // joint velocities
  ArmLifecycle lifecycle = ArmLifecycle::Unconfigured;
  bool stale = false;       // this cycle's positions did not arrive: q, qd are the last known
  bool powered = false;     // the motors have power (the safety system is ACTIVE)
  std::string fault;        // why, when lifecycle is Fault
};

struct ArmCommand {
  TimePoint time{};
  std::vector<double> q;
  std::vector<double> qd;
  std::vector<double> qdd;
};

struct ArmCounters {
  uint64_t cycles = 0;
  uint64_t missing_replies = 0;
  uint64_t bad_frames = 0;        // frames that failed to decode or came from no known puck
  uint64_t rejected_commands = 0; // wrong size or not finite
  uint64_t watchdog_holds = 0;
  uint64_t saturated_torques = 0;
  uint64_t late_replies = 0;      // replies that came after their cycle's timeout, dropped
  uint64_t error_frames = 0;      // CAN error frames (controller, protocol, bus-off) seen
  uint64_t limited_setpoints = 0; // cycles where the camera speed limit slowed the set-point
  uint64_t held_off_commands = 0; // cycles holding because the commands were far from the arm
  uint64_t bus_rx_overflows = 0;  // frames the kernel dropped before the driver read them (SO_RXQ_OVFL)
};

class Arm {
 public:
  virtual ~Arm() = default;
  virtual int dof() const = 0;
  virtual std::expected<void, std::string> configure() = 0;
  virtual std::expected<void, std::string> activate() = 0;
  // One control cycle: read positions, run the joint controller, send torques.
  virtual std::expected<ArmState, std::string> cycle() = 0;
  virtual std::expected<void, std::string> write(const ArmCommand& command) = 0;
  virtual std::expected<void, std::string> deactivate() = 0;
  virtual ArmState state() const = 0;
  virtual ArmCounters counters() const = 0;
};

}  // namespace pd::drivers
