#pragma once
// Linux SocketCAN raw socket: the WAM's real CAN transport.
// - Receive filters (CAN_RAW_FILTER) and error frames (CAN_RAW_ERR_FILTER), decoded with
//   firmware_iface/can_error.h into the counters (bus-off, restarts).
// - Kernel receive timestamps (SO_TIMESTAMPNS): as the kernel wrote them (CLOCK_REALTIME,
//   what candump prints) in last_kernel_time(), and moved onto the steady clock in
//   last_receive_time(), never going backwards from one frame to the next; kernel drops
//   (SO_RXQ_OVFL) as counters().rx_overflows and kernel_drops().
// - An interface that goes down (ENETDOWN) is an error, counted once per episode; the socket
//   is kept and works again once the interface is back up. An adapter that is unplugged
//   (ENODEV) needs a new bus: open() again.
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <variant>
#include <vector>

#include "drivers/can/can_bus.h"
#include "drivers/realtime_stamps.h"

namespace pd::drivers {

// A frame passes when (frame id & mask) == (id & mask) and its kind (standard / extended)
// matches. Mask bits above the id's width (11 or 29 bits) are ignored.
struct CanIdFilter {
  uint32_t id = 0;
  uint32_t mask = 0;
  bool extended = false;
};

struct SocketCanOptions {
  std::vector<CanIdFilter> filters;  // none: receive every frame
  bool error_frames = true;          // receive the controller's error frames
  bool fd_frames = false;            // also receive CAN FD frames (receive_any; receive() refuses them)
  // The socket's receive queue in bytes (candump -r): 0 keeps the kernel's default (a few
  // hundred frames). Above net.core.rmem_max only with CAP_NET_ADMIN (SO_RCVBUFFORCE).
  int receive_buffer_bytes = 0;
};

using AnyCanFrame = std::variant<fw::CanFrame, fw::CanFdFrame>;

class SocketCanBus final : public CanBus {
 public:
  static std::expected<std::unique_ptr<SocketCanBus>, std::string> open(const std::string& interface,
                                                                        SocketCanOptions options = {});
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  std::expected<void, std::string> send(const fw::CanFrame& frame) override;
  // A CAN FD frame (the tools' cansend; the WAM is classic CAN). Needs an FD-capable interface
  // (MTU 72, as `ip link set IFACE type can fd on` or vcan gives); switches this socket to FD
  // frames, after which FD frames it receives are refused as not classic.
  std::expected<void, std::string> send_fd(const fw::CanFdFrame& frame);
  std::expected<std::optional<fw::CanFrame>, std::string> receive(std::chrono::microseconds timeout) override;
  // A classic or, on a socket opened with fd_frames, a CAN FD frame (what candump shows).
  std::expected<std::optional<AnyCanFrame>, std::string> receive_any(std::chrono::microseconds timeout);
  std::string name() const override { return interface_; }
  std::optional<TimePoint> last_receive_time() const override;
  // The kernel's own receive stamp of that frame (CLOCK_REALTIME since the epoch), none if
  // the kernel gave none; what candump prints.
  std::optional<std::chrono::nanoseconds> last_kernel_time() const;
  // The kernel's cumulative count of frames it dropped for this socket (SO_RXQ_OVFL), as of
  // the last frame read: candump -d's "total drops".
  uint32_t kernel_drops() const;
  // The receive queue the kernel granted, in bytes (it doubles what it is asked, for its
  // bookkeeping; without CAP_NET_ADMIN it caps the request at net.core.rmem_max).
  int receive_buffer_bytes() const;
  CanBusCounters counters() const override;
  // Frames the kernel handed us that are not classic CAN (short, truncated, len > 8): refused
  // with an error, never delivered. Not in CanBusCounters, which every backend shares.
  uint64_t refused_frames() const;

 private:
  SocketCanBus(int fd, int ifindex, std::string interface)
      : fd_(fd), ifindex_(ifindex), interface_(std::move(interface)) {}
  std::expected<std::optional<AnyCanFrame>, std::string> read_frame();
  std::string socket_error(const char* what, int err);  // counts ENETDOWN, returns the message
  std::unexpected<std::string> tx_failure(std::string why);   // counted in tx_failures
  std::expected<void, std::string> write_frame(const void* raw, size_t size, const std::string& what);
  std::string down_message() const;
  std::string gone_message() const;
  void mark_down();
  bool interface_up() const;
  void recheck_up();  // while down: end the episode once SIOCGIFFLAGS says IFF_UP (or find it gone)

  const int fd_;
  const int ifindex_;               // what the socket is bound to; a replugged adapter gets a new one
  const std::string interface_;
  std::atomic<bool> down_ = false;  // in a down episode; send and receive may be on two threads
  std::atomic<bool> gone_ = false;  // unplugged (ENODEV): for good, the caller must open() again
  mutable std::mutex mutex_;        // counters are read from other threads (diagnostics)
  uint32_t kernel_drops_ = 0;       // last cumulative SO_RXQ_OVFL value
  CanBusCounters counters_;
  uint64_t refused_ = 0;
  TimePoint last_rx_{};
  std::optional<std::chrono::nanoseconds> last_kernel_stamp_;
  RealtimeToSteady to_steady_;      // only the reading thread converts
};

}  // namespace pd::drivers
