#include "drivers/hid/uhid_replay.h"

#include <fmt/format.h>

#include "drivers/hid/uhid_device.h"

namespace pd::drivers {

std::expected<uint64_t, std::string> play_on_uhid(const fw::hid::Recording& rec, Clock& clock,
                                                  const UhidReplayOptions& o) {
  if (!(o.speed > 0)) return std::unexpected(fmt::format("uhid replay: speed {} (must be positive)", o.speed));
  UhidIdentity id;
  id.name = rec.product.empty() ? fmt::format("replay of {:04x}:{:04x}", rec.vendor_id, rec.product_id) : rec.product;
  id.serial = rec.serial;
  id.vendor_id = rec.vendor_id;
  id.product_id = rec.product_id;
  auto dev = UhidDevice::create(id, rec.descriptor, o.uhid_path);
  if (!dev) return std::unexpected(dev.error());
  auto started = (*dev)->wait_started(std::chrono::milliseconds(2000));
  if (!started) return std::unexpected(started.error());
  if (!*started) return std::unexpected(std::string("uhid replay: the kernel did not bind the device within 2 s"));
  clock.sleep_for(o.settle);
  const TimePoint t0 = clock.now();
  uint64_t sent = 0;
  for (const auto& r : rec.reports) {
    if (o.stop && o.stop->load()) break;
    clock.sleep_until(t0 + from_seconds(static_cast<double>(r.time_us) * 1e-6 / o.speed));
    if (auto s = (*dev)->send_input(r.bytes); !s) return std::unexpected(s.error());
    ++sent;
  }
  return sent;
}

}  // namespace pd::drivers
