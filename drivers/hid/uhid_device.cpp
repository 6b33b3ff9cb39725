#include "drivers/hid/uhid_device.h"

#include <fcntl.h>
#include <linux/uhid.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <fmt/format.h>

namespace pd::drivers {

std::expected<std::unique_ptr<UhidDevice>, std::string> UhidDevice::create(const UhidIdentity& id,
                                                                         std::span<const uint8_t> descriptor,
                                                                         const std::string& uhid_path) {
  if (descriptor.empty() || descriptor.size() > HID_MAX_DESCRIPTOR_SIZE)
    return std::unexpected(fmt::format("uhid: a descriptor of {} bytes (1 to {})", descriptor.size(), HID_MAX_DESCRIPTOR_SIZE));
  const int fd = ::open(uhid_path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0)
    return std::unexpected(fmt::format("{}: open: {}{}", uhid_path, std::strerror(errno),
                                       errno == ENOENT ? " (load the uhid module: modprobe uhid)" : ""));
  std::unique_ptr<UhidDevice> d(new UhidDevice(fd));
  uhid_event ev{};
  ev.type = UHID_CREATE2;
  // Packed struct: copy through pointers, leaving the final NUL.
  auto copy = [](void* dst, size_t cap, const std::string& s) { std::memcpy(dst, s.data(), std::min(s.size(), cap - 1)); };
  copy(ev.u.create2.name, sizeof(ev.u.create2.name), id.name);
  copy(ev.u.create2.uniq, sizeof(ev.u.create2.uniq), id.serial);
  copy(ev.u.create2.phys, sizeof(ev.u.create2.phys), "pd-uhid");
  ev.u.create2.rd_size = static_cast<uint16_t>(descriptor.size());
  ev.u.create2.bus = id.bus;
  ev.u.create2.vendor = id.vendor_id;
  ev.u.create2.product = id.product_id;
  std::memcpy(ev.u.create2.rd_data, descriptor.data(), descriptor.size());
  if (::write(fd, &ev, sizeof(ev)) != static_cast<ssize_t>(sizeof(ev)))
    return std::unexpected(fmt::format("{}: UHID_CREATE2: {}", uhid_path, std::strerror(errno)));
  return d;
}

UhidDevice::~UhidDevice() {
  uhid_event ev{};
  ev.type = UHID_DESTROY;
  (void)!::write(fd_, &ev, sizeof(ev));
  ::close(fd_);
}

std::expected<void, std::string> UhidDevice::send_input(std::span<const uint8_t> report) {
  if (report.size() > UHID_DATA_MAX) return std::unexpected(fmt::format("uhid: input report of {} bytes", report.size()));
  uhid_event ev{};
  ev.type = UHID_INPUT2;
  ev.u.input2.size = static_cast<uint16_t>(report.size());
  std::memcpy(ev.u.input2.data, report.data(), report.size());
  if (::write(fd_, &ev, sizeof(ev)) != static_cast<ssize_t>(sizeof(ev)))
    return std::unexpected(fmt::format("uhid: UHID_INPUT2: {}", std::strerror(errno)));
  return {};
}

std::expected<std::optional<uint32_t>, std::string> UhidDevice::next_event(std::chrono::milliseconds timeout,
                                                                          std::vector<uint8_t>* output) {
  pollfd p{fd_, POLLIN, 0};
  const int r = ::poll(&p, 1, static_cast<int>(timeout.count()));
  if (r < 0) return std::unexpected(fmt::format("uhid: poll: {}", std::strerror(errno)));
  if (r == 0) return std::optional<uint32_t>{};
  uhid_event ev{};
  const ssize_t n = ::read(fd_, &ev, sizeof(ev));
  if (n < static_cast<ssize_t>(sizeof(uint32_t))) return std::unexpected(fmt::format("uhid: read: {}", std::strerror(errno)));
  if (ev.type == UHID_START) started_ = true;
  if (ev.type == UHID_OUTPUT && output) output->assign(ev.u.output.data, ev.u.output.data + std::min<size_t>(ev.u.output.size, UHID_DATA_MAX));
  if (ev.type == UHID_GET_REPORT || ev.type == UHID_SET_REPORT) {
    // Answer with an error: this device has no feature reports to give or take.
    uhid_event reply{};
    if (ev.type == UHID_GET_REPORT) {
      reply.type = UHID_GET_REPORT_REPLY;
      reply.u.get_report_reply.id = ev.u.get_report.id;
      reply.u.get_report_reply.err = EIO;
    } else {
      reply.type = UHID_SET_REPORT_REPLY;
      reply.u.set_report_reply.id = ev.u.set_report.id;
      reply.u.set_report_reply.err = EIO;
    }
    (void)!::write(fd_, &reply, sizeof(reply));
  }
  const uint32_t type = ev.type;
  return std::optional<uint32_t>{type};
}

std::expected<std::optional<std::vector<uint8_t>>, std::string> UhidDevice::next_output(std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
    if (left.count() < 0) return std::optional<std::vector<uint8_t>>{};
    std::vector<uint8_t> out;
    auto e = next_event(left, &out);
    if (!e) return std::unexpected(e.error());
    if (!*e) return std::optional<std::vector<uint8_t>>{};
    if (**e == UHID_OUTPUT) return std::optional<std::vector<uint8_t>>{std::move(out)};
  }
}

std::expected<bool, std::string> UhidDevice::wait_started(std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!started_) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
    if (left.count() < 0) return false;
    auto e = next_event(left, nullptr);
    if (!e) return std::unexpected(e.error());
    if (!*e) return false;
  }
  return true;
}

}  // namespace pd::drivers
