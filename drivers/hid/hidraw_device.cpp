#include "drivers/hid/hidraw_device.h"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

namespace pd::drivers {

std::expected<std::unique_ptr<HidrawDevice>, std::string> HidrawDevice::open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0)
    return std::unexpected(fmt::format("{}: open: {}{}", path, std::strerror(errno),
                                       errno == EACCES ? " (install udev/70-pd-hid.rules)" : ""));
  return std::unique_ptr<HidrawDevice>(new HidrawDevice(fd, path));
}

HidrawDevice::~HidrawDevice() { ::close(fd_); }

std::expected<std::optional<std::vector<uint8_t>>, std::string> HidrawDevice::read(
    std::chrono::milliseconds timeout) {
  pollfd p{fd_, POLLIN, 0};
  const int r = ::poll(&p, 1, static_cast<int>(timeout.count()));
  if (r < 0) return std::unexpected(fmt::format("{}: poll: {}", path_, std::strerror(errno)));
  if (r == 0) return std::optional<std::vector<uint8_t>>{};
  if (p.revents & (POLLERR | POLLHUP)) return std::unexpected(fmt::format("{}: device disconnected", path_));
  std::vector<uint8_t> buf(4096);
  const ssize_t n = ::read(fd_, buf.data(), buf.size());
  if (n < 0) return std::unexpected(fmt::format("{}: read: {}", path_, std::strerror(errno)));
  buf.resize(static_cast<size_t>(n));
  return std::optional<std::vector<uint8_t>>{std::move(buf)};
}

std::expected<void, std::string> HidrawDevice::write(std::span<const uint8_t> report) {
  const ssize_t n = ::write(fd_, report.data(), report.size());
  if (n != static_cast<ssize_t>(report.size()))
    return std::unexpected(fmt::format("{}: write: {}", path_, std::strerror(errno)));
  return {};
}

}  // namespace pd::drivers
