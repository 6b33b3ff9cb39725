#pragma once
// The bus a pd-diag tool talks to: a real SocketCAN interface ("socketcan:can0") or the
// simulated WAM ("sim", "sim:wam4", "sim:wam7": pucks, safety puck and physics on a bus
// timed at 1 Mbit/s, on a simulated clock, powered up as the real arm is: pucks in RESET).
#include <expected>
#include <memory>
#include <string>

#include "drivers/can/can_bus.h"
#include "drivers/can/socketcan_bus.h"
#include "drivers/clock.h"
#include "mocks/wam/sim_arm.h"

namespace pd::diag {

struct DiagBus {
  std::string spec;        // as given
  std::string interface;   // for candump lines: "can0", or "sim0"
  std::unique_ptr<Clock> clock;
  std::unique_ptr<mocks::SimArm> sim;     // only for sim buses
  std::unique_ptr<drivers::CanBus> real;  // only for socketcan buses
  drivers::SocketCanBus* socketcan = nullptr;   // `real`, with the kernel's stamps and drops
  drivers::CanBus& bus() { return sim ? static_cast<drivers::CanBus&>(sim->bus()) : *real; }
  SimClock* sim_clock() { return sim ? static_cast<SimClock*>(clock.get()) : nullptr; }
};

// Opens the bus `spec` names for the tool command `what` ("can dump"). On failure it prints
// one line naming the command and returns the exit status: 2 for a missing or malformed
// --bus, 1 when the interface cannot be opened.
// `options` apply to a socketcan bus (a dump receives CAN FD frames too).
std::expected<DiagBus, int> open_bus(const std::string& what, const std::string& spec,
                                     const drivers::SocketCanOptions& options = {});

constexpr const char* kBusHelp =
    "--bus B      socketcan:IFACE (a real interface, e.g. socketcan:can0) or sim, sim:wam4,\n"
    "             sim:wam7 (the simulated WAM, as at power-up)\n";

}  // namespace pd::diag
