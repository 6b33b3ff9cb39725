#include "mocks/hid/sim_spacemouse.h"

#include <algorithm>

#include <fmt/format.h>

#include "firmware_iface/hid_descriptor.h"

namespace pd::mocks {

namespace sm = fw::spacemouse;

namespace {

drivers::HidDeviceInfo spacemouse_info(SpaceMouseLayout layout, std::string serial) {
  drivers::HidDeviceInfo i;
  const bool split = layout == SpaceMouseLayout::split;
  i.vendor_id = split ? sm::kLogitechVendorId : sm::k3DconnexionVendorId;
  i.product_id = split ? 0xC626 : 0xC635;
  i.serial = std::move(serial);
  i.path = fmt::format("sim:spacemouse:{:04x}:{:04x}{}", i.vendor_id, i.product_id, i.serial.empty() ? "" : ":" + i.serial);
  i.manufacturer = "3Dconnexion";
  i.product = split ? "SpaceNavigator (simulated)" : "SpaceMouse Compact (simulated)";
  i.usage_page = fw::hid::page::kGenericDesktop;
  i.usage = fw::hid::gd::kMultiAxisController;
  i.interface_number = 0;
  return i;
}

std::vector<uint8_t> descriptor_for(SpaceMouseLayout layout) {
  const auto d = layout == SpaceMouseLayout::split ? sm::split_report_descriptor() : sm::combined_report_descriptor();
  return {d.begin(), d.end()};
}

void put_axes(std::vector<uint8_t>& r, const int* axes, int n) {
  for (int i = 0; i < n; ++i) {
    const auto v = static_cast<int16_t>(std::clamp(axes[i], -32768, 32767));
    r.push_back(static_cast<uint8_t>(v));
    r.push_back(static_cast<uint8_t>(static_cast<uint16_t>(v) >> 8));
  }
}

}  // namespace

SimSpaceMouse::SimSpaceMouse(const Clock& clock, SpaceMouseLayout layout, SpaceMouseMotion motion, Duration period,
                             std::string serial)
    : SimHidPeripheral(clock, spacemouse_info(layout, std::move(serial)), descriptor_for(layout)),
      layout_(layout), motion_(std::move(motion)), period_(period), next_due_(clock.now()) {}

void SimSpaceMouse::on_plug(bool power_cycled) {
  if (power_cycled) {
    was_deflected_ = false;
    last_buttons_ = 0;
    led_ = false;
  }
  next_due_ = clock_.now();
}

void SimSpaceMouse::produce(TimePoint now, std::deque<std::vector<uint8_t>>& out) {
  if (now < next_due_) return;
  next_due_ += ((now - next_due_) / period_ + 1) * period_;
  const SpaceMouseSample s = motion_(now);
  if (s.buttons != last_buttons_) {
    out.push_back({sm::kButtonReportId, static_cast<uint8_t>(s.buttons), static_cast<uint8_t>(s.buttons >> 8)});
    last_buttons_ = s.buttons;
  }
  const bool deflected = std::any_of(s.axes.begin(), s.axes.end(), [](int v) { return v != 0; });
  if (!deflected && !was_deflected_) return;   // at rest the device is silent
  was_deflected_ = deflected;
  if (layout_ == SpaceMouseLayout::combined) {
    std::vector<uint8_t> r{sm::kTranslationReportId};
    put_axes(r, s.axes.data(), 6);
    out.push_back(std::move(r));
  } else {
    std::vector<uint8_t> t{sm::kTranslationReportId}, rot{sm::kRotationReportId};
    put_axes(t, s.axes.data(), 3);
    put_axes(rot, s.axes.data() + 3, 3);
    out.push_back(std::move(t));
    out.push_back(std::move(rot));
  }
}

std::expected<void, std::string> SimSpaceMouse::consume(std::span<const uint8_t> report) {
  if (report.size() != 2 || report[0] != sm::kLedReportId)
    return std::unexpected(fmt::format("{}: output report of {} bytes: only the LED report (id 4, 2 bytes) exists",
                                       info().path, report.size()));
  led_ = report[1] & 1;
  return {};
}

SimRecordedDevice::SimRecordedDevice(const Clock& clock, std::vector<uint8_t> descriptor, drivers::HidDeviceInfo info,
                                     std::vector<std::pair<int64_t, std::vector<uint8_t>>> reports_us)
    : SimHidPeripheral(clock, std::move(info), std::move(descriptor)), start_(clock.now()),
      reports_(std::move(reports_us)) {}

void SimRecordedDevice::produce(TimePoint now, std::deque<std::vector<uint8_t>>& out) {
  while (next_ < reports_.size() && start_ + std::chrono::microseconds(reports_[next_].first) <= now)
    out.push_back(reports_[next_++].second);
}

}  // namespace pd::mocks
