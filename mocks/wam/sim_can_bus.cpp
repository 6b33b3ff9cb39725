#include "mocks/wam/sim_can_bus.h"

namespace pd::mocks {

std::expected<void, std::string> SimCanBus::send(const fw::CanFrame& frame) {
  if (frame.len > 8) return std::unexpected(std::string("sim: frame longer than 8 bytes"));
  ++counters_.host_frames;
  if (recording_) log_.push_back(frame);
  if (tap_) tap_(frame);
  std::vector<fw::CanFrame> replies;
  for (auto* n : nodes_) n->on_frame(frame, replies);
  for (auto& r : replies) {
    ++counters_.node_frames;
    if (recording_) log_.push_back(r);
    if (tap_) tap_(r);
    to_host_.push_back(r);
  }
  return {};
}

std::expected<std::optional<fw::CanFrame>, std::string> SimCanBus::receive(std::chrono::microseconds) {
  if (to_host_.empty()) return std::optional<fw::CanFrame>{};
  fw::CanFrame f = to_host_.front();
  to_host_.pop_front();
  return std::optional<fw::CanFrame>{f};
}

}  // namespace pd::mocks
