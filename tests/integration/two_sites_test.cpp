// pd-remote and pd-console as two processes on loopback, on the mock rig: the standard run
// against pd-sim's (the model crossing the link), a console killed with SIGKILL, an unlisted
// key, a 5 s outage of the network between them, and a remote killed and restarted under a
// running console, its map reloaded.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "tests/support/child_process.h"
#include "tests/support/sanitizer_pace.h"
#include "tests/support/tcp_proxy.h"

namespace {

using pd::test::Child;
using pd::test::read_file;
using pd::test::wait_for_text;
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

int64_t now_ns() { return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count(); }

struct TraceRow {
  int64_t t_ns;
  int link_up;
  uint64_t holds, commands;
  double x, y, z;
};

std::vector<TraceRow> read_trace(const fs::path& p) {
  std::ifstream f(p);
  std::string line;
  std::getline(f, line);   // header
  std::vector<TraceRow> rows;
  while (std::getline(f, line)) {
    TraceRow r{};
    if (std::sscanf(line.c_str(), "%ld,%d,%lu,%lu,%lf,%lf,%lf", &r.t_ns, &r.link_up, &r.holds, &r.commands, &r.x, &r.y,
                    &r.z) == 7)
      rows.push_back(r);
  }
  return rows;
}

double distance(const TraceRow& a, const TraceRow& b) {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
}

class TwoSites : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() /
          fmt::format("pd-two-sites-{}-{}", ::getpid(), ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (const char* who : {"remote", "console", "stranger"}) {
      Child k({PD_DIAG, "keygen", (dir / who).string()}, dir / fmt::format("keygen-{}.log", who));
      ASSERT_EQ(k.wait(10s), 0) << read_file(dir / fmt::format("keygen-{}.log", who));
    }
    port = 20000 + (::getpid() * 7 + ::testing::UnitTest::GetInstance()->random_seed()) % 20000;
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir);
  }
  std::vector<std::string> remote_args(double duration, const std::string& extra_trace = "") const {
    std::vector<std::string> a{PD_REMOTE, "--key", (dir / "remote.key").string(), "--allow", (dir / "console.pub").string(),
                               "--listen", fmt::format("tcp://127.0.0.1:{}", port), "--duration", fmt::format("{}", duration),
                               "--status-every", "0"};
    if (!extra_trace.empty()) a.insert(a.end(), {"--trace", extra_trace});
    return a;
  }
  std::vector<std::string> console_args(double duration, const std::string& out, int at_port = 0,
                                        const char* key = "console") const {
    return {PD_CONSOLE, "--key", (dir / fmt::format("{}.key", key)).string(), "--server-key", (dir / "remote.pub").string(),
            "--connect", fmt::format("tcp://127.0.0.1:{}", at_port ? at_port : port), "--duration", fmt::format("{}", duration),
            "--out", out};
  }
  fs::path dir;
  int port = 0;
};

TEST_F(TwoSites, TheStandardRunAgreesWithPdSim) {
  const double seconds = 10;   // the whole standard motion
  Child sim({PD_SIM, "--duration", fmt::format("{}", seconds), "--out", (dir / "sim").string()}, dir / "sim.log");
  ASSERT_EQ(sim.wait(300s), 0) << read_file(dir / "sim.log");

  // The standard link: 300 ms round trip, 5 ms jitter, half each way.
  auto ra = remote_args(seconds + 8);
  ra.insert(ra.end(), {"--add-delay", "0.15", "--jitter", "0.005"});
  Child remote(ra, dir / "remote.log");
  ASSERT_TRUE(wait_for_text(dir / "remote.log", "listening on", 30s)) << read_file(dir / "remote.log");
  auto ca = console_args(seconds, (dir / "console").string());
  // 15 views a second: two programs rendering on llvmpipe share 2 cores here; the means
  // compare all the same (the views sample the same motion).
  ca.insert(ca.end(), {"--add-delay", "0.15", "--jitter", "0.005", "--display-hz", "15"});
  Child console(ca, dir / "console.log");
  ASSERT_EQ(console.wait(120s), 0) << read_file(dir / "console.log");
  remote.signal(SIGTERM);
  EXPECT_EQ(remote.wait(30s), 0) << read_file(dir / "remote.log");

  const auto s = nlohmann::json::parse(read_file(dir / "sim" / "metrics.json"));
  const auto c = nlohmann::json::parse(read_file(dir / "console" / "metrics.json"));
  // Two programs rendering on 2 cores: 10-15 views a second; a mean over 30 moving views
  // still compares within the tolerance below (pd-sim's per-frame spread is a few dB).
  ASSERT_GT(c["moving_frames"].get<int>(), 30) << "the console saw too little of the motion to compare";
  for (const char* mode : {"delayed", "plane"}) {
    const double sp = s["modes"][mode]["psnr_db_moving"], cp = c["modes"][mode]["psnr_db_moving"];
    const double ss = s["modes"][mode]["ssim_moving"], cs = c["modes"][mode]["ssim_moving"];
    EXPECT_NEAR(cp, sp, 1.0) << mode << ": PSNR (moving) of the two-process run against pd-sim's";
    EXPECT_NEAR(cs, ss, 0.05) << mode << ": SSIM (moving)";
  }
  // The prediction still pays over the network.
  EXPECT_GT(c["modes"]["plane"]["psnr_db_moving"].get<double>(), c["modes"]["delayed"]["psnr_db_moving"].get<double>() + 3);
  // The model crossed the link (a snapshot, then deltas, none refused), the console rose to
  // it, and it predicts as pd-sim's does. Here the remote's reconstruction runs in real time
  // on a machine the console's rendering shares, and its mapper skips keyframes while busy,
  // which pd-sim's simulated clock never makes it do: 10-12 keyframes where pd-sim has 13,
  // and a model view of 21.0-23.5 dB here against pd-sim's 23.3 in ten runs: a wider tolerance,
  // and the model must still beat the plane warp.
  EXPECT_GT(c["model"]["updates"].get<int>(), 5);
  EXPECT_EQ(c["model"]["snapshots"].get<int>(), 1);
  EXPECT_EQ(c["model"]["refused"].get<int>(), 0);
  EXPECT_GT(c["model"]["keyframes"].get<int>(), 5);
  EXPECT_GT(c["mode_frames"].value("model", 0), 0) << "the console never showed the model";
  const double cm = c["modes"]["model"]["psnr_db_moving"], sm = s["modes"]["model"]["psnr_db_moving"];
  EXPECT_NEAR(cm, sm, 3.0) << "model: PSNR (moving) of the two-process run against pd-sim's";
  EXPECT_GT(cm, c["modes"]["plane"]["psnr_db_moving"].get<double>() + 1.0) << "the model pays over the network too";
  std::printf("two sites: moving views %d; PSNR moving delayed %.2f/%.2f, plane %.2f/%.2f, model %.2f/%.2f "
              "(console/pd-sim); model updates %d, keyframes %d\n",
              c["moving_frames"].get<int>(), c["modes"]["delayed"]["psnr_db_moving"].get<double>(),
              s["modes"]["delayed"]["psnr_db_moving"].get<double>(), c["modes"]["plane"]["psnr_db_moving"].get<double>(),
              s["modes"]["plane"]["psnr_db_moving"].get<double>(), cm, sm, c["model"]["updates"].get<int>(),
              c["model"]["keyframes"].get<int>());
  const auto& l = c["link"];
  EXPECT_NEAR(l["rtt_ms"].get<double>(), 300.0, 30.0);
  EXPECT_LT(std::abs(l["offset_ms"].get<double>()), l["offset_bound_ms"].get<double>());
  EXPECT_LT(l["down_mbit_s"].get<double>(), 15.0);
  EXPECT_NEAR(l["frame_age_ms_p50"].get<double>(), 150.0 + 33.0, 60.0) << "half the round trip plus waiting for a view";
  EXPECT_EQ(l["malformed"].get<int>() + l["duplicates"].get<int>(), 0);
}

TEST_F(TwoSites, AConsoleKilledWithSigkillHasTheArmHeldWithin20msOfItsConnectionClosing) {
  const fs::path trace = dir / "trace.csv";
  Child remote(remote_args(60, trace.string()), dir / "remote.log");
  ASSERT_TRUE(wait_for_text(dir / "remote.log", "listening on", 30s)) << read_file(dir / "remote.log");
  // Through a proxy, which sees when the dead console's connection closes.
  pd::test::TcpProxy network(static_cast<uint16_t>(port));
  Child console(console_args(60, (dir / "console").string(), network.port()), dir / "console.log");
  ASSERT_TRUE(wait_for_text(dir / "console.log", "connected to", 30s)) << read_file(dir / "console.log");
  // Into the standard motion's first sweep, where the camera moves at speed.
  std::this_thread::sleep_for(2500ms);
  const int64_t killed_at = now_ns();
  console.signal(SIGKILL);
  console.wait(10s);
  std::this_thread::sleep_for(1s);
  remote.signal(SIGTERM);
  ASSERT_EQ(remote.wait(30s), 0) << read_file(dir / "remote.log");

  const auto rows = read_trace(trace);
  ASSERT_GT(rows.size(), 1000u);
  // Moving before: over the 100 ms before the kill.
  size_t k = 0;
  while (k < rows.size() && rows[k].t_ns < killed_at) ++k;
  ASSERT_LT(k, rows.size());
  size_t before = k;
  while (before > 0 && rows[before].t_ns > killed_at - 100'000'000) --before;
  const double speed_before = distance(rows[before], rows[k]) / ((rows[k].t_ns - rows[before].t_ns) / 1e9);
  ASSERT_GT(speed_before, 0.02) << "the arm must be moving when the console dies, or the test shows nothing";
  // The hold is in force within 20 ms of the console's connection closing: the remote stops
  // commanding motion and the driver brakes as hard as its limits allow. The kernel closes a
  // killed process's sockets only after tearing down its memory, which for this console
  // (about 240 MB) takes 15-20 ms by itself; from SIGKILL, the bound is looser.
  size_t hold = k;
  while (hold < rows.size() && rows[hold].holds < 2) ++hold;
  ASSERT_LT(hold, rows.size()) << "the remote never held for its lost console";
  const int64_t closed_at = network.last_client_close_ns();
  ASSERT_GT(closed_at, killed_at);
  const double hold_ms = (rows[hold].t_ns - killed_at) / 1e6;
  const double react_ms = (rows[hold].t_ns - closed_at) / 1e6;
  EXPECT_LT(react_ms, 20.0) << "from the console's connection closing to the hold";
  EXPECT_LT(hold_ms, 50.0) << "from SIGKILL to the hold";
  EXPECT_EQ(rows[hold].link_up, 0);
  // And then the arm comes to rest and stays: braking from its speed, not following old commands.
  const TraceRow& last = rows.back();
  size_t still = rows.size() - 1;
  while (still > k && distance(rows[still - 1], last) < 0.0005) --still;
  const double still_ms = (rows[still].t_ns - killed_at) / 1e6;
  const double travel = distance(rows[k], last);
  EXPECT_LT(still_ms, 250.0) << "from SIGKILL to standing still";
  EXPECT_LT(travel, speed_before * 0.15) << "braking, not carrying on: travelled " << travel * 1000 << " mm";
  fmt::print("SIGKILL to hold: {:.1f} ms (the connection closed after {:.1f} ms, the hold {:.1f} ms later); to standing "
             "still {:.0f} ms, {:.1f} mm on (moving at {:.0f} mm/s before)\n",
             hold_ms, (closed_at - killed_at) / 1e6, react_ms, still_ms, travel * 1000, speed_before * 1000);
}

TEST_F(TwoSites, AConsoleWithAnUnlistedKeyIsRefusedAndTheArmNeverMoves) {
  const fs::path trace = dir / "trace.csv";
  Child remote(remote_args(60, trace.string()), dir / "remote.log");
  ASSERT_TRUE(wait_for_text(dir / "remote.log", "listening on", 30s)) << read_file(dir / "remote.log");
  Child console(console_args(5, (dir / "console").string(), 0, "stranger"), dir / "console.log");
  EXPECT_EQ(console.wait(60s), 1) << read_file(dir / "console.log");
  EXPECT_NE(read_file(dir / "console.log").find("refused this console's key"), std::string::npos) << read_file(dir / "console.log");
  remote.signal(SIGTERM);
  ASSERT_EQ(remote.wait(30s), 0);
  const auto rows = read_trace(trace);
  ASSERT_FALSE(rows.empty());
  for (const auto& r : rows) {
    EXPECT_EQ(r.commands, 0u);
    EXPECT_LT(distance(r, rows.front()), 1e-4);
  }
  const std::string log = read_file(dir / "remote.log");
  EXPECT_NE(log.find("refused keys"), std::string::npos) << log;
  EXPECT_EQ(log.find("refused keys 0"), std::string::npos) << "the remote counts the refusal: " << log;
}

TEST_F(TwoSites, AFiveSecondOutageHoldsTheArmAndBothSidesComeBack) {
  const fs::path trace = dir / "trace.csv";
  Child remote(remote_args(60, trace.string()), dir / "remote.log");
  ASSERT_TRUE(wait_for_text(dir / "remote.log", "listening on", 30s)) << read_file(dir / "remote.log");
  pd::test::TcpProxy network(static_cast<uint16_t>(port));
  Child console(console_args(14, (dir / "console").string(), network.port()), dir / "console.log");
  ASSERT_TRUE(wait_for_text(dir / "console.log", "connected to", 30s)) << read_file(dir / "console.log");
  std::this_thread::sleep_for(2s);
  network.cut();
  const int64_t cut_at = now_ns();
  ASSERT_TRUE(wait_for_text(dir / "console.log", "link lost", 3s)) << read_file(dir / "console.log");
  std::this_thread::sleep_for(5s);
  const int64_t restored_at = now_ns();
  network.restore();
  ASSERT_TRUE(wait_for_text(dir / "console.log", "link back", 10s)) << read_file(dir / "console.log");
  EXPECT_EQ(console.wait(60s), 0) << read_file(dir / "console.log");
  remote.signal(SIGTERM);
  ASSERT_EQ(remote.wait(30s), 0);

  const auto rows = read_trace(trace);
  // Held through the outage: from 50 ms after the cut until it is restored, still.
  const TraceRow* first = nullptr;
  uint64_t commands_before = 0, commands_after = 0;
  for (const auto& r : rows) {
    if (r.t_ns < cut_at) commands_before = r.commands;
    if (r.t_ns > cut_at + 50'000'000 && r.t_ns < restored_at) {
      if (!first) first = &r;
      EXPECT_LT(distance(r, *first), 0.0005) << "the arm moved during the outage";
      EXPECT_EQ(r.link_up, 0);
    }
    commands_after = r.commands;
  }
  ASSERT_NE(first, nullptr);
  EXPECT_GT(commands_after, commands_before + pd::test::at_pace(100)) << "commands flow again after the outage";
  const auto c = nlohmann::json::parse(read_file(dir / "console" / "metrics.json"));
  EXPECT_EQ(c["link"]["losses"].get<int>(), 1);
  EXPECT_GE(c["link"]["views_while_lost"].get<int>(), pd::test::at_pace(21)) << "views went on, showing the last frame";
  EXPECT_EQ(c["link"]["state"], "up");
  EXPECT_EQ(c["link"]["duplicates"].get<int>(), 0);
  // The model resynced after the outage: a snapshot on each connection, nothing refused.
  EXPECT_GE(c["model"]["snapshots"].get<int>(), 2);
  EXPECT_EQ(c["model"]["refused"].get<int>(), 0);
}

// The last "map saved" line's keyframe count (what the remote says is on disk), or -1.
int saved_keyframes(const std::string& log) {
  int n = -1;
  for (size_t at = log.find("map saved to"); at != std::string::npos; at = log.find("map saved to", at + 1)) {
    const size_t colon = log.find(": ", at);
    if (colon != std::string::npos) n = std::atoi(log.c_str() + colon + 2);
  }
  return n;
}

TEST_F(TwoSites, ARemoteKilledAndRestartedReloadsItsMapAndGetsItsConsoleBack) {
  const std::string map = (dir / "remote.map").string();
  auto ra = remote_args(60);
  ra.insert(ra.end(), {"--map", map, "--save-every", "1"});
  Child console(console_args(22, (dir / "console").string()), dir / "console.log");
  int on_disk = -1;
  {
    Child remote(ra, dir / "remote1.log");
    ASSERT_TRUE(wait_for_text(dir / "console.log", "connected to", 30s)) << read_file(dir / "console.log");
    // The motion makes keyframes; wait until the remote says some are on disk, then kill it
    // without warning.
    const auto until = Clock::now() + 20s;
    while (Clock::now() < until && saved_keyframes(read_file(dir / "remote1.log")) < 3) std::this_thread::sleep_for(50ms);
    on_disk = saved_keyframes(read_file(dir / "remote1.log"));
    ASSERT_GE(on_disk, 3) << read_file(dir / "remote1.log");
    remote.signal(SIGKILL);
    ASSERT_EQ(remote.wait(10s), 128 + SIGKILL);
  }
  ASSERT_TRUE(wait_for_text(dir / "console.log", "link lost", 5s)) << read_file(dir / "console.log");
  Child remote(ra, dir / "remote2.log");
  ASSERT_TRUE(wait_for_text(dir / "remote2.log", "loaded", 30s)) << read_file(dir / "remote2.log");
  const std::string log2 = read_file(dir / "remote2.log");
  const int loaded = std::atoi(log2.c_str() + log2.find(": ", log2.find("loaded")) + 2);
  EXPECT_GE(loaded, on_disk) << "every keyframe reported saved is back\n" << log2;
  ASSERT_TRUE(wait_for_text(dir / "console.log", "link back", 20s)) << read_file(dir / "console.log");
  EXPECT_EQ(console.wait(60s), 0) << read_file(dir / "console.log");
  remote.signal(SIGTERM);
  ASSERT_EQ(remote.wait(30s), 0) << read_file(dir / "remote2.log");
  EXPECT_NE(read_file(dir / "remote2.log").find("link up"), std::string::npos);
  const auto c = nlohmann::json::parse(read_file(dir / "console" / "metrics.json"));
  EXPECT_EQ(c["link"]["state"], "up");
  EXPECT_GT(c["counters"]["operator.frames_received"].get<double>(), pd::test::at_pace(200)) << "frames from both remotes";
  // The restarted remote's model reached the console as a snapshot, its reloaded keyframes in it.
  EXPECT_GE(c["model"]["snapshots"].get<int>(), 2) << "one from each remote";
  EXPECT_GE(c["model"]["keyframes"].get<int>(), loaded);
  EXPECT_EQ(c["model"]["refused"].get<int>(), 0);
}

// `link.losses` counts outages; the messages lost while the link stayed up are their own count,
// `link.lost_messages` (issue 29: "0 losses" while 197 messages were lost).
TEST_F(TwoSites, MessagesLostOnALinkThatStaysUpAreCountedApartFromOutages) {
  auto ra = remote_args(20);
  ra.insert(ra.end(), {"--loss", "0.05"});   // what the remote sends: frames, reports, model updates
  Child remote(ra, dir / "remote.log");
  ASSERT_TRUE(wait_for_text(dir / "remote.log", "listening on", 30s)) << read_file(dir / "remote.log");
  Child console(console_args(5, (dir / "console").string()), dir / "console.log");
  ASSERT_EQ(console.wait(120s), 0) << read_file(dir / "console.log");
  remote.signal(SIGTERM);
  EXPECT_EQ(remote.wait(30s), 0) << read_file(dir / "remote.log");
  const auto c = nlohmann::json::parse(read_file(dir / "console" / "metrics.json"));
  const auto& l = c["link"];
  ASSERT_TRUE(l.contains("lost_messages")) << l.dump();
  EXPECT_GT(l["lost_messages"].get<int>(), 0) << "5% of what the remote sent never arrived";
  EXPECT_EQ(l["lost_messages"], l["gaps"]) << "the same count as the sequence gaps";
  EXPECT_EQ(l["losses"].get<int>(), 0) << "the link never went down: no outage\n" << read_file(dir / "console.log");
}

}  // namespace
