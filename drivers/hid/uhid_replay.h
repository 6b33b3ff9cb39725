#pragma once
// Plays a HID recording (firmware_iface/hid_recording.h) as a virtual device through
// /dev/uhid: the recorded ids, serial and descriptor, each report at its recorded time. Other
// programs (pd-console, a driver under test) see it as the device that was recorded.
#include <atomic>
#include <expected>
#include <functional>
#include <string>

#include "drivers/clock.h"
#include "firmware_iface/hid_recording.h"

namespace pd::drivers {

struct UhidReplayOptions {
  double speed = 1.0;   // 2 plays twice as fast
  Duration settle = std::chrono::milliseconds(500);   // after creating, before the first report: time to open it
  const std::atomic<bool>* stop = nullptr;
  std::string uhid_path = "/dev/uhid";
};

// Returns the number of reports sent; the device is destroyed (unplugged) at the end.
std::expected<uint64_t, std::string> play_on_uhid(const fw::hid::Recording& recording, Clock& clock,
                                                  const UhidReplayOptions& options = {});

}  // namespace pd::drivers
