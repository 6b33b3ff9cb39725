#pragma once
// What the core sees of the operator's master, whatever the device: a position master (the
// Phantom: the stylus pose) or a rate master (a SpaceMouse or any 6-DOF HID controller: a
// deflection per axis), its buttons and clutch, and whether the device is there.
#include <array>
#include <chrono>
#include <cstdint>
#include <expected>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "drivers/clock.h"

namespace pd::drivers {

enum class MasterControl : uint8_t { position, rate };

struct MasterState {
  TimePoint time{};
  uint32_t sequence = 0;            // the device's counter where it has one
  uint32_t lost_before = 0;         // reports lost just before this one (sequence gap)
  MasterControl control = MasterControl::position;
  // Position masters: the stylus in the master's base frame (x right, y up, z toward the operator).
  Eigen::Isometry3d stylus = Eigen::Isometry3d::Identity();
  // Rate masters: deflection in [-1, 1] after the dead-band, as (vx vy vz wx wy wz) in the
  // same master frame.
  Eigen::Matrix<double, 6, 1> rate = Eigen::Matrix<double, 6, 1>::Zero();
  TimePoint rate_time{};            // rate masters: when axis data last arrived (buttons do not count)
  std::array<double, 6> joints{};   // rad (Phantom: 3 actuated, 3 gimbal)
  uint32_t buttons = 0;             // bit k: button k+1 held
  bool button1 = false;
  bool button2 = false;
  bool clutch = false;              // the clutch button is held
  bool in_inkwell = false;
  bool homed = false;               // joint zeros known (rate masters: always)
  bool device_fault = false;        // the device reports a fault
  uint32_t epoch = 0;               // the connection this came over: changes on reconnect
};

struct MasterCounters {
  uint64_t reports = 0;
  uint64_t bad_reports = 0;      // failed to decode or implausible: counted and dropped
  uint64_t implausible_reports = 0;   // decoded, but moving a joint faster than a hand can
  uint64_t sequence_gaps = 0;    // reports lost between two received ones
  uint64_t out_of_order = 0;     // a repeated or older sequence number
  uint64_t device_faults = 0;    // reports flagged with a device fault
  uint64_t read_errors = 0;      // transport errors (each disconnection is one)
  uint64_t reconnects = 0;       // the device came back after a disconnection
  uint64_t homing_lost = 0;      // came back not homed (power cycled): zeros dropped
};

class MasterDevice {
 public:
  virtual ~MasterDevice() = default;
  // The next report, decoded; empty when none came within the timeout. An error means the
  // report was bad or the device went away (the next reads say nothing until it returns).
  virtual std::expected<std::optional<MasterState>, std::string> read(std::chrono::milliseconds timeout) = 0;
  // Force at the tip per actuated axis (N), clamped to the device limit; devices without
  // force output accept only zero force with motors disabled.
  virtual std::expected<void, std::string> set_force(const std::array<double, 3>& newtons, bool enable) = 0;
  virtual MasterCounters counters() const = 0;
  virtual MasterControl control() const = 0;
};

}  // namespace pd::drivers
