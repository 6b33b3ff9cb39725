#pragma once
// The device side of a simulated HID device: it serves a report descriptor, produces input
// reports on the simulated clock and takes output reports, with the faults real USB devices
// show: unplugging (reads fail, the device leaves the bus until plugged back, possibly power
// cycled), truncated reports, garbage, and stalls (reports that fall due during a stall are
// lost, as from a device whose endpoint stopped). It is a HidDevice itself (for code that
// opens it directly) and can sit on a SimHidBackend, which enumerates and opens it like a bus.
#include <cstdint>
#include <deque>
#include <memory>
#include <random>

#include "drivers/clock.h"
#include "drivers/hid/hid_device.h"

namespace pd::mocks {

struct SimHidFaultCounters {
  uint64_t truncated = 0;
  uint64_t garbage = 0;
  uint64_t stalled = 0;   // reports lost to stalls
  uint64_t unplugs = 0;
  uint64_t overflowed = 0;   // dropped because the host did not read in time
};

class SimHidPeripheral : public drivers::HidDevice {
 public:
  // Reports a host has not read yet: Linux's hidraw keeps 64 per open node, then drops the oldest.
  static constexpr size_t kHostQueueDepth = 64;

  SimHidPeripheral(const Clock& clock, drivers::HidDeviceInfo info, std::vector<uint8_t> descriptor);

  // HidDevice, used directly: fails while unplugged, like a hidraw node that went away.
  std::expected<std::optional<std::vector<uint8_t>>, std::string> read(std::chrono::milliseconds timeout) override;
  std::expected<void, std::string> write(std::span<const uint8_t> report) override;
  std::expected<std::vector<uint8_t>, std::string> report_descriptor() override { return descriptor_; }
  std::string name() const override { return info_.path; }

  const drivers::HidDeviceInfo& info() const { return info_; }
  bool plugged() const { return plugged_; }
  uint32_t plug_count() const { return plug_count_; }   // handles opened before a replug stay dead

  // Fault knobs.
  void unplug();
  // Back on the bus; a power-cycled device restarts its state (see on_plug).
  void plug(bool power_cycled);
  void truncate_every(uint32_t n, size_t keep_bytes);   // every n-th report cut to keep_bytes; 0 stops
  void garbage_every(uint32_t n);                        // every n-th report replaced by noise; 0 stops
  void stall_until(TimePoint t);
  const SimHidFaultCounters& fault_counters() const { return faults_; }

 protected:
  // Reports due by `now`, oldest first (a device with nothing new returns none).
  virtual void produce(TimePoint now, std::deque<std::vector<uint8_t>>& out) = 0;
  virtual std::expected<void, std::string> consume(std::span<const uint8_t> report) = 0;
  // Called when plugged back in; reports that fell due while unplugged were never sent.
  virtual void on_plug(bool power_cycled) { (void)power_cycled; }
  const Clock& clock_;

 private:
  friend class SimHidBackend;
  std::optional<std::vector<uint8_t>> next(TimePoint now);
  drivers::HidDeviceInfo info_;
  std::vector<uint8_t> descriptor_;
  std::deque<std::vector<uint8_t>> queue_;
  bool plugged_ = true;
  uint32_t plug_count_ = 1;
  uint32_t truncate_every_ = 0, garbage_every_ = 0;
  size_t truncate_keep_ = 0;
  uint64_t produced_ = 0;
  TimePoint stalled_until_{};
  std::mt19937 rng_{12345};
  SimHidFaultCounters faults_;
};

// A bus of simulated devices: enumerates the plugged ones and opens handles to them. A handle
// dies when its device is unplugged (reads and writes fail) and stays dead after a replug;
// the caller must reopen, as with hidraw.
class SimHidBackend final : public drivers::HidBackend {
 public:
  void add(SimHidPeripheral& device) { devices_.push_back(&device); }
  std::expected<std::vector<drivers::HidDeviceInfo>, std::string> enumerate() override;
  std::expected<std::unique_ptr<drivers::HidDevice>, std::string> open(const drivers::HidDeviceInfo& info) override;
  std::string name() const override { return "sim-hid"; }

 private:
  std::vector<SimHidPeripheral*> devices_;
};

}  // namespace pd::mocks
