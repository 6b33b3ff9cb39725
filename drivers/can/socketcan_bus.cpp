#include "drivers/can/socketcan_bus.h"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

namespace pd::drivers {

std::expected<std::unique_ptr<SocketCanBus>, std::string> SocketCanBus::open(const std::string& interface) {
  if (interface.empty() || interface.size() >= IFNAMSIZ)
    return std::unexpected(fmt::format("'{}': not a valid interface name", interface));
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) return std::unexpected(fmt::format("{}: socket(PF_CAN): {}", interface, std::strerror(errno)));
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, interface.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
    const int e = errno;
    ::close(fd);
    if (e == ENODEV)
      return std::unexpected(fmt::format(
          "{}: no such CAN interface (bring it up: ip link set {} up type can bitrate 1000000)", interface,
          interface));
    return std::unexpected(fmt::format("{}: SIOCGIFINDEX: {}", interface, std::strerror(e)));
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
    const int e = errno;
    ::close(fd);
    return std::unexpected(fmt::format("{}: bind: {}", interface, std::strerror(e)));
  }
  return std::unique_ptr<SocketCanBus>(new SocketCanBus(fd, interface));
}

SocketCanBus::~SocketCanBus() { ::close(fd_); }

std::expected<void, std::string> SocketCanBus::send(const fw::CanFrame& f) {
  can_frame raw{};
  raw.can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0) | (f.remote ? CAN_RTR_FLAG : 0);
  raw.len = f.len;
  std::memcpy(raw.data, f.data.data(), f.len);
  if (::write(fd_, &raw, sizeof raw) != sizeof raw)
    return std::unexpected(fmt::format("{}: write: {}", interface_, std::strerror(errno)));
  return {};
}

std::expected<std::optional<fw::CanFrame>, std::string> SocketCanBus::receive(std::chrono::microseconds timeout) {
  pollfd p{fd_, POLLIN, 0};
  const int ms = static_cast<int>((timeout.count() + 999) / 1000);
  const int r = ::poll(&p, 1, ms);
  if (r < 0) return std::unexpected(fmt::format("{}: poll: {}", interface_, std::strerror(errno)));
  if (r == 0) return std::optional<fw::CanFrame>{};
  can_frame raw{};
  const ssize_t n = ::read(fd_, &raw, sizeof raw);
  if (n != sizeof raw) return std::unexpected(fmt::format("{}: read: {}", interface_, std::strerror(errno)));
  fw::CanFrame f;
  f.error = raw.can_id & CAN_ERR_FLAG;
  f.extended = raw.can_id & CAN_EFF_FLAG;
  f.remote = raw.can_id & CAN_RTR_FLAG;
  f.id = raw.can_id & (f.extended || f.error ? CAN_EFF_MASK : CAN_SFF_MASK);
  f.len = raw.len > 8 ? 8 : raw.len;
  std::memcpy(f.data.data(), raw.data, f.len);
  return f;
}

}  // namespace pd::drivers
