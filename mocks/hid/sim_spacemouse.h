#pragma once
// A simulated 3Dconnexion SpaceMouse: serves the split (SpaceNavigator: translation in
// report 1, rotation in report 2) or combined (all six in report 1) descriptor and sends its
// reports as the devices do: every poll period while any axis is deflected, one report of
// zeros when the cap is released, then nothing; buttons in report 3 when they change.
#include <functional>

#include "firmware_iface/spacemouse_hid.h"
#include "mocks/hid/sim_hid_peripheral.h"

namespace pd::mocks {

struct SpaceMouseSample {
  std::array<int, 6> axes{};   // X Y Z Rx Ry Rz in device units (about -350..350)
  uint16_t buttons = 0;        // bit k: button k+1
};
using SpaceMouseMotion = std::function<SpaceMouseSample(TimePoint)>;

enum class SpaceMouseLayout { split, combined };

class SimSpaceMouse final : public SimHidPeripheral {
 public:
  SimSpaceMouse(const Clock& clock, SpaceMouseLayout layout, SpaceMouseMotion motion,
                Duration period = std::chrono::milliseconds(8), std::string serial = "");

 protected:
  void produce(TimePoint now, std::deque<std::vector<uint8_t>>& out) override;
  std::expected<void, std::string> consume(std::span<const uint8_t> report) override;
  void on_plug(bool power_cycled) override;

 private:
  SpaceMouseLayout layout_;
  SpaceMouseMotion motion_;
  Duration period_;
  TimePoint next_due_;
  bool was_deflected_ = false;
  uint16_t last_buttons_ = 0;
  bool led_ = false;
};

// Any recorded device (firmware_iface/hid_recording.h) played back on the simulated clock:
// its descriptor and its reports at their recorded times, from the moment of construction.
class SimRecordedDevice final : public SimHidPeripheral {
 public:
  SimRecordedDevice(const Clock& clock, std::vector<uint8_t> descriptor, drivers::HidDeviceInfo info,
                    std::vector<std::pair<int64_t, std::vector<uint8_t>>> reports_us);
  bool finished() const { return next_ >= reports_.size(); }

 protected:
  void produce(TimePoint now, std::deque<std::vector<uint8_t>>& out) override;
  std::expected<void, std::string> consume(std::span<const uint8_t>) override { return {}; }

 private:
  TimePoint start_;
  std::vector<std::pair<int64_t, std::vector<uint8_t>>> reports_;
  size_t next_ = 0;
};

}  // namespace pd::mocks
