// pd-remote's parts driven without a process: the options and their checks, the set-up's
// failures, and a short run of the mock rig with its map kept (no console: the arm held).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "console/remote/remote_program.h"
#include "core/link/curve_keys.h"
#include "core/recon/map_file.h"

namespace pd::console {
namespace {

namespace fs = std::filesystem;

std::expected<RemoteOptions, RemoteFailure> parse(std::vector<std::string> args) {
  args.insert(args.begin(), "pd-remote");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return parse_remote_options(static_cast<int>(argv.size()), argv.data());
}

class RemoteProgramTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("pd_remote_program_" + std::to_string(::getpid()) + "_" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (const char* name : {"remote", "console"}) {
      auto k = link::generate_keypair();
      ASSERT_TRUE(k) << k.error();
      ASSERT_TRUE(link::write_keypair((dir / name).string(), *k, true));
    }
  }
  void TearDown() override { fs::remove_all(dir); }
  std::vector<std::string> base() const {
    return {"--key", (dir / "remote.key").string(), "--allow", (dir / "console.pub").string(), "--listen",
            "tcp://127.0.0.1:*", "--status-every", "0"};
  }
  fs::path dir;
};

TEST_F(RemoteProgramTest, OptionsRefuseWhatTheyCannotRunNamingTheFlag) {
  auto bad = parse({"--no-such-flag"});
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().exit_code, 2);
  EXPECT_NE(bad.error().message.find("--no-such-flag"), std::string::npos) << bad.error().message;
  auto half = parse({"--can", "can0"});
  ASSERT_FALSE(half);
  EXPECT_EQ(half.error().exit_code, 2);
  EXPECT_EQ(half.error().message, "--camera: the real rig needs both --can and --camera");
  auto kf = parse({"--keyframes", (dir / "kf").string()});
  ASSERT_FALSE(kf);
  EXPECT_NE(kf.error().message.find("--keyframes: needs --map"), std::string::npos) << kf.error().message;
  auto folder = parse({"--map", dir.string()});
  ASSERT_FALSE(folder);
  EXPECT_NE(folder.error().message.find("--map: " + dir.string() + ": is a folder"), std::string::npos)
      << folder.error().message;
  auto help = parse({"--help", "--can", "can0"});   // --help alone matters
  ASSERT_TRUE(help);
  EXPECT_TRUE(help->help);
  EXPECT_NE(remote_usage().find("--keyframes"), std::string::npos);
  auto good = parse({"--map", (dir / "m.map").string(), "--keyframe-memory", "8", "--size", "320x240"});
  ASSERT_TRUE(good) << good.error().message;
  EXPECT_EQ(good->map.keyframe_memory_bytes, 8u << 20);
  EXPECT_EQ(good->real.width, 320);
  EXPECT_FALSE(good->real_rig());
}

TEST_F(RemoteProgramTest, SetUpFailuresSayWhatFailedWithTheirExitStatus) {
  std::atomic<bool> stop{false};
  auto o = parse(base());
  ASSERT_TRUE(o) << o.error().message;
  o->link.key_file = (dir / "missing.key").string();
  auto no_key = RemoteProgram::set_up(*o, stop);
  ASSERT_FALSE(no_key);
  EXPECT_EQ(no_key.error().exit_code, 2);
  EXPECT_NE(no_key.error().message.find("missing.key"), std::string::npos) << no_key.error().message;

  // A store that belongs to no map: refused before anything moves.
  auto m = parse([&] {
    auto a = base();
    a.insert(a.end(), {"--map", (dir / "new.map").string()});
    return a;
  }());
  ASSERT_TRUE(m) << m.error().message;
  fs::create_directories(dir / "new.map.keyframes");
  {
    auto s = store::KeyframeStore::open({(dir / "new.map.keyframes").string()});
    ASSERT_TRUE(s);
    store::StoredKeyframe k;
    k.id = 1;
    k.camera = geo::CameraIntrinsics::elbow_camera(64, 48);
    k.rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(1, 2, 3));
    ASSERT_TRUE((*s)->put(k));
  }
  auto other = RemoteProgram::set_up(*m, stop);
  ASSERT_FALSE(other);
  EXPECT_EQ(other.error().exit_code, 1);
  EXPECT_NE(other.error().message.find("belong to another map"), std::string::npos) << other.error().message;
}

TEST_F(RemoteProgramTest, AShortRunWithNoConsoleHoldsTheArmAndKeepsItsMap) {
  std::atomic<bool> stop{false};
  auto a = base();
  a.insert(a.end(), {"--duration", "1.5", "--size", "320x240", "--map", (dir / "r.map").string()});
  auto o = parse(a);
  ASSERT_TRUE(o) << o.error().message;
  auto p = RemoteProgram::set_up(*o, stop);
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_TRUE((*p)->endpoint().starts_with("tcp://127.0.0.1:")) << (*p)->endpoint();
  EXPECT_TRUE(fs::exists(dir / "r.map")) << "a new map's file comes before its first keyframe";
  ASSERT_TRUE((*p)->start());
  (*p)->run();
  EXPECT_TRUE(stop) << "the run ends by setting stop";
  auto report = (*p)->shut_down();
  ASSERT_TRUE(report) << report.error().message;
  EXPECT_EQ(report->commands, 0u) << "no console: nothing commanded";
  EXPECT_TRUE(report->thread_error.empty());
  EXPECT_FALSE(report->arm_faulted);
  // The map reads back as the next start reads it.
  auto s = store::KeyframeStore::open({(dir / "r.map.keyframes").string()});
  ASSERT_TRUE(s) << s.error();
  recon::KeyframeImages images;
  images.fetch = [&](recon::KeyframeId id) -> std::expected<cv::Mat, std::string> {
    auto k = (*s)->get(id);
    if (!k) return std::unexpected(k.error());
    return (*k)->rgb;
  };
  auto map = recon::read_map((dir / "r.map").string(), &images);
  ASSERT_TRUE(map) << map.error();
  EXPECT_EQ(map->keyframes().size(), (*s)->ids().size());
}

TEST_F(RemoteProgramTest, AStopFromOutsideEndsTheRunAndTheProgramStillShutsDownInOrder) {
  std::atomic<bool> stop{false};
  auto o = parse(base());
  ASSERT_TRUE(o) << o.error().message;
  auto p = RemoteProgram::set_up(*o, stop);
  ASSERT_TRUE(p) << p.error().message;
  ASSERT_TRUE((*p)->start());
  stop = true;   // as SIGTERM does
  (*p)->run();   // returns at once
  auto report = (*p)->shut_down();
  ASSERT_TRUE(report) << report.error().message;
  // And a program dropped without shut_down (a failure's way out) joins its threads.
  std::atomic<bool> stop2{false};
  auto q = RemoteProgram::set_up(*o, stop2);
  ASSERT_TRUE(q) << q.error().message;
  ASSERT_TRUE((*q)->start());
  q->reset();
}

}  // namespace
}  // namespace pd::console
