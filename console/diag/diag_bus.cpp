#include "console/diag/diag_bus.h"

#include <fmt/format.h>

#include "drivers/can/socketcan_bus.h"

namespace pd::diag {

std::expected<DiagBus, int> open_bus(const std::string& what, const std::string& spec,
                                     const drivers::SocketCanOptions& options) {
  auto fail = [&](int rc, const std::string& why) {
    fmt::print(stderr, "pd-diag: {}: {}\n", what, why);
    return std::unexpected(rc);
  };
  if (spec.empty()) return fail(2, "--bus: needed (socketcan:IFACE or sim)");
  DiagBus b;
  b.spec = spec;
  if (spec == "sim" || spec == "sim:wam4" || spec == "sim:wam7") {
    auto clock = std::make_unique<SimClock>();
    b.sim = std::make_unique<mocks::SimArm>(spec == "sim:wam7" ? mocks::SimArmSpec::wam7() : mocks::SimArmSpec::wam4(),
                                            clock.get());
    b.clock = std::move(clock);
    b.interface = "sim0";
    return b;
  }
  if (spec.rfind("socketcan:", 0) == 0) {
    b.interface = spec.substr(10);
    auto bus = drivers::SocketCanBus::open(b.interface, options);
    if (!bus) return fail(1, bus.error());
    b.socketcan = bus->get();
    b.real = std::move(*bus);
    b.clock = std::make_unique<SteadyClock>();
    return b;
  }
  return fail(2, fmt::format("--bus: '{}': expected socketcan:IFACE, sim, sim:wam4 or sim:wam7", spec));
}

}  // namespace pd::diag
