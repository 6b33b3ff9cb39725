#pragma once
// The HID devices a pd-diag tool sees: the real ones through hidapi ("hidapi", the default)
// or a simulated bench ("sim": the Phantom bridge with a scripted hand, a SpaceNavigator-like
// split-report SpaceMouse and a SpaceMouse Compact-like combined one, on a simulated clock).
#include <expected>
#include <memory>
#include <string>
#include <vector>

#include "drivers/clock.h"
#include "drivers/hid/hid_device.h"
#include "mocks/hid/sim_hid_peripheral.h"

namespace pd::diag {

struct DiagHid {
  std::string spec;
  std::unique_ptr<Clock> clock;
  std::unique_ptr<drivers::HidBackend> backend;
  std::vector<std::unique_ptr<mocks::SimHidPeripheral>> sim_devices;
  SimClock* sim_clock() { return sim_devices.empty() ? nullptr : static_cast<SimClock*>(clock.get()); }
  // Nothing came: wait a little (on the simulated clock, advance it).
  void idle() {
    if (sim_clock()) sim_clock()->sleep_for(std::chrono::milliseconds(1));
  }
};

// Prints one line naming `what` on failure and returns the exit status (2: bad spec, 1: failed).
std::expected<DiagHid, int> open_hid(const std::string& what, const std::string& spec);

// DEVICE as the user names it: a path, VVVV:PPPP, or VVVV:PPPP:SERIAL.
std::expected<drivers::HidMatch, std::string> parse_device(const std::string& s);

constexpr const char* kHidBackendHelp =
    "--backend B  hidapi (the real devices, the default) or sim (a simulated bench: the Phantom\n"
    "             bridge 1209:0001, a SpaceNavigator 046d:c626, a SpaceMouse Compact 256f:c635)\n";

}  // namespace pd::diag
