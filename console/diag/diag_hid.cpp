#include "console/diag/diag_hid.h"

#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "console/common/cli.h"
#include "drivers/hid/hidapi_backend.h"
#include "mocks/hid/sim_spacemouse.h"
#include "mocks/phantom/sim_phantom_bridge.h"

namespace pd::diag {

std::expected<drivers::HidMatch, std::string> parse_device(const std::string& s) {
  drivers::HidMatch m;
  if (s.empty()) return std::unexpected(std::string("empty device name"));
  if (s.find('/') != std::string::npos || s.starts_with("sim:")) {
    m.path = s;
    return m;
  }
  auto hex16 = [](const std::string& h) -> std::optional<uint16_t> {
    if (h.size() != 4 || h.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) return std::nullopt;
    return static_cast<uint16_t>(std::stoul(h, nullptr, 16));
  };
  const auto v = hex16(s.substr(0, 4));
  const auto p = s.size() >= 9 && s[4] == ':' ? hex16(s.substr(5, 4)) : std::nullopt;
  if (!v || !p || (s.size() > 9 && s[9] != ':'))
    return std::unexpected(fmt::format("'{}' is not a path, VVVV:PPPP or VVVV:PPPP:SERIAL", s));
  m.vendor_id = v;
  m.product_id = p;
  if (s.size() > 10) m.serial = s.substr(10);
  return m;
}

namespace {

// The bench's hand: in the inkwell for 50 ms, lifted out over 250 ms, then a slow circle
// with the clutch pressed once.
mocks::HandSample bench_hand(TimePoint t, TimePoint t0) {
  const double s = seconds(t - t0);
  mocks::HandSample h;
  if (s < 0.05) {
    h.in_inkwell = true;
    return h;
  }
  const double u = std::min(1.0, (s - 0.05) / 0.25), lift = u * u * (3 - 2 * u);
  const double w = 2 * std::numbers::pi * 0.5 * s;
  h.joints = {lift * 0.2 * std::sin(w), lift * (0.25 + 0.1 * std::cos(w)), lift * 0.45, lift * 0.1 * std::sin(w), 0.0, 0.0};
  h.button1 = s > 0.5 && s < 0.6;
  return h;
}

mocks::SpaceMouseSample bench_deflection(TimePoint t, TimePoint t0) {
  const double s = seconds(t - t0);
  mocks::SpaceMouseSample m;
  if (s < 0.15) return m;   // at rest first: the device is silent (and rate control arms)
  m.axes = {static_cast<int>(std::lround(300 * std::sin(2 * std::numbers::pi * s))), 0, 40, 0, 0,
            static_cast<int>(std::lround(-120 * std::sin(2 * std::numbers::pi * s)))};
  m.buttons = s > 0.3 && s < 0.4 ? 1 : 0;
  return m;
}

}  // namespace

std::expected<DiagHid, int> open_hid(const std::string& what, const std::string& spec) {
  DiagHid h;
  h.spec = spec;
  if (spec == "hidapi") {
    auto b = drivers::HidapiBackend::create();
    if (!b) {
      fmt::print(stderr, "pd-diag: {}: {}\n", what, b.error());
      return std::unexpected(1);
    }
    h.clock = std::make_unique<SteadyClock>();
    h.backend = std::move(*b);
    return h;
  }
  if (spec == "sim") {
    auto clock = std::make_unique<SimClock>();
    const TimePoint t0 = clock->now();
    h.sim_devices.push_back(std::make_unique<mocks::SimPhantomBridge>(
        *clock, [t0](TimePoint t) { return bench_hand(t, t0); }, std::array<int32_t, 6>{1000, -2000, 300, 40, -50, 6}));
    h.sim_devices.push_back(std::make_unique<mocks::SimSpaceMouse>(
        *clock, mocks::SpaceMouseLayout::split, [t0](TimePoint t) { return bench_deflection(t, t0); }));
    h.sim_devices.push_back(std::make_unique<mocks::SimSpaceMouse>(
        *clock, mocks::SpaceMouseLayout::combined, [t0](TimePoint t) { return bench_deflection(t, t0); },
        std::chrono::milliseconds(8), "SMC0042"));
    auto bus = std::make_unique<mocks::SimHidBackend>();
    for (auto& d : h.sim_devices) bus->add(*d);
    h.backend = std::move(bus);
    h.clock = std::move(clock);
    return h;
  }
  fmt::print(stderr, "pd-diag: {}: --backend: '{}' is not hidapi or sim\n", what, spec);
  return std::unexpected(2);
}

}  // namespace pd::diag
