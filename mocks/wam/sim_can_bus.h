#pragma once
// A simulated CAN bus: the host's CanBus on one side, simulated nodes on the other. Every
// frame the host sends reaches every node (as on a real bus); nodes answer into the host's
// receive queue. Synchronous: replies are there as soon as send() returns.
#include <deque>
#include <functional>
#include <vector>

#include "drivers/can/can_bus.h"

namespace pd::mocks {

class SimCanNode {
 public:
  virtual ~SimCanNode() = default;
  // Handle one frame seen on the bus; append any answers to `replies`.
  virtual void on_frame(const fw::CanFrame& frame, std::vector<fw::CanFrame>& replies) = 0;
};

struct SimBusCounters {
  uint64_t host_frames = 0;
  uint64_t node_frames = 0;
};

class SimCanBus final : public drivers::CanBus {
 public:
  void attach(SimCanNode& node) { nodes_.push_back(&node); }
  std::expected<void, std::string> send(const fw::CanFrame& frame) override;
  std::expected<std::optional<fw::CanFrame>, std::string> receive(std::chrono::microseconds timeout) override;
  std::string name() const override { return "sim"; }
  // Every frame on the bus in order, when recording is on (for tests and `can dump`).
  void record(bool on) { recording_ = on; }
  // Called with every frame on the bus as it goes by (for logs such as pd-sim --can-log).
  void set_tap(std::function<void(const fw::CanFrame&)> tap) { tap_ = std::move(tap); }
  const std::vector<fw::CanFrame>& log() const { return log_; }
  const SimBusCounters& counters() const { return counters_; }

 private:
  std::vector<SimCanNode*> nodes_;
  std::deque<fw::CanFrame> to_host_;
  bool recording_ = false;
  std::function<void(const fw::CanFrame&)> tap_;
  std::vector<fw::CanFrame> log_;
  SimBusCounters counters_;
};

}  // namespace pd::mocks
