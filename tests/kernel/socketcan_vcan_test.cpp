// Runs inside the QEMU guest (tests/kernel/run_vm.sh), on a real kernel with vcan0 up: the
// project's real SocketCAN backend, unchanged, and the WAM driver through it against the
// simulated pucks bridged onto vcan0 from another socket.
#include <gtest/gtest.h>

#include "tests/support/can_frames.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "drivers/can/socketcan_bus.h"
#include "drivers/wam/wam_driver.h"
#include "firmware_iface/candump.h"
#include "firmware_iface/puck_protocol.h"
#include "firmware_iface/puck_traffic.h"
#include "mocks/wam/puck_server.h"
#include "mocks/wam/sim_arm.h"

namespace pd {
namespace {

using drivers::SocketCanBus;

constexpr auto frame = test::can_frame;

std::unique_ptr<SocketCanBus> open(drivers::SocketCanOptions o = {}) {
  auto b = SocketCanBus::open("vcan0", std::move(o));
  if (!b) ADD_FAILURE() << b.error();
  return b ? std::move(*b) : nullptr;
}

TEST(VcanSocketCan, FramesGoFromOneSocketToAnotherWithKernelTimestamps) {
  auto a = open(), b = open();
  ASSERT_TRUE(a && b);
  const auto sent = frame(0x463, {0x01, 0x23, 0x45});
  const auto before = std::chrono::steady_clock::now();
  ASSERT_TRUE(a->send(sent));
  auto rx = b->receive(std::chrono::milliseconds(500));
  ASSERT_TRUE(rx) << rx.error();
  ASSERT_TRUE(*rx);
  EXPECT_EQ(**rx, sent);
  const auto at = b->last_receive_time();
  ASSERT_TRUE(at);
  EXPECT_GE(*at + std::chrono::milliseconds(5), before);   // the kernel's stamp, moved onto steady time
  EXPECT_LE(*at, std::chrono::steady_clock::now() + std::chrono::milliseconds(5));
  EXPECT_EQ(b->counters().rx_frames, 1u);
  EXPECT_EQ(a->counters().tx_frames, 1u);
  // Extended and remote frames too.
  fw::CanFrame ext = frame(0x12345678, {1, 2});
  ext.extended = true;
  fw::CanFrame rtr = frame(0x123, {});
  rtr.remote = true;
  rtr.len = 2;
  ASSERT_TRUE(a->send(ext));
  ASSERT_TRUE(a->send(rtr));
  auto r1 = b->receive(std::chrono::milliseconds(500));
  auto r2 = b->receive(std::chrono::milliseconds(500));
  ASSERT_TRUE(r1 && *r1 && r2 && *r2);
  EXPECT_EQ(**r1, ext);
  EXPECT_TRUE((*r2)->remote);
  EXPECT_EQ((*r2)->id, 0x123u);
}

TEST(VcanSocketCan, FiltersPassOnlyWhatTheyName) {
  auto a = open();
  drivers::SocketCanOptions o;
  o.filters.push_back({0x400 | (3 << 5) | 3, 0x7FF, false});   // puck 3's position replies only
  auto b = open(o);
  ASSERT_TRUE(a && b);
  ASSERT_TRUE(a->send(frame(0x443, {0, 0, 1})));
  ASSERT_TRUE(a->send(frame(0x463, {0, 0, 2})));
  auto rx = b->receive(std::chrono::milliseconds(500));
  ASSERT_TRUE(rx && *rx);
  EXPECT_EQ((*rx)->id, 0x463u);
  auto none = b->receive(std::chrono::milliseconds(50));
  ASSERT_TRUE(none);
  EXPECT_FALSE(*none);
}

TEST(VcanSocketCan, AnInterfaceThatGoesDownIsReportedAndRecovered) {
  auto a = open(), b = open();
  ASSERT_TRUE(a && b);
  ASSERT_EQ(std::system("ip link set vcan0 down"), 0);
  auto s = a->send(frame(0x001, {0x05}));
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("interface is down"), std::string::npos) << s.error();
  auto r = b->receive(std::chrono::milliseconds(50));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("interface is down"), std::string::npos) << r.error();
  EXPECT_EQ(b->counters().interface_down, 1u);
  ASSERT_EQ(std::system("ip link set vcan0 up"), 0);
  // The same sockets work again.
  bool sent = false;
  for (int i = 0; i < 20 && !sent; ++i) {
    sent = a->send(frame(0x001, {0x05})).has_value();
    if (!sent) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(sent);
  std::optional<fw::CanFrame> got;
  for (int i = 0; i < 20 && !got; ++i) {
    auto rx = b->receive(std::chrono::milliseconds(50));
    if (rx && *rx) got = **rx;
  }
  ASSERT_TRUE(got);
  EXPECT_EQ(got->id, 0x001u);
  EXPECT_EQ(b->counters().interface_down, 1u);   // one episode
}

TEST(VcanSocketCan, AReaderThatFallsBehindCountsTheKernelsDrops) {
  auto a = open(), b = open();
  ASSERT_TRUE(a && b);
  int sent = 0;
  for (int i = 0; i < 20000; ++i) sent += a->send(frame(0x010, {static_cast<uint8_t>(i)})).has_value();
  ASSERT_GT(sent, 1000);
  int got = 0;
  while (true) {
    auto rx = b->receive(std::chrono::milliseconds(20));
    if (!rx || !*rx) break;
    ++got;
  }
  EXPECT_LT(got, sent);
  // The kernel hands the drop count over with the next frame it queues after the drops.
  ASSERT_TRUE(a->send(frame(0x011, {0})));
  auto last = b->receive(std::chrono::milliseconds(500));
  ASSERT_TRUE(last && *last);
  EXPECT_EQ(b->counters().rx_overflows, static_cast<uint64_t>(sent - got)) << "sent " << sent << ", read " << got;
}

// An emulated CPU, maybe sharing the machine with other tests: the WAM tests check the path
// through the kernel, not timing, so the cycle gets room.
drivers::WamConfig guest_wam_config() {
  auto config = drivers::WamConfig::wam4();
  config.reply_timeout = std::chrono::milliseconds(15);
  config.probe_timeout = std::chrono::milliseconds(100);
  config.period = std::chrono::milliseconds(20);
  config.watchdog = std::chrono::milliseconds(200);
  return config;
}

// The simulated pucks on the far side of vcan0, served from another socket (the loop
// pd-mockd runs).
class PuckBridge {
 public:
  PuckBridge() : arm_(mocks::SimArmSpec::wam4(), &clock_, false), bus_(open()) {
    if (!bus_) return;
    thread_ = std::thread([this] { mocks::serve_pucks(*bus_, arm_, clock_, stop_); });
  }
  ~PuckBridge() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  mocks::SimArm& arm() { return arm_; }

 private:
  SteadyClock clock_;
  mocks::SimArm arm_;
  std::unique_ptr<SocketCanBus> bus_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST(VcanWam, TheDriverWakesProbesAndCyclesThroughTheKernel) {
  PuckBridge pucks;
  auto bus = open();
  ASSERT_TRUE(bus);
  SteadyClock clock;
  const auto config = guest_wam_config();
  drivers::WamDriver wam(*bus, clock, config);
  auto c = wam.configure();
  ASSERT_TRUE(c) << c.error();
  ASSERT_EQ(wam.pucks().size(), 4u);
  ASSERT_TRUE(wam.activate());
  int ok = 0;
  for (int k = 0; k < 100; ++k) {
    const auto next = clock.now() + config.period;
    (void)wam.write({clock.now(), wam.state().q, {}, {}});
    auto s = wam.cycle();
    ASSERT_TRUE(s) << s.error();
    ok += !s->stale;
    clock.sleep_until(next);
  }
  EXPECT_GT(ok, 80);
  // Unpowered (nobody pressed Shift-Activate), the arm rests where it powered up.
  const auto rest = mocks::SimArmSpec::wam4().q0;
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(wam.state().q[i], rest[i], 0.01);
  EXPECT_GE(bus->counters().rx_frames, 400u);   // four positions a cycle, and the probe
  ASSERT_TRUE(wam.deactivate());
}

// The mock arm as its own process (pd-mockd, copied into the guest's /tools), the driver in this
// one: the traffic goes through the kernel between processes as on the rig. A third socket
// records it all as candump -L lines, which must parse back to the same frames and decode as
// puck traffic, line for line.
TEST(VcanWam, TheDriverAgainstPdMockdInAnotherProcessAndTheTrafficAsCandump) {
  const char* mockd = "/tools/pd-mockd";
  ASSERT_EQ(::access(mockd, X_OK), 0) << mockd << " not in the guest";
  auto tap = open();
  ASSERT_TRUE(tap);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::execl(mockd, mockd, "--bus", "socketcan:vcan0", "--duration", "60", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  {
    // Started late on a loaded emulated CPU: ask puck 1 its STAT until pd-mockd answers.
    auto ask = open();
    ASSERT_TRUE(ask);
    bool answered = false;
    for (int i = 0; i < 100 && !answered; ++i) {
      ASSERT_TRUE(ask->send(frame(0x001, {0x05})));
      for (auto rx = ask->receive(std::chrono::milliseconds(100)); rx && *rx && !answered;
           rx = ask->receive(std::chrono::milliseconds(0)))
        answered = (**rx).id == 0x426;
    }
    ASSERT_TRUE(answered) << "pd-mockd did not answer within 10 s";
  }
  std::vector<std::string> lines;
  SteadyClock clock;
  const TimePoint t0 = clock.now();
  auto drain = [&] {
    while (auto f = tap->receive(std::chrono::microseconds(0))) {
      if (!*f) break;
      const auto us = std::chrono::duration_cast<std::chrono::microseconds>(clock.now() - t0).count();
      lines.push_back(fw::format_candump({us, "vcan0", **f}));
    }
  };
  {
    auto bus = open();
    ASSERT_TRUE(bus);
    const auto config = guest_wam_config();
    drivers::WamDriver wam(*bus, clock, config);
    auto c = wam.configure();
    drain();
    ASSERT_TRUE(c) << c.error();
    ASSERT_EQ(wam.pucks().size(), 4u);
    ASSERT_TRUE(wam.activate());
    int ok = 0;
    for (int k = 0; k < 50; ++k) {
      const auto next = clock.now() + config.period;
      (void)wam.write({clock.now(), wam.state().q, {}, {}});
      auto s = wam.cycle();
      ASSERT_TRUE(s) << s.error();
      ok += !s->stale;
      drain();
      clock.sleep_until(next);
    }
    EXPECT_GT(ok, 40);
    ASSERT_TRUE(wam.deactivate());
  }
  ::kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "pd-mockd status " << status;
  drain();
  ASSERT_GT(lines.size(), 300u);
  EXPECT_EQ(tap->counters().rx_overflows, 0u);
  int undecoded = 0;
  for (const auto& line : lines) {
    auto parsed = fw::parse_candump(line);
    ASSERT_TRUE(parsed) << line << ": " << parsed.error();
    EXPECT_EQ(fw::format_candump(*parsed), line);
    if (!fw::puck::describe(parsed->frame)) ++undecoded;
  }
  EXPECT_EQ(undecoded, 0);
}

// The bench tools as the rig's people use them, three processes on vcan0: pd-mockd serving the
// arm, pd-diag can dump recording, pd-diag wam probe asking; the recording decodes through
// pd-diag can decode, line for line. An emulated CPU shared with other tests starts a process
// late and answers late, so no step trusts a sleep: puck 1 is asked its STAT until its answer
// shows in the recording (both daemons are up), the dump is stopped with SIGINT as candump is,
// and the probe waits 300 ms an answer, where the rig's pucks answer within a millisecond.
TEST(VcanTools, PdDiagDumpsWhatProbeAndPdMockdSayAndItDecodes) {
  ASSERT_EQ(::access("/tools/pd-diag", X_OK), 0);
  ASSERT_EQ(::access("/tools/pd-mockd", X_OK), 0);
  const char* script =
      "/tools/pd-mockd --bus socketcan:vcan0 --duration 60 2>/dev/null & m=$!; "
      "/tools/pd-diag can dump --bus socketcan:vcan0 > /tmp/can.log & d=$!; i=0; "
      "until grep -q 'vcan0 426#' /tmp/can.log; do "
      "  i=$((i+1)); [ $i -le 100 ] || exit 10; "
      "  /tools/pd-diag can send --bus socketcan:vcan0 001#05 > /dev/null || exit 10; sleep 0.1; "
      "done; "
      "/tools/pd-diag wam probe --bus socketcan:vcan0 --timeout 300 > /tmp/probe.txt || exit 11; "
      "kill -INT $d; wait $d || exit 12; kill $m; wait $m; "
      "grep -c 'RESET (monitor firmware)' /tmp/probe.txt > /tmp/pucks.txt; "
      "/tools/pd-diag can decode < /tmp/can.log > /tmp/decoded.txt || exit 13; "
      "[ $(wc -l < /tmp/can.log) -eq $(wc -l < /tmp/decoded.txt) ] || exit 14; "
      "[ $(wc -l < /tmp/can.log) -gt 10 ] || exit 15";
  const int rc = std::system(script);
  ASSERT_TRUE(WIFEXITED(rc)) << rc;
  EXPECT_EQ(WEXITSTATUS(rc), 0) << "the tools' pipeline failed at step " << WEXITSTATUS(rc);
  std::FILE* f = std::fopen("/tmp/pucks.txt", "r");
  ASSERT_NE(f, nullptr);
  int pucks = 0;
  EXPECT_EQ(std::fscanf(f, "%d", &pucks), 1);
  std::fclose(f);
  EXPECT_EQ(pucks, 4);   // the four pucks of the simulated WAM, asleep as at power-up
}

}  // namespace
}  // namespace pd
