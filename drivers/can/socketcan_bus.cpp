#include "drivers/can/socketcan_bus.h"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstring>

#include <fmt/format.h>

#include "firmware_iface/can_error.h"
#include "firmware_iface/candump.h"  // kCanErrFlag

namespace pd::drivers {

// firmware_iface mirrors these by value so that it needs no Linux headers; hold it to that.
static_assert(fw::kCanErrDlc == CAN_ERR_DLC);
static_assert(fw::kCanErrTxTimeout == CAN_ERR_TX_TIMEOUT && fw::kCanErrLostArb == CAN_ERR_LOSTARB &&
              fw::kCanErrCrtl == CAN_ERR_CRTL && fw::kCanErrProt == CAN_ERR_PROT && fw::kCanErrTrx == CAN_ERR_TRX &&
              fw::kCanErrAck == CAN_ERR_ACK && fw::kCanErrBusOff == CAN_ERR_BUSOFF &&
              fw::kCanErrBusError == CAN_ERR_BUSERROR && fw::kCanErrRestarted == CAN_ERR_RESTARTED &&
              fw::kCanErrCnt == CAN_ERR_CNT);
static_assert(fw::kCanErrCrtlRxOverflow == CAN_ERR_CRTL_RX_OVERFLOW &&
              fw::kCanErrCrtlTxOverflow == CAN_ERR_CRTL_TX_OVERFLOW &&
              fw::kCanErrCrtlRxWarning == CAN_ERR_CRTL_RX_WARNING &&
              fw::kCanErrCrtlTxWarning == CAN_ERR_CRTL_TX_WARNING &&
              fw::kCanErrCrtlRxPassive == CAN_ERR_CRTL_RX_PASSIVE &&
              fw::kCanErrCrtlTxPassive == CAN_ERR_CRTL_TX_PASSIVE && fw::kCanErrCrtlActive == CAN_ERR_CRTL_ACTIVE);
static_assert(fw::kCanErrProtBit == CAN_ERR_PROT_BIT && fw::kCanErrProtForm == CAN_ERR_PROT_FORM &&
              fw::kCanErrProtStuff == CAN_ERR_PROT_STUFF && fw::kCanErrProtBit0 == CAN_ERR_PROT_BIT0 &&
              fw::kCanErrProtBit1 == CAN_ERR_PROT_BIT1 && fw::kCanErrProtOverload == CAN_ERR_PROT_OVERLOAD &&
              fw::kCanErrProtActive == CAN_ERR_PROT_ACTIVE && fw::kCanErrProtTx == CAN_ERR_PROT_TX);
static_assert(fw::kCanErrProtLocSof == CAN_ERR_PROT_LOC_SOF && fw::kCanErrProtLocData == CAN_ERR_PROT_LOC_DATA &&
              fw::kCanErrProtLocCrcSeq == CAN_ERR_PROT_LOC_CRC_SEQ && fw::kCanErrProtLocAck == CAN_ERR_PROT_LOC_ACK);
static_assert(fw::kCanErrFlag == CAN_ERR_FLAG);

namespace {

// Everything the WAM loop needs to react to. Not LOSTARB (routine on a shared bus) and not
// CNT alone (it only qualifies other classes).
constexpr can_err_mask_t kErrorMask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_TRX | CAN_ERR_ACK |
                                      CAN_ERR_BUSOFF | CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;

// ppoll's timeout at full resolution: a cycle's 800 us reply timeout must not become 1 ms
// (poll counts in milliseconds). 0 (or less) never blocks.
timespec poll_timeout(std::chrono::nanoseconds t) {
  if (t <= std::chrono::nanoseconds::zero()) return timespec{0, 0};
  return timespec{static_cast<time_t>(t.count() / 1'000'000'000), static_cast<long>(t.count() % 1'000'000'000)};
}

std::chrono::nanoseconds since_epoch(const timespec& t) {
  return std::chrono::seconds(t.tv_sec) + std::chrono::nanoseconds(t.tv_nsec);
}

void copy_name(ifreq& ifr, const std::string& interface) {
  std::memset(&ifr, 0, sizeof ifr);
  std::memcpy(ifr.ifr_name, interface.data(), std::min(interface.size(), size_t{IFNAMSIZ - 1}));
}

std::string frame_id(const fw::CanFrame& f) {
  return f.extended ? fmt::format("0x{:08X}", f.id) : fmt::format("0x{:03X}", f.id);
}

}  // namespace

std::expected<std::unique_ptr<SocketCanBus>, std::string> SocketCanBus::open(const std::string& interface,
                                                                              SocketCanOptions options) {
  if (interface.empty()) return std::unexpected(std::string("SocketCAN: empty interface name"));
  if (interface.size() >= IFNAMSIZ)
    return std::unexpected(fmt::format("'{}': not a valid interface name ({} characters, the kernel allows {})",
                                       interface, interface.size(), IFNAMSIZ - 1));
  // Checked before any socket exists, so that a bad option is named even where PF_CAN is not.
  std::vector<can_filter> filters;
  for (size_t i = 0; i < options.filters.size(); ++i) {
    const auto& f = options.filters[i];
    const uint32_t width = f.extended ? CAN_EFF_MASK : CAN_SFF_MASK;
    if (f.id & ~width)
      return std::unexpected(fmt::format("{}: filter {}: {} id 0x{:X} does not fit {} bits", interface, i,
                                         f.extended ? "extended" : "standard", f.id, f.extended ? 29 : 11));
    // CAN_EFF_FLAG in the mask makes the kind part of the match: a standard filter must not
    // also pass extended frames whose low bits happen to agree.
    filters.push_back({f.id | (f.extended ? CAN_EFF_FLAG : 0u), (f.mask & width) | CAN_EFF_FLAG});
  }
  if (filters.size() > CAN_RAW_FILTER_MAX)
    return std::unexpected(fmt::format("{}: {} receive filters, the kernel takes at most {}", interface,
                                       filters.size(), CAN_RAW_FILTER_MAX));

  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    return std::unexpected(fmt::format("{}: socket(PF_CAN): {}{}", interface, std::strerror(e),
                                       e == EAFNOSUPPORT ? " (load the CAN modules: modprobe can-raw)" : ""));
  }
  auto fail = [&](std::string why) {
    ::close(fd);
    return std::unexpected(std::move(why));
  };
  ifreq ifr;
  copy_name(ifr, interface);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
    const int e = errno;
    if (e == ENODEV)
      return fail(fmt::format("{}: no such CAN interface (bring it up: ip link set {} up type can bitrate 1000000)",
                              interface, interface));
    return fail(fmt::format("{}: SIOCGIFINDEX: {}", interface, std::strerror(e)));
  }
  const int ifindex = ifr.ifr_ifindex;

  // Filters before bind, so that no frame outside them is queued in between.
  const auto filter_bytes = static_cast<socklen_t>(filters.size() * sizeof(can_filter));
  if (!filters.empty() && ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(), filter_bytes) < 0)
    return fail(fmt::format("{}: CAN_RAW_FILTER ({} filters): {}", interface, filters.size(), std::strerror(errno)));
  const can_err_mask_t err_mask = options.error_frames ? kErrorMask : 0;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0)
    return fail(fmt::format("{}: CAN_RAW_ERR_FILTER: {}", interface, std::strerror(errno)));
  if (options.fd_frames) {
    const int fd_on = 1;
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &fd_on, sizeof fd_on) < 0)
      return fail(fmt::format("{}: CAN_RAW_FD_FRAMES: {} (a kernel without CAN FD)", interface, std::strerror(errno)));
  }
  if (options.receive_buffer_bytes > 0) {
    // As candump -r does: past rmem_max when privileged, else as much as the kernel allows.
    const int want = options.receive_buffer_bytes;
    if (::setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) < 0 &&
        ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &want, sizeof want) < 0)
      return fail(fmt::format("{}: SO_RCVBUF {} bytes: {}", interface, want, std::strerror(errno)));
  }
  // Kernel receive timestamps; a kernel without them leaves us the time of the read.
  const int on = 1;
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) < 0)
    (void)::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on);
  // Optional too: without it rx_overflows stays 0. The kernel reports the cumulative drops
  // with each frame it queues, so a count shows up with the first frame after the drops.
  (void)::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
    const int e = errno;
    if (e == ENODEV) return fail(fmt::format("{}: not a CAN interface (bind: {})", interface, std::strerror(e)));
    return fail(fmt::format("{}: bind: {}", interface, std::strerror(e)));
  }
  std::unique_ptr<SocketCanBus> bus(new SocketCanBus(fd, ifindex, interface));
  // Present but down (networkd not there yet): an open bus whose first receive says so,
  // rather than one that is silent.
  if (!bus->interface_up()) bus->mark_down();
  return bus;
}

SocketCanBus::~SocketCanBus() { ::close(fd_); }

std::optional<TimePoint> SocketCanBus::last_receive_time() const {
  std::lock_guard lock(mutex_);
  return last_rx_;
}

CanBusCounters SocketCanBus::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

std::optional<std::chrono::nanoseconds> SocketCanBus::last_kernel_time() const {
  std::lock_guard lock(mutex_);
  return last_kernel_stamp_;
}

uint32_t SocketCanBus::kernel_drops() const {
  std::lock_guard lock(mutex_);
  return kernel_drops_;
}

int SocketCanBus::receive_buffer_bytes() const {
  int bytes = 0;
  socklen_t len = sizeof bytes;
  return ::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &bytes, &len) == 0 ? bytes : -1;
}

uint64_t SocketCanBus::refused_frames() const {
  std::lock_guard lock(mutex_);
  return refused_;
}

std::string SocketCanBus::down_message() const {
  return fmt::format("{}: interface is down (bring it up: ip link set {} up)", interface_, interface_);
}

std::string SocketCanBus::gone_message() const {
  return fmt::format("{}: the interface went away (adapter unplugged?); this socket cannot follow it, open the "
                     "bus again",
                     interface_);
}

void SocketCanBus::mark_down() {
  if (down_.exchange(true)) return;
  std::lock_guard lock(mutex_);
  ++counters_.interface_down;
}

bool SocketCanBus::interface_up() const {
  ifreq ifr;
  copy_name(ifr, interface_);
  if (::ioctl(fd_, SIOCGIFFLAGS, &ifr) < 0) return false;
  return ifr.ifr_flags & IFF_UP;
}

void SocketCanBus::recheck_up() {
  if (!down_) return;
  // Same name, new index: the adapter was unplugged and came back as a new device, which
  // our socket (bound to the old index) never sees.
  ifreq ifr;
  copy_name(ifr, interface_);
  if (::ioctl(fd_, SIOCGIFINDEX, &ifr) == 0 && ifr.ifr_ifindex != ifindex_) {
    gone_ = true;
    return;
  }
  if (interface_up()) down_ = false;
}

std::string SocketCanBus::socket_error(const char* what, int err) {
  if (err == ENETDOWN) {
    mark_down();
    return down_message();
  }
  if (err == ENODEV) {
    gone_ = true;
    return gone_message();
  }
  return fmt::format("{}: {}: {}", interface_, what, std::strerror(err));
}

std::unexpected<std::string> SocketCanBus::tx_failure(std::string why) {
  std::lock_guard lock(mutex_);
  ++counters_.tx_failures;
  return std::unexpected(std::move(why));
}

std::expected<void, std::string> SocketCanBus::write_frame(const void* raw, size_t size, const std::string& what) {
  // MSG_DONTWAIT: a full socket send buffer must not stall the control loop; it is the same
  // condition as a full device queue (ENOBUFS) and reported the same way.
  ssize_t n;
  do n = ::send(fd_, raw, size, MSG_DONTWAIT);
  while (n < 0 && errno == EINTR);
  const int e = errno;
  if (n == static_cast<ssize_t>(size)) {
    recheck_up();
    std::lock_guard lock(mutex_);
    ++counters_.tx_frames;
    return {};
  }
  if (n >= 0) return tx_failure(fmt::format("{}: short write of {}: {} of {} bytes", interface_, what, n, size));
  if (e == ENOBUFS || e == EAGAIN || e == EWOULDBLOCK)
    return tx_failure(fmt::format("{}: transmit queue full ({}), {} not sent (bus-off, or no other node "
                                  "acknowledging? see ip -details -statistics link show {})",
                                  interface_, e == ENOBUFS ? "ENOBUFS" : "EAGAIN", what, interface_));
  return tx_failure(socket_error(fmt::format("write {}", what).c_str(), e));
}

std::expected<void, std::string> SocketCanBus::send(const fw::CanFrame& f) {
  if (gone_) return tx_failure(gone_message());
  if (f.error)
    return tx_failure(fmt::format("{}: frame {} is an error frame; only the controller sends those", interface_,
                                  frame_id(f)));
  if (f.len > CAN_MAX_DLEN)
    return tx_failure(fmt::format("{}: frame {} has {} data bytes, classic CAN carries at most {}", interface_,
                                  frame_id(f), f.len, CAN_MAX_DLEN));
  if (f.id & ~(f.extended ? CAN_EFF_MASK : CAN_SFF_MASK))
    return tx_failure(fmt::format("{}: frame id 0x{:X} does not fit {} bits", interface_, f.id, f.extended ? 29 : 11));
  can_frame raw{};
  raw.can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0) | (f.remote ? CAN_RTR_FLAG : 0);
  raw.len = f.len;
  if (!f.remote) std::memcpy(raw.data, f.data.data(), f.len);
  return write_frame(&raw, sizeof raw, "frame " + frame_id(f));
}

std::expected<void, std::string> SocketCanBus::send_fd(const fw::CanFdFrame& f) {
  if (gone_) return tx_failure(gone_message());
  const std::string id = f.extended ? fmt::format("0x{:08X}", f.id) : fmt::format("0x{:03X}", f.id);
  if (f.len > CANFD_MAX_DLEN || fw::canfd_length_for(f.len) != f.len)
    return tx_failure(fmt::format("{}: CAN FD frame {} with {} data bytes: not a length a DLC can say", interface_,
                                  id, f.len));
  if (f.id & ~(f.extended ? CAN_EFF_MASK : CAN_SFF_MASK))
    return tx_failure(fmt::format("{}: frame id 0x{:X} does not fit {} bits", interface_, f.id, f.extended ? 29 : 11));
  ifreq ifr;
  copy_name(ifr, interface_);
  if (::ioctl(fd_, SIOCGIFMTU, &ifr) < 0) return tx_failure(socket_error("SIOCGIFMTU", errno));
  if (ifr.ifr_mtu != static_cast<int>(CANFD_MTU))
    return tx_failure(fmt::format("{}: not CAN FD capable (MTU {}, FD needs {}: ip link set {} type can ... fd on)",
                                  interface_, ifr.ifr_mtu, CANFD_MTU, interface_));
  const int on = 1;
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0)
    return tx_failure(fmt::format("{}: CAN_RAW_FD_FRAMES: {}", interface_, std::strerror(errno)));
  canfd_frame raw{};
  raw.can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0);
  raw.len = f.len;
  raw.flags = f.flags;
  std::memcpy(raw.data, f.data.data(), f.len);
  return write_frame(&raw, sizeof raw, "CAN FD frame " + id);
}

std::expected<std::optional<fw::CanFrame>, std::string> SocketCanBus::receive(std::chrono::microseconds timeout) {
  auto got = receive_any(timeout);
  if (!got) return std::unexpected(got.error());
  if (!*got) return std::optional<fw::CanFrame>{};
  if (const auto* classic = std::get_if<fw::CanFrame>(&**got)) return std::optional<fw::CanFrame>{*classic};
  const auto& fd = std::get<fw::CanFdFrame>(**got);
  std::lock_guard lock(mutex_);
  ++refused_;
  return std::unexpected(fmt::format("{}: received CAN FD frame {} with {} data bytes where a classic frame was "
                                     "expected; frame dropped",
                                     interface_, fd.extended ? fmt::format("0x{:08X}", fd.id) : fmt::format("0x{:03X}", fd.id),
                                     fd.len));
}

std::expected<std::optional<AnyCanFrame>, std::string> SocketCanBus::receive_any(std::chrono::microseconds timeout) {
  const auto deadline = Clock_t::now() + std::max(timeout, std::chrono::microseconds::zero());
  for (;;) {
    pollfd p{fd_, POLLIN, 0};
    const timespec wait = poll_timeout(deadline - Clock_t::now());
    const int r = ::ppoll(&p, 1, &wait, nullptr);
    if (r < 0) {
      if (errno == EINTR) continue;
      return std::unexpected(socket_error("poll", errno));
    }
    if (r == 0) {
      // While down this is where we wait instead of spinning; the episode ends only when
      // the kernel says the interface is up again.
      recheck_up();
      if (gone_) return std::unexpected(gone_message());
      if (down_) return std::unexpected(down_message());
      return std::optional<AnyCanFrame>{};
    }
    if (p.revents & POLLNVAL) return std::unexpected(fmt::format("{}: poll: socket is not open", interface_));
    if (p.revents & POLLERR) {
      // The kernel reports "interface went down" (ENETDOWN) and "unplugged" (ENODEV) this way.
      int err = 0;
      socklen_t len = sizeof err;
      if (::getsockopt(fd_, SOL_SOCKET, SO_ERROR, &err, &len) == 0 && err != 0)
        return std::unexpected(socket_error("poll", err));
    }
    auto got = read_frame();
    if (!got) return got;
    if (got->has_value()) {
      recheck_up();
      return got;
    }
    // Woken without a frame (taken meanwhile, or a consumed error): wait out the rest.
    if (Clock_t::now() >= deadline) return got;
  }
}

std::expected<std::optional<AnyCanFrame>, std::string> SocketCanBus::read_frame() {
  // Big enough for either: a classic frame is CAN_MTU bytes, an FD one CANFD_MTU (only on a
  // socket with CAN_RAW_FD_FRAMES). Their id, length and data sit at the same offsets.
  canfd_frame raw{};
  iovec iov{&raw, sizeof raw};
  // Room for a timestamp (timespec or timeval) and the drop counter.
  alignas(cmsghdr) unsigned char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(uint32_t)) + 64];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  ssize_t n;
  do n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  while (n < 0 && errno == EINTR);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) return std::optional<AnyCanFrame>{};
    return std::unexpected(socket_error("read", errno));
  }
  std::optional<std::chrono::nanoseconds> stamp;
  std::optional<uint32_t> drops;
  if (!(msg.msg_flags & MSG_CTRUNC)) {
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
        timespec t;
        std::memcpy(&t, CMSG_DATA(c), sizeof t);
        stamp = since_epoch(t);
      } else if (c->cmsg_type == SCM_TIMESTAMP && c->cmsg_len >= CMSG_LEN(sizeof(timeval))) {
        timeval t;
        std::memcpy(&t, CMSG_DATA(c), sizeof t);
        stamp = std::chrono::seconds(t.tv_sec) + std::chrono::microseconds(t.tv_usec);
      } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(uint32_t))) {
        uint32_t d;
        std::memcpy(&d, CMSG_DATA(c), sizeof d);
        drops = d;
      }
    }
  }
  // The kernel's stamp on the steady clock (monotonic from frame to frame); without one, the
  // time of the read.
  const TimePoint when = stamp ? to_steady_.convert(*stamp) : Clock_t::now();

  std::lock_guard lock(mutex_);
  if (drops) {
    // Cumulative since the socket opened; the kernel only sends it once non-zero.
    counters_.rx_overflows += static_cast<uint32_t>(*drops - kernel_drops_);
    kernel_drops_ = *drops;
  }
  const bool fd = n == static_cast<ssize_t>(CANFD_MTU);
  if ((msg.msg_flags & MSG_TRUNC) || (n != static_cast<ssize_t>(CAN_MTU) && !fd)) {
    ++refused_;
    return std::unexpected(fmt::format("{}: read {} bytes{}, a CAN frame is {} (classic) or {} (FD); frame dropped",
                                       interface_, n, (msg.msg_flags & MSG_TRUNC) ? " (truncated)" : "", CAN_MTU,
                                       CANFD_MTU));
  }
  if (fd) {
    fw::CanFdFrame d;
    d.extended = raw.can_id & CAN_EFF_FLAG;
    d.id = raw.can_id & (d.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    d.flags = raw.flags;
    if (raw.len > CANFD_MAX_DLEN) {
      ++refused_;
      return std::unexpected(fmt::format("{}: received CAN FD frame with {} data bytes, at most {}; frame dropped",
                                         interface_, raw.len, CANFD_MAX_DLEN));
    }
    d.len = raw.len;
    std::memcpy(d.data.data(), raw.data, d.len);
    last_rx_ = when;
    last_kernel_stamp_ = stamp;
    ++counters_.rx_frames;
    return std::optional<AnyCanFrame>{d};
  }
  fw::CanFrame f;
  f.error = raw.can_id & CAN_ERR_FLAG;
  f.extended = !f.error && (raw.can_id & CAN_EFF_FLAG);
  f.remote = !f.error && (raw.can_id & CAN_RTR_FLAG);
  f.id = raw.can_id & (f.extended || f.error ? CAN_EFF_MASK : CAN_SFF_MASK);
  if (raw.len > CAN_MAX_DLEN) {
    ++refused_;
    return std::unexpected(fmt::format("{}: received frame {} with {} data bytes, classic CAN carries at most {}; "
                                       "frame dropped",
                                       interface_, frame_id(f), raw.len, CAN_MAX_DLEN));
  }
  f.len = raw.len;
  if (!f.remote) std::memcpy(f.data.data(), raw.data, f.len);
  last_rx_ = when;
  last_kernel_stamp_ = stamp;
  if (f.error) {
    ++counters_.error_frames;
    // The frame goes to the caller either way; one that does not decode just counts less.
    if (auto report = fw::decode_error_frame(f)) {
      if (fw::is_bus_off(*report)) ++counters_.bus_off;
      if (report->restarted) ++counters_.restarts;
    }
  } else {
    ++counters_.rx_frames;  // data and remote frames; error frames are counted apart, as the kernel does
  }
  return std::optional<AnyCanFrame>{f};
}

}  // namespace pd::drivers
