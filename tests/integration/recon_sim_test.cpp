// The reconstruction on the mock camera's frames along the standard motion, with the noisy
// kinematics the arm would give: it must beat the kinematics, map the bench to within a
// centimetre, never lose track, and find itself again after the lens is covered.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <set>

#include <opencv2/imgproc.hpp>

#include "console/sim/recon_evaluation.h"
#include "core/recon/reconstruction.h"
#include "tests/support/standard_motion_camera.h"

namespace pd::sim {
namespace {

struct Trajectory {
  std::vector<geo::Vec3> truth, estimated, kinematic;
  std::vector<recon::TrackResult> results;
  std::vector<double> ms;
};

class ReconOnTheBench : public ::testing::Test {
 protected:
  void SetUp() override {
    auto c = test::StandardMotionCamera::create();
    ASSERT_TRUE(c) << c.error();
    bench_ = std::move(*c);
  }

  // Frames at 30 Hz over [0, seconds) of the standard motion; frames in [dark_from, dark_to)
  // are black (the lens covered); from dark_from on, the kinematics are off by `slip`.
  Trajectory run(recon::Reconstruction& recon, double seconds, int dark_from = -1, int dark_to = -1,
                 const geo::Vec3& slip = geo::Vec3::Zero()) {
    Trajectory out;
    cv::Mat rgb;
    const auto& camera = bench_->camera();
    for (int k = 0; k < static_cast<int>(seconds * 30); ++k) {
      auto shot = bench_->shot(k);
      if (k >= dark_from && k < dark_to)
        rgb = cv::Mat(camera.height, camera.width, CV_8UC3, cv::Scalar::all(0));
      else
        EXPECT_TRUE(bench_->render(k, shot.truth, rgb));
      if (dark_from >= 0 && k >= dark_from) shot.prior.translation() += slip;
      const auto t0 = std::chrono::steady_clock::now();
      auto r = recon.process(rgb, shot.time, shot.prior);
      out.ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      out.truth.push_back(shot.truth.translation());
      out.estimated.push_back(r.T_world_camera.translation());
      out.kinematic.push_back(shot.prior.translation());
      out.results.push_back(std::move(r));
    }
    recon.wait_idle();
    return out;
  }

  recon::ReconConfig config() const {
    recon::ReconConfig c;
    c.tracker.camera = bench_->camera();
    c.mapping_thread = false;   // deterministic: the mapping runs inside process()
    return c;
  }

  const mocks::SyntheticScene& scene() const { return bench_->scene(); }
  std::unique_ptr<test::StandardMotionCamera> bench_;
};

TEST_F(ReconOnTheBench, BeatsTheKinematicsAndMapsTheBenchWithoutLosingTrack) {
  recon::Reconstruction recon(config());
  const Trajectory r = run(recon, 20.0);
  const double ate = trajectory_error_m(r.estimated, r.truth);
  const double ate_kin = trajectory_error_m(r.kinematic, r.truth);
  const auto snap = recon.snapshot();
  const double point_err = median(point_errors_m(*snap, scene()));
  const auto c = recon.counters();
  std::printf("ate %.2f mm (kinematics %.2f mm), point error median %.2f mm, %zu points, %zu keyframes, "
              "lost %llu, bootstrapping %llu, frame %.1f ms p50 %.1f ms p99\n",
              ate * 1e3, ate_kin * 1e3, point_err * 1e3, snap->points.size(), snap->keyframes.size(),
              static_cast<unsigned long long>(c.lost), static_cast<unsigned long long>(c.bootstrapping),
              percentile(r.ms, 0.5), percentile(r.ms, 0.99));
  EXPECT_LT(ate, ate_kin);
  EXPECT_LT(ate, 0.005);
  EXPECT_LT(point_err, 0.01);
  EXPECT_EQ(c.lost, 0u);
  EXPECT_GT(snap->keyframes.size(), 5u);
  EXPECT_GT(snap->points.size(), 300u);
  // What the carving and the link follow: every point in the snapshot was announced.
  auto events = recon.events_since(0);
  ASSERT_TRUE(events);
  std::set<recon::PointId> alive;
  for (const auto& e : *events) {
    if (e.kind == recon::MapEventKind::PointAdded) {
      EXPECT_GE(e.observers.size(), 2u);
      alive.insert(e.id);
    }
    if (e.kind == recon::MapEventKind::PointRemoved) alive.erase(e.id);
  }
  std::set<recon::PointId> in_snapshot;
  for (const auto& p : snap->points) in_snapshot.insert(p.id);
  EXPECT_EQ(alive, in_snapshot);
  EXPECT_EQ(events->back().sequence, snap->version);
}

// As on the rig: mapping on its own thread while tracking runs. Then the map is saved, loaded
// into a fresh reconstruction, and tracking goes on against it without bootstrapping again.
TEST_F(ReconOnTheBench, WithAMappingThreadAndAMapSavedAndLoaded) {
  recon::ReconConfig c = config();
  c.mapping_thread = true;
  const std::string path = (std::filesystem::temp_directory_path() / "pd_recon_sim.map").string();
  size_t keyframes = 0;
  {
    recon::Reconstruction recon(c);
    const Trajectory r = run(recon, 10.0);
    const auto counters = recon.counters();
    EXPECT_EQ(counters.lost, 0u);
    EXPECT_EQ(counters.mapping_errors, 0u) << counters.last_mapping_error;
    EXPECT_GE(counters.global_adjustments, 1u);
    EXPECT_LT(trajectory_error_m(r.estimated, r.truth), trajectory_error_m(r.kinematic, r.truth));
    const auto snap = recon.snapshot();
    keyframes = snap->keyframes.size();
    EXPECT_GT(keyframes, 5u);
    // No twins: a keyframe still being mapped counts as taken for the novelty test.
    for (size_t i = 0; i < snap->keyframes.size(); ++i)
      for (size_t j = i + 1; j < snap->keyframes.size(); ++j) {
        const auto& a = snap->keyframes[i].T_world_camera;
        const auto& b = snap->keyframes[j].T_world_camera;
        EXPECT_FALSE((a.translation() - b.translation()).norm() < 0.005 && geo::rotation_angle(a.linear(), b.linear()) < 0.01)
            << "keyframes " << snap->keyframes[i].id() << " and " << snap->keyframes[j].id();
      }
    ASSERT_TRUE(recon.save(path));
  }
  recon::Reconstruction again(c);
  ASSERT_TRUE(again.load(path));
  EXPECT_EQ(again.snapshot()->keyframes.size(), keyframes);
  const Trajectory r = run(again, 3.0);   // the start of the motion again, over the loaded map
  EXPECT_EQ(again.counters().bootstrapping, 0u);
  for (size_t k = 0; k < r.results.size(); ++k) EXPECT_TRUE(r.results[k].tracked) << "frame " << k;
  std::filesystem::remove(path);
}

// The lens covered for 10 frames in the middle of a move: tracking is lost (the kinematics
// carry the pose), and found again within 5 frames of the light coming back.
TEST_F(ReconOnTheBench, RelocalisesWithinFiveFramesOfABlackout) {
  recon::Reconstruction recon(config());
  const int dark_from = 200, dark_to = 210;
  const Trajectory r = run(recon, 9.0, dark_from, dark_to);
  for (int k = 150; k < dark_from; ++k) ASSERT_TRUE(r.results[static_cast<size_t>(k)].tracked) << "frame " << k;
  for (int k = dark_from; k < dark_to; ++k) {
    EXPECT_EQ(r.results[static_cast<size_t>(k)].state, recon::TrackingState::Lost) << "frame " << k;
    EXPECT_LT((r.estimated[static_cast<size_t>(k)] - r.truth[static_cast<size_t>(k)]).norm(), 0.02) << "frame " << k;
  }
  int back = -1;
  for (int k = dark_to; k < dark_to + 5 && back < 0; ++k)
    if (r.results[static_cast<size_t>(k)].tracked) back = k;
  ASSERT_GE(back, 0) << "not relocalised within 5 frames";
  EXPECT_TRUE(r.results[static_cast<size_t>(back)].relocalised);
  for (size_t k = static_cast<size_t>(back); k < r.results.size(); ++k) EXPECT_TRUE(r.results[k].tracked) << "frame " << k;
  EXPECT_GE(recon.counters().relocalisations, 1u);
  std::printf("relocalised at frame %d, %d after the blackout\n", back, back - dark_to + 1);
}

// The same, with the arm's kinematics 8 cm off from the blackout on (the camera mount
// knocked while the lens was covered): the map's points no longer project near their
// features, and tracking finds itself by matching the nearest keyframe's features instead.
TEST_F(ReconOnTheBench, RelocalisesByKeyframeWhenTheKinematicsSlipped) {
  recon::Reconstruction recon(config());
  const int dark_from = 200, dark_to = 210;
  const Trajectory r = run(recon, 8.0, dark_from, dark_to, geo::Vec3(0.08, -0.03, 0.0));
  int back = -1;
  for (int k = dark_to; k < dark_to + 5 && back < 0; ++k)
    if (r.results[static_cast<size_t>(k)].tracked) back = k;
  ASSERT_GE(back, 0) << "not relocalised within 5 frames";
  EXPECT_TRUE(r.results[static_cast<size_t>(back)].by_keyframe);
  for (size_t k = static_cast<size_t>(back); k < r.results.size(); ++k) {
    ASSERT_TRUE(r.results[k].tracked) << "frame " << k;
    EXPECT_LT((r.estimated[k] - r.truth[k]).norm(), 0.01) << "frame " << k;
  }
  std::printf("relocalised at frame %d, %d after the blackout\n", back, back - dark_to + 1);
}

}  // namespace
}  // namespace pd::sim
