// The map follower: the reconstruction's event stream applied to a carver. Checked against a
// carver fed the same points and rays directly, on the shared carving workload (real
// geometry), with the events the follower must skip, refuse or count.
#include <gtest/gtest.h>

#include <algorithm>

#include "core/carve/map_follower.h"
#include "tests/support/carving_workload.h"

namespace pd::carve {
namespace {

using recon::MapEvent;
using K = recon::MapEventKind;

// The map's events for keyframes [0, n): each new point with the keyframe that made it as its
// one observer, then the keyframe with the points it re-observes.
struct Stream {
  std::vector<MapEvent> events;
  uint64_t sequence = 0;
  MapEvent& push(K kind, uint32_t id, const Eigen::Vector3d& position) {
    MapEvent e;
    e.sequence = ++sequence, e.kind = kind, e.id = id, e.position = position;
    events.push_back(e);
    return events.back();
  }
};

// The points a keyframe sees again.
std::vector<uint32_t> reobserved(const test::CarvingEvent& kf) {
  std::vector<uint32_t> out;
  for (uint32_t id : kf.rays)
    if (std::find(kf.new_points.begin(), kf.new_points.end(), id) == kf.new_points.end()) out.push_back(id);
  return out;
}

Stream keyframes(const test::CarvingWorkload& w, size_t n) {
  Stream s;
  for (size_t k = 0; k < n; ++k) {
    const auto& kf = w.events[k];
    for (uint32_t id : kf.new_points) s.push(K::PointAdded, id, w.points[id]).observers = {kf.camera};
    s.push(K::KeyframeAdded, static_cast<uint32_t>(k), kf.camera).points = reobserved(kf);
  }
  return s;
}

// The same keyframes straight into a carver: a keyframe's points as one batch, their rays, the
// re-observations as one batch.
Carver direct(const test::CarvingWorkload& w, size_t n) {
  Carver c(test::carving_volume());
  for (size_t k = 0; k < n; ++k) {
    const auto& kf = w.events[k];
    EXPECT_TRUE(c.add_points(w.batch(kf)).empty());
    for (uint32_t id : kf.new_points) EXPECT_TRUE(c.add_ray(id, kf.camera));
    EXPECT_TRUE(c.add_rays(kf.camera, reobserved(kf)).empty());
  }
  return c;
}

class MapFollowerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { w = new test::CarvingWorkload(test::make_carving_workload(1, 8)); }
  static void TearDownTestSuite() { delete w; }
  static test::CarvingWorkload* w;
};
test::CarvingWorkload* MapFollowerTest::w = nullptr;

TEST_F(MapFollowerTest, CarvesWhatACarverFedTheSamePointsAndRaysCarves) {
  const Stream s = keyframes(*w, 8);
  MapFollower f(test::carving_volume());
  f.apply(s.events);
  const Carver ref = direct(*w, 8);
  EXPECT_EQ(f.carver().counters().points, ref.counters().points);
  EXPECT_EQ(f.carver().counters().rays, ref.counters().rays);
  EXPECT_GT(ref.counters().carved_cells, 100u);
  EXPECT_EQ(f.carver().carved_cells(), ref.carved_cells());
  EXPECT_EQ(f.carver().mesh().triangles.size(), ref.mesh().triangles.size());
  EXPECT_EQ(f.counters().events, s.events.size());
  EXPECT_EQ(f.counters().refused, 0u);
  EXPECT_EQ(f.last_sequence(), s.sequence);

  // Events it has seen are skipped: the same batch again changes nothing.
  const uint64_t version = f.carver().version();
  f.apply(s.events);
  EXPECT_EQ(f.carver().version(), version);
  EXPECT_EQ(f.counters().events, s.events.size());
}

TEST_F(MapFollowerTest, AppliesMovesAboveTheThresholdRemovalsAndNewObservations) {
  Stream s = keyframes(*w, 6);
  const auto& kf = w->events[0];
  const uint32_t moved = kf.new_points[0], nudged = kf.new_points[1], removed = kf.new_points[2], seen = kf.new_points[3];
  const Eigen::Vector3d to = w->points[moved] + Eigen::Vector3d(0.0, 0.0, 0.02);
  s.push(K::PointMoved, moved, to);
  s.push(K::PointMoved, nudged, w->points[nudged] + Eigen::Vector3d(0.001, 0.0, 0.0));   // under 5 mm
  s.push(K::PointRemoved, removed, Eigen::Vector3d::Zero());
  s.push(K::ObservationAdded, seen, w->events[5].camera);
  s.push(K::PoseRefined, 0, kf.camera + Eigen::Vector3d(0.01, 0.0, 0.0));   // no ray changes
  MapFollower f(test::carving_volume());
  f.apply(s.events);

  Carver ref = direct(*w, 6);
  ASSERT_TRUE(ref.move_point(moved, to));
  ASSERT_TRUE(ref.remove_point(removed));
  ASSERT_TRUE(ref.add_ray(seen, w->events[5].camera));
  EXPECT_EQ(f.carver().carved_cells(), ref.carved_cells());
  EXPECT_EQ(f.carver().counters().points, ref.counters().points);
  EXPECT_EQ(f.carver().counters().rays, ref.counters().rays);
  EXPECT_EQ(f.counters().moves_applied, 1u);
  EXPECT_EQ(f.counters().moves_below_threshold, 1u);
  EXPECT_EQ(f.counters().refused, 0u);

  // The nudges add up: once the point is 5 mm from where the carver has it, it moves.
  Stream more;
  more.sequence = s.sequence;
  more.push(K::PointMoved, nudged, w->points[nudged] + Eigen::Vector3d(0.003, 0.0, 0.0));
  more.push(K::PointMoved, nudged, w->points[nudged] + Eigen::Vector3d(0.006, 0.0, 0.0));
  f.apply(more.events);
  EXPECT_EQ(f.counters().moves_below_threshold, 2u);
  EXPECT_EQ(f.counters().moves_applied, 2u);
  ASSERT_TRUE(ref.move_point(nudged, w->points[nudged] + Eigen::Vector3d(0.006, 0.0, 0.0)));
  EXPECT_EQ(f.carver().carved_cells(), ref.carved_cells());
}

TEST_F(MapFollowerTest, RefusedPointsAreCountedAndTheirLaterEventsIgnored) {
  Stream s = keyframes(*w, 2);
  const Eigen::Vector3d far(5.0, 0.0, 0.0);   // outside the working volume
  const uint32_t stray = 900000;
  s.push(K::PointAdded, stray, far).observers = {w->events[0].camera};
  s.push(K::ObservationAdded, stray, w->events[1].camera);
  s.push(K::PointMoved, stray, far + Eigen::Vector3d(0.0, 0.1, 0.0));
  s.push(K::KeyframeAdded, 2, w->events[1].camera).points = {stray, w->events[0].new_points[0]};
  s.push(K::PointRemoved, stray, Eigen::Vector3d::Zero());
  // A held point moved out of the volume stays where it was.
  const uint32_t held = w->events[0].new_points[5];
  s.push(K::PointMoved, held, far);
  MapFollower f(test::carving_volume());
  f.apply(s.events);

  Carver ref = direct(*w, 2);
  ASSERT_TRUE(ref.add_rays(w->events[1].camera, {w->events[0].new_points[0]}).empty());
  EXPECT_EQ(f.counters().refused, 2u);   // the stray point, then the move out of the volume
  EXPECT_EQ(f.counters().moves_applied, 0u);
  EXPECT_EQ(f.carver().counters().points, ref.counters().points);
  EXPECT_EQ(f.carver().counters().rays, ref.counters().rays);
  EXPECT_EQ(f.carver().carved_cells(), ref.carved_cells());
}

TEST_F(MapFollowerTest, AMapResetStartsTheCarvingAfresh) {
  Stream s = keyframes(*w, 3);
  s.push(K::MapReset, 0, Eigen::Vector3d::Zero());
  const auto& kf = w->events[3];
  for (uint32_t id : kf.new_points) s.push(K::PointAdded, id, w->points[id]).observers = {kf.camera};
  MapFollower f(test::carving_volume());
  f.apply(s.events);

  Carver ref(test::carving_volume());
  ASSERT_TRUE(ref.add_points(w->batch(kf)).empty());
  for (uint32_t id : kf.new_points) ASSERT_TRUE(ref.add_ray(id, kf.camera));
  EXPECT_EQ(f.carver().counters().points, kf.new_points.size());
  EXPECT_EQ(f.carver().counters().rays, kf.new_points.size());
  EXPECT_EQ(f.carver().carved_cells(), ref.carved_cells());
  // A point from before the reset is gone with it: moving it does nothing.
  Stream more;
  more.sequence = s.sequence;
  more.push(K::PointMoved, w->events[0].new_points[0], w->points[w->events[0].new_points[0]] + Eigen::Vector3d(0.0, 0.0, 0.02));
  f.apply(more.events);
  EXPECT_EQ(f.counters().moves_applied, 0u);
  EXPECT_EQ(f.carver().carved_cells(), ref.carved_cells());
}

}  // namespace
}  // namespace pd::carve
