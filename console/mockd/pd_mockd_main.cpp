// pd-mockd: the mock WAM (simulated pucks, safety puck and arm physics) served on a real CAN
// interface, as its own process, so that the real driver in another process (pd-remote, the
// kernel tests, pd-diag wam) talks to it through SocketCAN exactly as to the arm on the rig.
//   pd-mockd --bus socketcan:IFACE [--arm wam4|wam7] [--duration S] [--activate-after S]
//            [--heartbeat-ms MS]
// The simulated pendant's Shift-Activate (motor power on, as the person at the rig presses it)
// comes --activate-after seconds after start, or whenever pd-mockd gets SIGUSR1.
#include <atomic>
#include <csignal>
#include <thread>

#include <fmt/format.h>

#include "console/common/cli.h"
#include "console/common/program.h"
#include "drivers/can/socketcan_bus.h"
#include "mocks/wam/puck_server.h"

namespace {
std::atomic<bool> g_stop{false};
std::atomic<bool> g_activate{false};

int run(int argc, char** argv) {
  using namespace pd;
  // This process answers the driver on a real bus: its own output must never end it.
  console::ignore_sigpipe();
  std::string bus_spec, arm = "wam4";
  double duration = 0, activate_after = -1;
  bool help = false;
  double heartbeat_ms = std::chrono::duration<double, std::milli>(mocks::SimSafetySpec{}.heartbeat_timeout).count();
  const std::vector<cli::Flag> flags = {
      {"bus", true, "socketcan:IFACE", [&](const std::string& v) -> std::expected<void, std::string> {
         if (!v.starts_with("socketcan:") || v.size() <= 10) return std::unexpected(std::string("expected socketcan:IFACE"));
         bus_spec = v;
         return {};
       }},
      {"arm", true, "wam4 or wam7", [&](const std::string& v) -> std::expected<void, std::string> {
         if (v != "wam4" && v != "wam7") return std::unexpected(fmt::format("'{}' is not wam4 or wam7", v));
         arm = v;
         return {};
       }},
      {"duration", true, "seconds, 0: until SIGINT/SIGTERM", [&](const std::string& v) -> std::expected<void, std::string> {
         auto d = cli::parse_double(v, 0.0, 1e7);
         if (!d) return std::unexpected(d.error());
         duration = *d;
         return {};
       }},
      cli::number_flag("activate-after", "press Shift-Activate on the simulated pendant this many seconds after start "
                       "(default: never; SIGUSR1 presses it too)", activate_after, 0, 1e7),
      cli::number_flag("heartbeat-ms", "the safety puck's heartbeat timeout: no position reply on the bus for this "
                       "long and it cuts motor power (default 50; an emulated CPU needs more)", heartbeat_ms, 1, 10000),
      cli::switch_flag("help", "this text", help),
  };
  // Before anything else: SIGUSR1's default action would end the process.
  std::signal(SIGUSR1, [](int) { g_activate = true; });
  if (auto r = cli::parse(argc, argv, flags); !r) {
    console::say(stderr, "pd-mockd: {}\n", r.error());
    return 2;
  }
  if (help) {
    console::say(stdout, "{}",
                 cli::usage("pd-mockd",
                            "The mock WAM (simulated pucks, safety puck and arm physics) on a real CAN interface,\n"
                            "for pd-remote, pd-diag or the kernel tests in another process. SIGUSR1 presses\n"
                            "Shift-Activate on its simulated pendant.",
                            flags));
    return 0;
  }
  if (bus_spec.empty()) {
    console::say(stderr, "pd-mockd: --bus: needed (socketcan:IFACE)\n");
    return 2;
  }
  const std::string iface = bus_spec.substr(10);
  auto bus = drivers::SocketCanBus::open(iface);
  if (!bus) {
    console::say(stderr, "pd-mockd: {}\n", bus.error());
    return 1;
  }
  SteadyClock clock;
  mocks::SimArmSpec spec = arm == "wam7" ? mocks::SimArmSpec::wam7() : mocks::SimArmSpec::wam4();
  if (spec.safety)
    spec.safety->heartbeat_timeout = std::chrono::duration_cast<Duration>(std::chrono::duration<double, std::milli>(heartbeat_ms));
  mocks::SimArm sim(spec, &clock, false);
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  std::thread timer;
  if (duration > 0)
    timer = std::thread([duration] {
      const auto end = std::chrono::steady_clock::now() + from_seconds(duration);
      while (!g_stop && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      g_stop = true;
    });
  console::say(stderr, "pd-mockd: the simulated {} on {} (pucks in RESET, as at power-up)\n", arm, iface);
  const TimePoint started = clock.now();
  bool activated_by_time = false;
  const auto c = mocks::serve_pucks(**bus, sim, clock, g_stop, [&](mocks::SimArm& arm) {
    const bool due = activate_after >= 0 && !activated_by_time && clock.now() - started >= from_seconds(activate_after);
    if (!due && !g_activate.exchange(false)) return;
    activated_by_time |= due;
    if (auto* safety = arm.safety()) {
      const auto before = safety->mode();
      safety->shift_activate();
      console::say(stderr, "pd-mockd: Shift-Activate pressed on the pendant: safety mode {} -> {}\n",
                   static_cast<int>(before), static_cast<int>(safety->mode()));
    }
  });
  if (timer.joinable()) timer.join();
  console::say(stderr, "pd-mockd: {} frames from the host, {} replies, {} receive and {} send errors{}\n", c.from_host,
                 c.to_host, c.receive_errors, c.send_errors,
                 console::unwritten_lines() > 0 ? fmt::format("; {} log lines not written", console::unwritten_lines())
                                                : std::string());
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return pd::console::run_main("pd-mockd", run, argc, argv); }
