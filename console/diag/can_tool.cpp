// pd-diag can: decode, dump and send, in candump's formats.
#include <csignal>
#include <cstdio>
#include <iostream>
#include <variant>

#include <fmt/format.h>

#include "console/common/cli.h"
#include "console/diag/candump_decode.h"
#include "console/diag/diag_bus.h"
#include "console/diag/diag_tools.h"
#include "drivers/wam/wam_driver.h"
#include "firmware_iface/candump.h"
#include "firmware_iface/puck_traffic.h"

namespace pd::diag {
namespace {

volatile std::sig_atomic_t g_interrupted = 0;

int usage_error(const std::string& what) {
  fmt::print(stderr, "pd-diag: can {}\n", what);
  return 2;
}

int can_decode(bool json) {
  return decode_candump_log(
      std::cin, json,
      [](const fw::CanFrame& f) -> std::expected<DecodedFrame, std::string> {
        auto m = fw::puck::describe(f);
        if (!m) return std::unexpected(m.error());
        return DecodedFrame{fw::puck::to_text(*m), fw::puck::to_json(*m)};
      },
      "puck traffic", "the pucks speak classic CAN");
}

int64_t micros(Duration d) { return std::chrono::duration_cast<std::chrono::microseconds>(d).count(); }

void print_line(const std::string& interface, int64_t us, const fw::CanFrame& f,
                fw::CandumpDirection dir = fw::CandumpDirection::Unknown) {
  fmt::print("{}\n", fw::format_candump({us, interface, f, dir}));
}

// The simulated WAM as the driver brings it up and holds it: every frame on the bus.
int dump_sim(DiagBus& b, double duration_s, int64_t count) {
  SimClock& clock = *b.sim_clock();
  const TimePoint start = clock.now();
  int64_t printed = 0;
  b.sim->bus().set_tap([&](const fw::CanFrame& f, TimePoint t) {
    if (count > 0 && printed >= count) return;
    print_line(b.interface, micros(t - start), f);
    ++printed;
  });
  const bool seven = b.spec == "sim:wam7";
  drivers::WamDriver wam(b.sim->bus(), clock, seven ? drivers::WamConfig::wam7() : drivers::WamConfig::wam4());
  const TimePoint end = start + from_seconds(duration_s);
  auto done = [&] { return clock.now() >= end || (count > 0 && printed >= count); };
  if (auto r = wam.configure(); !r) {
    fmt::print(stderr, "pd-diag: can dump: the simulated WAM did not configure: {}\n", r.error());
    return 1;
  }
  if (!done()) {
    if (auto r = wam.activate(); !r) {
      fmt::print(stderr, "pd-diag: can dump: {}\n", r.error());
      return 1;
    }
    b.sim->safety()->shift_activate();   // the operator at the pendant
  }
  for (TimePoint slot = clock.now(); !done();) {
    slot += wam.config().period;
    clock.advance_to(slot);
    if (auto s = wam.cycle(); !s) {
      fmt::print(stderr, "pd-diag: can dump: {}\n", s.error());
      return 1;
    }
  }
  std::fflush(stdout);
  return 0;
}

int dump_real(DiagBus& b, double duration_s, int64_t count, int64_t rcvbuf) {
  std::signal(SIGINT, [](int) { g_interrupted = 1; });
  // The kernel doubles what it is asked for its own bookkeeping; less than that is a cap.
  if (const int granted = b.socketcan->receive_buffer_bytes(); rcvbuf > 0 && granted < 2 * rcvbuf)
    fmt::print(stderr, "pd-diag: can dump: --rcvbuf {}: the kernel granted a receive queue of {} bytes (capped by "
                       "net.core.rmem_max; as root the cap does not apply)\n", rcvbuf, granted);
  const auto start = std::chrono::steady_clock::now();
  int64_t printed = 0;
  uint32_t drops_shown = 0;
  while (!g_interrupted && (count <= 0 || printed < count) &&
         (duration_s <= 0 || std::chrono::steady_clock::now() - start < from_seconds(duration_s))) {
    // A frame already queued is printed without a flush: under a burst the output goes out in
    // blocks, not a write per frame (which is what made the kernel drop for us); once the
    // queue is empty, what was printed is flushed before waiting.
    auto rx = b.socketcan->receive_any(std::chrono::microseconds(0));
    if (rx && !*rx) {
      std::fflush(stdout);
      rx = b.socketcan->receive_any(std::chrono::milliseconds(100));
    }
    if (!rx) {
      fmt::print(stderr, "pd-diag: can dump: {}\n", rx.error());
      return 1;
    }
    if (!*rx) continue;
    // The kernel tells its drops with the first frame it queues after them: say so before that
    // frame, in candump -d's words.
    if (const uint32_t total = b.socketcan->kernel_drops(); total != drops_shown) {
      fmt::print("{}\n", fw::format_dropcount(b.interface, total - drops_shown, total));
      drops_shown = total;
    }
    // The kernel's own receive stamp, as candump prints it (the time of the read where the
    // kernel gave none).
    const auto stamp = b.socketcan->last_kernel_time().value_or(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()));
    fw::CandumpLine line{std::chrono::duration_cast<std::chrono::microseconds>(stamp).count(), b.interface, {}};
    if (const auto* classic = std::get_if<fw::CanFrame>(&**rx)) line.frame = *classic;
    else line.fd = std::get<fw::CanFdFrame>(**rx);
    fmt::print("{}\n", fw::format_candump(line));
    ++printed;
  }
  std::fflush(stdout);
  if (drops_shown) fmt::print(stderr, "pd-diag: can dump: the kernel dropped {} frames for this dump\n", drops_shown);
  return 0;
}

int can_send(DiagBus& b, const std::string& frame_text) {
  auto parsed = fw::parse_cansend(frame_text);
  if (!parsed) return usage_error("send: " + parsed.error());
  if (const auto* fd = std::get_if<fw::CanFdFrame>(&*parsed)) {
    if (!b.socketcan) return usage_error(fmt::format("send: '{}': a CAN FD frame; the simulated WAM bus is classic CAN", frame_text));
    if (auto s = b.socketcan->send_fd(*fd); !s) {
      fmt::print(stderr, "pd-diag: can send: {}\n", s.error());
      return 1;
    }
    return 0;
  }
  const fw::CanFrame frame = std::get<fw::CanFrame>(*parsed);
  if (auto s = b.bus().send(frame); !s) {
    fmt::print(stderr, "pd-diag: can send: {}\n", s.error());
    return 1;
  }
  if (!b.sim) return 0;
  // On the simulated bus, show what the nodes answered, as candump -x would.
  SimClock& clock = *b.sim_clock();
  const TimePoint start = clock.now();
  print_line(b.interface, 0, frame, fw::CandumpDirection::Tx);
  const TimePoint end = start + std::chrono::milliseconds(5);
  while (clock.now() < end) {
    auto rx = b.bus().receive(std::chrono::duration_cast<std::chrono::microseconds>(end - clock.now()));
    if (!rx || !*rx) break;
    print_line(b.interface, micros(b.bus().last_receive_time().value_or(clock.now()) - start), **rx,
               fw::CandumpDirection::Rx);
  }
  return 0;
}

}  // namespace

int can_tool(const std::vector<std::string>& args) {
  if (args.empty()) return usage_error("needs a command: decode, dump or send");
  const std::string cmd = args[0];
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  bool json = false;
  std::string bus_spec;
  double duration = -1;
  int64_t count = 0;
  int64_t rcvbuf = 0;
  std::vector<cli::Flag> flags;
  if (cmd == "decode") {
    flags.push_back({"json", false, "one JSON object a line", [&](const std::string&) -> std::expected<void, std::string> {
                       json = true;
                       return {};
                     }});
  } else if (cmd == "dump" || cmd == "send") {
    flags.push_back({"bus", true, "", [&](const std::string& v) -> std::expected<void, std::string> {
                       bus_spec = v;
                       return {};
                     }});
    if (cmd == "dump") {
      flags.push_back({"duration", true, "", [&](const std::string& v) -> std::expected<void, std::string> {
                         auto d = cli::parse_double(v, 0.0, 86400.0);
                         if (!d) return std::unexpected(d.error());
                         duration = *d;
                         return {};
                       }});
      flags.push_back({"count", true, "", [&](const std::string& v) -> std::expected<void, std::string> {
                         auto c = cli::parse_int(v, 1, int64_t{1} << 40);
                         if (!c) return std::unexpected(c.error());
                         count = *c;
                         return {};
                       }});
      flags.push_back({"rcvbuf", true, "", [&](const std::string& v) -> std::expected<void, std::string> {
                         auto c = cli::parse_int(v, 1024, int64_t{1} << 30);
                         if (!c) return std::unexpected(c.error());
                         rcvbuf = *c;
                         return {};
                       }});
    }
  } else {
    return usage_error(fmt::format("'{}': unknown command (decode, dump or send)", cmd));
  }
  auto positional = cli::parse_mixed(rest, flags);
  if (!positional) return usage_error(fmt::format("{}: {}", cmd, positional.error()));
  const size_t want = cmd == "send" ? 1 : 0;
  if (positional->size() != want)
    return usage_error(positional->size() > want
                           ? fmt::format("{}: '{}': unexpected argument", cmd, (*positional)[want])
                           : fmt::format("{}: needs the frame to send, ID#DATA", cmd));
  if (cmd == "decode") return can_decode(json);
  // A dump shows every frame on the wire, CAN FD ones too, as candump does.
  drivers::SocketCanOptions options;
  options.fd_frames = cmd == "dump";
  options.receive_buffer_bytes = static_cast<int>(rcvbuf);
  auto bus = open_bus("can " + cmd, bus_spec, options);
  if (!bus) return bus.error();
  if (cmd == "send") return can_send(*bus, (*positional)[0]);
  if (bus->sim) return dump_sim(*bus, duration < 0 ? 2.0 : duration, count);
  return dump_real(*bus, duration < 0 ? 0.0 : duration, count, rcvbuf);
}

}  // namespace pd::diag
