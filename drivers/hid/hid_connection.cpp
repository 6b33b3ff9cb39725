#include "drivers/hid/hid_connection.h"

#include <fmt/format.h>

namespace pd::drivers {

const char* link_state_name(HidLinkState s) {
  switch (s) {
    case HidLinkState::searching: return "searching";
    case HidLinkState::connected: return "connected";
    case HidLinkState::disconnected: return "disconnected";
  }
  return "?";
}

HidConnection::HidConnection(HidBackend& backend, HidMatch match, Clock& clock, Duration retry)
    : backend_(backend), match_(std::move(match)), clock_(clock), retry_(retry), next_try_(clock.now()) {}

std::string HidConnection::name() const {
  if (info_) return info_->path;
  return fmt::format("{} device {}", backend_.name(),
                     match_.path.empty() ? fmt::format("{:04x}:{:04x}", match_.vendor_id.value_or(0),
                                                       match_.product_id.value_or(0))
                                         : match_.path);
}

std::expected<void, std::string> HidConnection::connect() {
  next_try_ = clock_.now() + retry_;
  auto list = backend_.enumerate();
  if (!list) {
    ++counters_.enumerate_failures;
    return std::unexpected(last_error_ = fmt::format("{}: enumerate: {}", backend_.name(), list.error()));
  }
  for (const HidDeviceInfo& d : *list) {
    if (!match_.matches(d)) continue;
    auto dev = backend_.open(d);
    if (!dev) {
      ++counters_.open_failures;
      return std::unexpected(last_error_ = dev.error());
    }
    auto desc = (*dev)->report_descriptor();
    if (!desc) {
      ++counters_.open_failures;
      return std::unexpected(last_error_ = fmt::format("{}: report descriptor: {}", d.path, desc.error()));
    }
    if (info_ && !descriptor_.empty() && *desc != descriptor_) {
      // Same serial or path, different device: refuse rather than decode it with the wrong layout.
      ++counters_.open_failures;
      return std::unexpected(last_error_ = fmt::format(
                                 "{}: came back with a different report descriptor; not reopening it", d.path));
    }
    device_ = std::move(*dev);
    descriptor_ = std::move(*desc);
    // From now on it is this device: by serial if it has one (paths change on replug), else by path.
    if (!info_) {
      match_.vendor_id = d.vendor_id;
      match_.product_id = d.product_id;
      if (!d.serial.empty()) {
        match_.serial = d.serial;
        match_.path.clear();   // asked for by path, but paths change on replug; the serial does not
      } else {
        match_.path = d.path;
      }
    }
    info_ = d;
    state_ = HidLinkState::connected;
    ++epoch_;
    ++counters_.connects;
    return {};
  }
  return std::unexpected(last_error_ = fmt::format("{}: not present", name()));
}

void HidConnection::drop(const std::string& why) {
  device_.reset();
  state_ = HidLinkState::disconnected;
  ++counters_.disconnects;
  last_error_ = why;
  next_try_ = clock_.now() + retry_;
}

std::expected<std::optional<std::vector<uint8_t>>, std::string> HidConnection::read(std::chrono::milliseconds timeout) {
  if (!device_ && !(clock_.now() >= next_try_ && connect())) {
    clock_.sleep_for(std::min<Duration>(timeout, std::max<Duration>(Duration::zero(), next_try_ - clock_.now())));
    return std::optional<std::vector<uint8_t>>{};
  }
  auto r = device_->read(timeout);
  if (r) return r;
  ++counters_.read_errors;
  const std::string why = fmt::format("{}: disconnected: {}", info_ ? info_->path : name(), r.error());
  drop(why);
  return std::unexpected(why);
}

std::expected<void, std::string> HidConnection::write(std::span<const uint8_t> report) {
  if (!device_) {
    ++counters_.writes_dropped;
    return std::unexpected(fmt::format("{}: not connected ({})", name(), link_state_name(state_)));
  }
  auto r = device_->write(report);
  if (r) return r;
  ++counters_.write_errors;
  const std::string why = fmt::format("{}: disconnected: {}", info_ ? info_->path : name(), r.error());
  drop(why);
  return std::unexpected(why);
}

std::expected<std::vector<uint8_t>, std::string> HidConnection::report_descriptor() {
  if (descriptor_.empty()) return std::unexpected(fmt::format("{}: not connected yet", name()));
  return descriptor_;
}

}  // namespace pd::drivers
