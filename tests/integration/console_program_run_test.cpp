// pd-console's set-up, run, shutdown and report, driven without a process: the remote end of
// the link is a ZmqLink the test opens itself (no pd-remote; no hardware: the master is the
// mock Phantom, the views render on EGL), and the parts run in turn as pd-console's main runs
// them, for a second or two.
#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "console/operator/console_program.h"
#include "core/link/curve_keys.h"
#include "core/link/zmq_link.h"

namespace pd::console {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

nlohmann::json read_json(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream text;
  text << f.rdbuf();
  return nlohmann::json::parse(text.str());
}

class ConsoleProgramRun : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / fmt::format("pd-console-program-{}-{}", ::getpid(),
                                                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    remote_keys = *link::generate_keypair();
    console_keys = *link::generate_keypair();
    ASSERT_TRUE(link::write_keypair((dir / "remote").string(), remote_keys, true));
    ASSERT_TRUE(link::write_keypair((dir / "console").string(), console_keys, true));
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir);
  }
  // The remote's end of the link, as pd-remote opens it (on a port the system picks).
  std::unique_ptr<link::ZmqLink> remote_end() {
    link::NetworkConfig c;
    c.endpoint = "tcp://127.0.0.1:*";
    c.keys = remote_keys;
    c.allowed_operators = {console_keys.public_key};
    c.program = "the test's remote end";
    auto l = link::ZmqLink::open(link::LinkRole::Remote, c, clock);
    EXPECT_TRUE(l) << l.error();
    return l ? std::move(*l) : nullptr;
  }
  std::expected<ConsoleOptions, ConsoleFailure> options(const std::string& endpoint, std::vector<std::string> extra) {
    std::vector<std::string> args = {"pd-console", "--key", (dir / "console.key").string(), "--server-key",
                                     (dir / "remote.pub").string(), "--connect", endpoint, "--out",
                                     (dir / "out").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    return parse_console_options(int(args.size()), argv.data());
  }
  // Every part in turn, as main runs them; the first failure.
  std::expected<void, ConsoleFailure> run_all(ConsoleProgram& p) {
    for (auto part : {&ConsoleProgram::connect, &ConsoleProgram::run, &ConsoleProgram::shut_down,
                      &ConsoleProgram::report})
      if (auto r = (p.*part)(); !r) return r;
    return {};
  }

  fs::path dir;
  SteadyClock clock;
  link::CurveKeyPair remote_keys, console_keys;
  std::atomic<bool> stop{false};
};

TEST_F(ConsoleProgramRun, TheSetUpRefusesAKeyItCannotReadAndAnOutputFolderItCannotMake) {
  auto o = options("tcp://127.0.0.1:5570", {});
  ASSERT_TRUE(o) << o.error().message;
  o->link.key_file = (dir / "nonexistent.key").string();
  auto p = ConsoleProgram::set_up(*o, stop);
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().exit_code, 2);
  EXPECT_TRUE(p.error().message.starts_with("--key")) << p.error().message;
  EXPECT_NE(p.error().message.find("nonexistent.key"), std::string::npos) << p.error().message;

  std::ofstream(dir / "a-file") << "not a folder\n";
  o = options("tcp://127.0.0.1:5570", {"--out", (dir / "a-file" / "out").string()});
  ASSERT_TRUE(o) << o.error().message;
  p = ConsoleProgram::set_up(*o, stop);
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().exit_code, 2);
  EXPECT_TRUE(p.error().message.starts_with("--out: " + (dir / "a-file" / "out").string() + ": cannot create"))
      << p.error().message;
}

TEST_F(ConsoleProgramRun, ConnectGivesUpWhenNoRemoteAnswers) {
  std::string endpoint;
  {
    auto gone = remote_end();   // a port that was free a moment ago, and is again
    ASSERT_TRUE(gone);
    endpoint = gone->endpoint();
  }
  auto o = options(endpoint, {"--connect-timeout", "0.3"});
  ASSERT_TRUE(o) << o.error().message;
  auto p = ConsoleProgram::set_up(*o, stop);
  ASSERT_TRUE(p) << p.error().message;
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = (*p)->connect();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().exit_code, 1);
  EXPECT_TRUE(r.error().message.starts_with(fmt::format("no remote answered at {} within 0.3 s", endpoint)))
      << r.error().message;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 5s);
}

TEST_F(ConsoleProgramRun, AHeadlessRunAgainstTheRemoteEndReportsItsFiguresInMetricsJson) {
  auto remote = remote_end();
  ASSERT_TRUE(remote);
  auto o = options(remote->endpoint(), {"--duration", "1", "--display-hz", "10"});
  ASSERT_TRUE(o) << o.error().message;
  auto p = ConsoleProgram::set_up(*o, stop);
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_TRUE(fs::is_directory(dir / "out" / "frames"));
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = run_all(**p);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 1s) << "--duration 1";
  EXPECT_TRUE(remote->peer_present());
  const auto m = read_json(dir / "out" / "metrics.json");
  // The contract: pd-sim's keys, and pd-console's own.
  for (const char* key : {"duration_s", "delay_s", "frames", "modes", "counters", "link", "model"})
    EXPECT_TRUE(m.contains(key)) << key << ": " << m.dump();
  EXPECT_FALSE(m.contains("display")) << "headless";
  EXPECT_EQ(m["frames"], 0) << "the remote end sent no video";
  for (const char* mode : {"delayed", "plane", "structure", "model", "shown"}) EXPECT_TRUE(m["modes"].contains(mode));
  EXPECT_EQ(m["link"]["state"], "up");
  for (const char* key : {"rtt_ms", "offset_ms", "losses", "lost_messages", "views_while_lost", "frame_age_ms_p50",
                          "down_mbit_s", "up_mbit_s", "disconnects"})
    EXPECT_TRUE(m["link"].contains(key)) << key;
  EXPECT_EQ(m["link"]["losses"], 0);
  for (const char* key :
       {"version", "points", "keyframes", "facets", "updates", "snapshots", "refused", "resyncs_asked"})
    EXPECT_TRUE(m["model"].contains(key)) << key;
  EXPECT_GT(m["counters"]["master.reports"].get<double>(), 500) << "the mock master ran its thread for a second";
  EXPECT_TRUE(m["counters"].contains("console.unwritten_log_lines"));
}

TEST_F(ConsoleProgramRun, StopEndsTheRunInOrderAndTheReportIsStillWritten) {
  auto remote = remote_end();
  ASSERT_TRUE(remote);
  auto o = options(remote->endpoint(), {"--duration", "60"});
  ASSERT_TRUE(o) << o.error().message;
  auto p = ConsoleProgram::set_up(*o, stop);
  ASSERT_TRUE(p) << p.error().message;
  ASSERT_TRUE((*p)->connect());
  std::thread signal([&] {
    std::this_thread::sleep_for(700ms);
    stop = true;   // as SIGINT does in pd-console
  });
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = (*p)->run();
  signal.join();
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 20s) << "the run did not stop";
  ASSERT_TRUE((*p)->shut_down());
  ASSERT_TRUE((*p)->report());
  const auto m = read_json(dir / "out" / "metrics.json");
  EXPECT_EQ(m["link"]["state"], "up");
  EXPECT_GT(m["counters"]["master.reports"].get<double>(), 0);
}

// The console on a plain EGL surface (no desktop), in a window larger than the view: the HUD
// beside the view, as its screenshot's JSON records it; at the view's size, over it.
TEST_F(ConsoleProgramRun, TheOffscreenConsolePutsTheHudBesideTheViewWhenItHasRoom) {
  auto remote = remote_end();
  ASSERT_TRUE(remote);
  for (const auto& [size, placement] : {std::pair{"1280x960", "beside"}, {"640x480", "over"}}) {
    SCOPED_TRACE(size);
    auto o = options(remote->endpoint(), {"--window", "--offscreen", "--window-size", size, "--duration", "1.5",
                                          "--window-hz", "20", "--display-hz", "10", "--screenshot-every", "0.5"});
    ASSERT_TRUE(o) << o.error().message;
    stop = false;
    auto p = ConsoleProgram::set_up(*o, stop);
    ASSERT_TRUE(p) << p.error().message;
    const auto r = run_all(**p);
    ASSERT_TRUE(r) << r.error().message;
    const auto m = read_json(dir / "out" / "metrics.json");
    ASSERT_TRUE(m.contains("display"));
    EXPECT_TRUE(m["display"]["window"].get<bool>());
    ASSERT_GE(m["display"]["screenshots"].get<int>(), 1);
    const auto j = read_json(dir / "out" / "screenshot_1.json");
    EXPECT_EQ(j["hud_placement"], placement);
    const auto& v = j["view_rect"];
    const display::Rect view{v[0].get<float>(), v[1].get<float>(), v[2].get<float>(), v[3].get<float>()};
    EXPECT_FLOAT_EQ(view.w, 640) << "the view at its native size";
    bool any = false;
    for (const auto& h : j["hud_rects"]) {
      const display::Rect r{h[0].get<float>(), h[1].get<float>(), h[2].get<float>(), h[3].get<float>()};
      if (r.empty()) continue;
      any = true;
      if (std::string(placement) == "beside") {
        EXPECT_FALSE(r.intersects(view)) << h.dump();
      }
    }
    EXPECT_TRUE(any) << j.dump();
  }
}

}  // namespace
}  // namespace pd::console
