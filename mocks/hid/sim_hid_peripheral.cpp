#include "mocks/hid/sim_hid_peripheral.h"

#include <fmt/format.h>

namespace pd::mocks {

SimHidPeripheral::SimHidPeripheral(const Clock& clock, drivers::HidDeviceInfo info, std::vector<uint8_t> descriptor)
    : clock_(clock), info_(std::move(info)), descriptor_(std::move(descriptor)) {}

void SimHidPeripheral::unplug() {
  if (!plugged_) return;
  plugged_ = false;
  queue_.clear();
  ++faults_.unplugs;
}

void SimHidPeripheral::plug(bool power_cycled) {
  if (plugged_) return;
  plugged_ = true;
  ++plug_count_;
  on_plug(power_cycled);
}

void SimHidPeripheral::truncate_every(uint32_t n, size_t keep_bytes) {
  truncate_every_ = n;
  truncate_keep_ = keep_bytes;
}
void SimHidPeripheral::garbage_every(uint32_t n) { garbage_every_ = n; }
void SimHidPeripheral::stall_until(TimePoint t) { stalled_until_ = t; }

std::optional<std::vector<uint8_t>> SimHidPeripheral::next(TimePoint now) {
  const size_t before = queue_.size();
  produce(now, queue_);
  if (now < stalled_until_) {
    faults_.stalled += queue_.size() - before;
    queue_.resize(before);
  }
  while (queue_.size() > kHostQueueDepth) {
    queue_.pop_front();
    ++faults_.overflowed;
  }
  if (queue_.empty()) return std::nullopt;
  std::vector<uint8_t> r = std::move(queue_.front());
  queue_.pop_front();
  ++produced_;
  if (garbage_every_ && produced_ % garbage_every_ == 0) {
    std::uniform_int_distribution<int> len(1, 64), byte(0, 255);
    r.resize(static_cast<size_t>(len(rng_)));
    for (auto& b : r) b = static_cast<uint8_t>(byte(rng_));
    ++faults_.garbage;
  } else if (truncate_every_ && produced_ % truncate_every_ == 0 && r.size() > truncate_keep_) {
    r.resize(truncate_keep_);
    ++faults_.truncated;
  }
  return r;
}

std::expected<std::optional<std::vector<uint8_t>>, std::string> SimHidPeripheral::read(std::chrono::milliseconds) {
  if (!plugged_) return std::unexpected(fmt::format("{}: read: No such device", info_.path));
  return next(clock_.now());
}

std::expected<void, std::string> SimHidPeripheral::write(std::span<const uint8_t> report) {
  if (!plugged_) return std::unexpected(fmt::format("{}: write: No such device", info_.path));
  return consume(report);
}

namespace {

class SimHidHandle final : public drivers::HidDevice {
 public:
  SimHidHandle(SimHidPeripheral& d, uint32_t plug) : d_(d), plug_(plug) {}
  std::expected<std::optional<std::vector<uint8_t>>, std::string> read(std::chrono::milliseconds timeout) override {
    if (!alive()) return std::unexpected(fmt::format("{}: read: No such device", d_.info().path));
    return d_.read(timeout);
  }
  std::expected<void, std::string> write(std::span<const uint8_t> report) override {
    if (!alive()) return std::unexpected(fmt::format("{}: write: No such device", d_.info().path));
    return d_.write(report);
  }
  std::expected<std::vector<uint8_t>, std::string> report_descriptor() override { return d_.report_descriptor(); }
  std::string name() const override { return d_.info().path; }

 private:
  bool alive() const { return d_.plugged() && d_.plug_count() == plug_; }
  SimHidPeripheral& d_;
  uint32_t plug_;
};

}  // namespace

std::expected<std::vector<drivers::HidDeviceInfo>, std::string> SimHidBackend::enumerate() {
  std::vector<drivers::HidDeviceInfo> out;
  for (SimHidPeripheral* d : devices_)
    if (d->plugged()) out.push_back(d->info());
  return out;
}

std::expected<std::unique_ptr<drivers::HidDevice>, std::string> SimHidBackend::open(const drivers::HidDeviceInfo& info) {
  for (SimHidPeripheral* d : devices_)
    if (d->plugged() && d->info().path == info.path)
      return std::unique_ptr<drivers::HidDevice>(new SimHidHandle(*d, d->plug_count()));
  return std::unexpected(fmt::format("{}: open: No such device", info.path));
}

}  // namespace pd::mocks
