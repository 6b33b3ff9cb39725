#pragma once
// What the core sees of the operator's master: joint angles, buttons, force output.
// Kinematics (joint angles to stylus pose) live in core/geometry.
#include <array>
#include <chrono>
#include <cstdint>
#include <expected>
#include <optional>
#include <string>

#include "drivers/clock.h"

namespace pd::drivers {

struct MasterState {
  TimePoint time{};
  uint16_t sequence = 0;
  std::array<double, 6> joints{};   // rad: 3 actuated, 3 gimbal
  bool button1 = false;             // clutch
  bool button2 = false;
  bool in_inkwell = false;
  bool homed = false;               // this driver has measured the encoder zeros
  bool device_fault = false;        // the bridge reports an encoder fault or overheating
};

struct MasterCounters {
  uint64_t reports = 0;
  uint64_t bad_reports = 0;      // failed to decode: counted and dropped
  uint64_t sequence_gaps = 0;    // reports lost between two received ones
  uint64_t out_of_order = 0;     // a repeated or older sequence number
  uint64_t device_faults = 0;    // reports flagged with an encoder fault or overheating
  uint64_t read_errors = 0;
};

class MasterDevice {
 public:
  virtual ~MasterDevice() = default;
  // The next report, decoded; empty when none came within the timeout.
  virtual std::expected<std::optional<MasterState>, std::string> read(std::chrono::milliseconds timeout) = 0;
  // Force at the tip per actuated axis (N); clamped to the device limit.
  virtual std::expected<void, std::string> set_force(const std::array<double, 3>& newtons, bool enable) = 0;
  virtual MasterCounters counters() const = 0;
};

}  // namespace pd::drivers
