// The keyframe store: durable puts and pose updates, main memory's quota evicting the
// keyframes farthest from the view, bad input and damaged files named, and a writer killed
// with SIGKILL at any moment losing no keyframe it had reported stored.
#include <gtest/gtest.h>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <limits>
#include <thread>

#include <fmt/format.h>

#include "core/store/keyframe_store.h"
#include "tests/support/keyframe_pattern.h"

extern char** environ;

namespace pd::store {
namespace {

namespace fs = std::filesystem;

std::string fresh_dir(const char* name) {
  const auto d = fs::temp_directory_path() / fmt::format("pd_store_{}_{}", name, ::getpid());
  fs::remove_all(d);
  return d.string();
}

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

TEST(KeyframeStore, WhatWasStoredComesBackAfterReopeningPosesUpdatedIncluded) {
  const std::string dir = fresh_dir("roundtrip");
  {
    auto s = KeyframeStore::open({dir});
    ASSERT_TRUE(s) << s.error();
    for (uint32_t id = 1; id <= 4; ++id) ASSERT_TRUE((*s)->put(test::patterned_keyframe(id)));
    geo::Pose refined = test::patterned_keyframe(2).T_world_camera;
    refined.translation().x() += 0.003;
    ASSERT_TRUE((*s)->update_pose(2, refined));
    EXPECT_TRUE((*s)->get(2).value()->T_world_camera.isApprox(refined));
  }
  auto s = KeyframeStore::open({dir});
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ((*s)->ids(), (std::vector<uint32_t>{1, 2, 3, 4}));
  EXPECT_TRUE((*s)->in_memory().empty());   // read back only when needed
  for (uint32_t id = 1; id <= 4; ++id) {
    auto k = (*s)->get(id);
    ASSERT_TRUE(k) << k.error();
    const auto want = test::patterned_keyframe(id);
    EXPECT_TRUE(same_pixels((*k)->rgb, want.rgb)) << id;
    EXPECT_EQ((*k)->capture_ns, want.capture_ns);
    EXPECT_EQ((*k)->camera.fx, want.camera.fx);
    EXPECT_EQ((*k)->camera.k1, want.camera.k1);
    if (id != 2) {
      EXPECT_TRUE((*k)->T_world_camera.isApprox(want.T_world_camera));
    }
  }
  EXPECT_NEAR((*s)->get(2).value()->T_world_camera.translation().x(), 0.023, 1e-12);
  EXPECT_EQ((*s)->counters().loads, 4u);
  fs::remove_all(dir);
}

TEST(KeyframeStore, MainMemoryKeepsTheKeyframesNearestTheView) {
  const std::string dir = fresh_dir("quota");
  const size_t one = 160 * 120 * 3;
  auto s = KeyframeStore::open({dir, 3 * one});
  ASSERT_TRUE(s) << s.error();
  // Keyframes along x; the view sits at the far end, by keyframe 6.
  geo::Pose view = geo::Pose::Identity();
  view.translation() = test::patterned_keyframe(6).T_world_camera.translation();
  (*s)->set_view(view);
  for (uint32_t id = 1; id <= 6; ++id) ASSERT_TRUE((*s)->put(test::patterned_keyframe(id)));
  EXPECT_LE((*s)->memory_bytes(), 3 * one);
  EXPECT_EQ((*s)->in_memory(), (std::vector<uint32_t>{4, 5, 6}));
  EXPECT_EQ((*s)->counters().evictions, 3u);
  // Asking for an evicted one reads it back, and the farthest of the rest makes room.
  auto k1 = (*s)->get(1);
  ASSERT_TRUE(k1) << k1.error();
  EXPECT_TRUE(same_pixels((*k1)->rgb, test::patterned_keyframe(1).rgb));
  EXPECT_EQ((*s)->in_memory(), (std::vector<uint32_t>{1, 5, 6}));
  EXPECT_EQ((*s)->counters().loads, 1u);
  fs::remove_all(dir);
}

TEST(KeyframeStore, BadInputAndDamagedFilesAreNamedAndNothingIsLost) {
  const std::string dir = fresh_dir("bad");
  auto s = KeyframeStore::open({dir});
  ASSERT_TRUE(s) << s.error();
  ASSERT_TRUE((*s)->put(test::patterned_keyframe(1)));
  ASSERT_TRUE((*s)->put(test::patterned_keyframe(2)));
  auto dup = (*s)->put(test::patterned_keyframe(1));
  ASSERT_FALSE(dup);
  EXPECT_NE(dup.error().find("already stored"), std::string::npos) << dup.error();
  auto wrong = test::patterned_keyframe(3);
  wrong.camera.width = 640;
  auto w = (*s)->put(wrong);
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().find("keyframe 3"), std::string::npos) << w.error();
  auto skew = test::patterned_keyframe(4);
  skew.T_world_camera.linear() *= 2.0;
  EXPECT_FALSE((*s)->put(skew));
  EXPECT_FALSE((*s)->update_pose(9, geo::Pose::Identity()));
  // A pose the index could not be read back with is refused, so the store always reopens.
  EXPECT_FALSE((*s)->update_pose(1, skew.T_world_camera));
  auto huge = test::patterned_keyframe(5);
  huge.camera.fx = std::numeric_limits<double>::infinity();
  EXPECT_FALSE((*s)->put(huge));
  EXPECT_EQ((*s)->ids(), (std::vector<uint32_t>{1, 2}));
  s->reset();

  // A damaged keyframe file: reading it fails naming the file; the other is fine.
  std::string kf2;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".pdkf" && e.path().string().find("00000002") != std::string::npos) kf2 = e.path().string();
  ASSERT_FALSE(kf2.empty());
  {
    std::fstream f(kf2, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x55');
  }
  s = KeyframeStore::open({dir});
  ASSERT_TRUE(s) << s.error();
  auto bad = (*s)->get(2);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find(kf2), std::string::npos) << bad.error();
  EXPECT_NE(bad.error().find("CRC"), std::string::npos) << bad.error();
  EXPECT_TRUE((*s)->get(1));
  EXPECT_TRUE(fs::exists(kf2));   // kept: never deleted
  s->reset();

  // A damaged index: opening fails naming it and changes nothing.
  const std::string index = (fs::path(dir) / "index.pdki").string();
  const auto size = fs::file_size(index);
  fs::resize_file(index, size - 3);
  auto broken = KeyframeStore::open({dir});
  ASSERT_FALSE(broken);
  EXPECT_NE(broken.error().find(index), std::string::npos) << broken.error();
  EXPECT_EQ(fs::file_size(index), size - 3);
  // Moved aside, the index is rebuilt from the intact keyframe files; the damaged one is
  // set aside as .bad.
  fs::rename(index, index + ".old");
  s = KeyframeStore::open({dir});
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ((*s)->ids(), (std::vector<uint32_t>{1}));
  EXPECT_EQ((*s)->counters().adopted, 1u);
  EXPECT_EQ((*s)->counters().unreadable, 1u);
  EXPECT_TRUE(fs::exists(kf2 + ".bad"));
  fs::remove_all(dir);
}

TEST(KeyframeStore, AWriterKilledAtAnyMomentLosesNoKeyframeItReportedStored) {
  const std::string dir = fresh_dir("kill");
  const std::string writer = (fs::path(::testing::internal::GetArgvs()[0]).parent_path() / "keyframe_store_writer").string();
  ASSERT_TRUE(fs::exists(writer)) << writer;
  std::set<uint32_t> reported;
  uint32_t next = 1;
  for (int round = 0; round < 4; ++round) {
    int out[2];
    ASSERT_EQ(::pipe(out), 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, out[0]);
    const std::string first = std::to_string(next), count = "100000";
    char* args[] = {const_cast<char*>(writer.c_str()), const_cast<char*>(dir.c_str()), const_cast<char*>(first.c_str()),
                    const_cast<char*>(count.c_str()), nullptr};
    pid_t pid = 0;
    ASSERT_EQ(posix_spawn(&pid, writer.c_str(), &actions, nullptr, args, environ), 0);
    posix_spawn_file_actions_destroy(&actions);
    ::close(out[1]);
    // Read what it reports for a while (a different while each round), then kill it mid-write.
    FILE* f = ::fdopen(out[0], "r");
    const int wanted = 5 + 7 * round;
    char line[64];
    int got = 0;
    while (got < wanted && std::fgets(line, sizeof line, f)) {
      unsigned id = 0;
      if (std::sscanf(line, "stored %u", &id) == 1) reported.insert(id), ++got, next = id + 1;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(300 * round));
    ::kill(pid, SIGKILL);
    // Whatever it printed before dying was also reported.
    while (std::fgets(line, sizeof line, f)) {
      unsigned id = 0;
      if (std::sscanf(line, "stored %u", &id) == 1) reported.insert(id), next = id + 1;
    }
    std::fclose(f);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "round " << round << ": the writer ended before the kill";
    next += 1;   // the id it was writing may or may not have made it: never reuse it
    auto s = KeyframeStore::open({dir});
    ASSERT_TRUE(s) << "round " << round << ": " << s.error();
    for (uint32_t id : reported) {
      auto k = (*s)->get(id);
      ASSERT_TRUE(k) << "round " << round << ": keyframe " << id << ": " << k.error();
      const auto want = test::patterned_keyframe(id);
      EXPECT_TRUE(same_pixels((*k)->rgb, want.rgb)) << id;
      EXPECT_TRUE((*k)->T_world_camera.isApprox(want.T_world_camera)) << id;
    }
    for (const auto& e : fs::directory_iterator(dir)) EXPECT_NE(e.path().extension(), ".tmp") << e.path();
  }
  EXPECT_GE(reported.size(), 5u + 12u + 19u + 26u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace pd::store
