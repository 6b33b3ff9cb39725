// Free-space carving on the shared workload (a table with three boxes, known surface):
// the incremental carver against the batch rebuild after adds, moves and removals, the
// mesh against the true surface, bad input, the delta, the writers.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>

#include <fmt/format.h>

#include "core/carve/carver.h"
#include "tests/support/carving_workload.h"

namespace pd::carve {
namespace {

// Feeds keyframe events [from, to), odd ones a point and a ray at a time and even ones as
// batches (the way the map follower does); rays to points removed earlier (`removed`) are
// refused.
void apply(Carver& c, const test::CarvingWorkload& w, size_t from, size_t to, const std::set<uint32_t>& removed = {}) {
  for (size_t k = from; k < to; ++k) {
    const auto& e = w.events[k];
    if (k % 2) {
      for (uint32_t id : e.new_points) ASSERT_TRUE(c.add_point(id, w.points[id]));
    } else {
      ASSERT_TRUE(c.add_points(w.batch(e)).empty());
    }
    if (k % 2) {
      for (uint32_t id : e.rays) ASSERT_EQ(c.add_ray(id, e.camera).has_value(), !removed.contains(id)) << id;
      continue;
    }
    const size_t expected = static_cast<size_t>(std::count_if(e.rays.begin(), e.rays.end(), [&](uint32_t id) { return removed.contains(id); }));
    const auto refused = c.add_rays(e.camera, e.rays);
    ASSERT_EQ(refused.size(), expected);
    for (const auto& [id, why] : refused) ASSERT_TRUE(removed.contains(id)) << why;
  }
}

std::set<Triangle> facets(const Mesh& m) {
  std::set<Triangle> out;
  for (const auto& t : m.triangles) {
    Triangle ids{m.point_ids[t[0]], m.point_ids[t[1]], m.point_ids[t[2]]};
    std::rotate(ids.begin(), std::min_element(ids.begin(), ids.end()), ids.end());   // keeps orientation
    out.insert(ids);
  }
  return out;
}

class CarveWorkload : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { w = new test::CarvingWorkload(test::make_carving_workload(1, 60)); }
  static void TearDownTestSuite() { delete w; }
  static test::CarvingWorkload* w;
};
test::CarvingWorkload* CarveWorkload::w = nullptr;

TEST_F(CarveWorkload, IncrementalEqualsTheBatchRebuildAfterAddsMovesAndRemovals) {
  Carver c(test::carving_volume());
  apply(c, *w, 0, 40);
  {
    const Carver batch = c.rebuilt();
    ASSERT_GT(c.counters().carved_cells, 1000u);
    EXPECT_EQ(c.carved_cells(), batch.carved_cells());
    EXPECT_EQ(facets(c.mesh()), facets(batch.mesh()));
  }
  // Bundle adjustment moves some points by 5 mm, outlier rejection removes others, and
  // mapping goes on.
  std::mt19937 rng(3);
  std::vector<uint32_t> ids;
  for (size_t k = 0; k < 40; ++k) ids.insert(ids.end(), w->events[k].new_points.begin(), w->events[k].new_points.end());
  std::shuffle(ids.begin(), ids.end(), rng);
  std::normal_distribution<double> n(0, 0.005 / std::sqrt(3.0));
  for (size_t i = 0; i < 30; ++i) ASSERT_TRUE(c.move_point(ids[i], w->points[ids[i]] + Eigen::Vector3d(n(rng), n(rng), n(rng))));
  std::set<uint32_t> removed;
  for (size_t i = 30; i < 60; ++i) {
    ASSERT_TRUE(c.remove_point(ids[i]));
    removed.insert(ids[i]);
  }
  apply(c, *w, 40, 60, removed);
  const Carver batch = c.rebuilt();
  EXPECT_EQ(c.counters().points, batch.counters().points);
  EXPECT_EQ(c.counters().rays, batch.counters().rays);
  EXPECT_EQ(c.carved_cells(), batch.carved_cells());
  EXPECT_EQ(facets(c.mesh()), facets(batch.mesh()));
}

// Another seed, and moves of 2 cm: holes of many cells, rays crossing several of them.
TEST(Carve, IncrementalEqualsTheBatchRebuildAfterLargeMoves) {
  const auto w = test::make_carving_workload(2, 30);
  Carver c(test::carving_volume());
  apply(c, w, 0, 30);
  std::mt19937 rng(5);
  std::vector<uint32_t> ids;
  for (const auto& e : w.events) ids.insert(ids.end(), e.new_points.begin(), e.new_points.end());
  std::shuffle(ids.begin(), ids.end(), rng);
  std::normal_distribution<double> n(0, 0.02 / std::sqrt(3.0));
  for (size_t i = 0; i < 40; ++i) ASSERT_TRUE(c.move_point(ids[i], w.points[ids[i]] + Eigen::Vector3d(n(rng), n(rng), n(rng))));
  for (size_t i = 40; i < 60; ++i) ASSERT_TRUE(c.remove_point(ids[i]));
  const Carver batch = c.rebuilt();
  ASSERT_GT(c.counters().carved_cells, 500u);
  EXPECT_EQ(c.carved_cells(), batch.carved_cells());
  EXPECT_EQ(facets(c.mesh()), facets(batch.mesh()));
  // Nearly all of it by the walks, not by the searches that stand in where one is unsure,
  // and most walks through a hole started from what the cells' lists said.
  EXPECT_LT(c.counters().refill_searches, c.counters().rays / 100);
  EXPECT_GT(c.counters().hole_stretches, 10000u);
  EXPECT_LT(c.counters().hole_rays_measured, c.counters().hole_stretches / 10)
      << c.counters().hole_rays_measured << " of " << c.counters().hole_stretches;
}

TEST_F(CarveWorkload, TheSurfaceIsWithinTwoCentimetresOfTheTruth) {
  Carver c(test::carving_volume());
  apply(c, *w, 0, 60);
  const Mesh m = c.mesh();
  ASSERT_GT(m.triangles.size(), 2000u);
  std::vector<double> d;
  int facing = 0;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d a = m.vertices[t[0]], b = m.vertices[t[1]], e = m.vertices[t[2]];
    const Eigen::Vector3d centroid = (a + b + e) / 3.0;
    d.push_back(w->distance_to_surface(centroid));
    // Facing free space: towards the cameras, which are all above the table.
    const Eigen::Vector3d normal = (b - a).cross(e - a);
    if (normal.z() > 0 || centroid.z() > 0.02) ++facing;
  }
  std::sort(d.begin(), d.end());
  const double median = d[d.size() / 2], p95 = d[d.size() * 95 / 100];
  EXPECT_LT(median, 0.005) << "median " << median;
  EXPECT_LT(p95, 0.02) << "95th percentile " << p95;
  EXPECT_GT(facing, static_cast<int>(m.triangles.size() * 9 / 10));
}

TEST_F(CarveWorkload, TheDeltaSinceAVersionBringsItsMeshUpToDate) {
  Carver c(test::carving_volume());
  apply(c, *w, 0, 20);
  const uint64_t v = c.version();
  std::set<Triangle> then = facets(c.mesh());
  apply(c, *w, 20, 30);
  ASSERT_TRUE(c.remove_point(w->events[3].new_points[0]));
  const MeshDelta d = c.delta_since(v);
  EXPECT_EQ(d.from, v);
  EXPECT_EQ(d.to, c.version());
  auto canonical = [](Triangle t) {
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    return t;
  };
  for (const auto& t : d.removed) EXPECT_EQ(then.erase(canonical(t)), 1u);
  for (const auto& t : d.added) EXPECT_TRUE(then.insert(canonical(t)).second);
  EXPECT_EQ(then, facets(c.mesh()));
  EXPECT_TRUE(c.delta_since(c.version()).added.empty());
}

TEST(Carve, BadInputIsRefusedAndChangesNothing) {
  Carver c({{-1, -1, -1}, {1, 1, 1}, 0.5});
  ASSERT_TRUE(c.add_point(1, {0.1, 0.2, 0.0}));
  const auto before = c.version();
  auto far = c.add_point(2, {50, 0, 0});
  ASSERT_FALSE(far);
  EXPECT_NE(far.error().find("outside the working volume"), std::string::npos);
  auto dup = c.add_point(3, {0.1, 0.2, 0.0});
  ASSERT_FALSE(dup);
  EXPECT_NE(dup.error().find("coincides with point 1"), std::string::npos);
  EXPECT_FALSE(c.add_point(1, {0.3, 0.2, 0.0}));                      // the id is taken
  EXPECT_FALSE(c.add_point(kFirstBoxId, {0.3, 0.2, 0.0}));            // reserved
  EXPECT_FALSE(c.add_point(4, {NAN, 0, 0}));
  EXPECT_FALSE(c.add_ray(9, {0, 0, 0.8}));                             // no such point
  EXPECT_FALSE(c.add_ray(1, {0, 0, 5}));                               // camera outside
  EXPECT_FALSE(c.remove_point(9));
  EXPECT_FALSE(c.move_point(1, {0, 0, 9}));
  EXPECT_EQ(c.version(), before);
  EXPECT_EQ(c.counters().refused_points, 7u);
  EXPECT_EQ(c.counters().refused_rays, 2u);
  EXPECT_EQ(c.counters().points, 1u);

  // In a batch, each bad point is refused by id and the good ones go in.
  const auto refused = c.add_points({{5, {0.3, 0.3, 0.0}},
                                     {6, {50, 0, 0}},
                                     {7, {0.3, 0.3, 0.0}},     // on point 5, just added
                                     {5, {0.4, 0.3, 0.0}},     // id 5 again, in the same batch
                                     {8, {0.1, -0.2, 0.1}}});
  std::set<uint32_t> ids;
  for (const auto& [id, why] : refused) {
    ids.insert(id);
    EXPECT_NE(why.find(fmt::format("point {}", id)), std::string::npos) << why;
  }
  EXPECT_EQ(refused.size(), 3u);
  EXPECT_EQ(ids, (std::set<uint32_t>{5, 6, 7}));
  EXPECT_EQ(c.counters().points, 3u);
  EXPECT_GT(c.version(), before);
  const auto v = c.version();
  EXPECT_EQ(c.add_points({{9, {NAN, 0, 0}}}).size(), 1u);
  EXPECT_EQ(c.version(), v);   // nothing went in: no new version

  // A keyframe's rays: each bad one refused by its point, saying why; the good ones go in,
  // as one version.
  const Eigen::Vector3d camera(0.1, 0.2, 0.0);   // at point 1
  const auto rays_before = c.counters().rays;
  const auto at_point = c.add_rays(camera, {1, 5, 9, 8});
  ASSERT_EQ(at_point.size(), 2u);
  EXPECT_EQ(at_point[0].first, 1u);
  EXPECT_NE(at_point[0].second.find("camera at the point"), std::string::npos) << at_point[0].second;
  EXPECT_EQ(at_point[1].first, 9u);
  EXPECT_NE(at_point[1].second.find("no such point"), std::string::npos) << at_point[1].second;
  EXPECT_EQ(c.counters().rays, rays_before + 2);
  EXPECT_EQ(c.version(), v + 1);
  const auto outside = c.add_rays({0, 0, 5}, {1, 5});
  ASSERT_EQ(outside.size(), 2u);
  EXPECT_NE(outside[0].second.find("camera outside the working volume"), std::string::npos) << outside[0].second;
  EXPECT_EQ(c.version(), v + 1);   // all refused: no new version
  EXPECT_EQ(c.counters().rays, rays_before + 2);
}

// A batch whose points' holes overlap (clusters of points millimetres apart): each hole
// takes in cells the batch made just before, with the rays the last insertion put back.
TEST(Carve, ABatchOfPointsWithOverlappingHolesEqualsTheBatchRebuild) {
  const auto w = test::make_carving_workload(3, 40);
  Carver c(test::carving_volume());
  apply(c, w, 0, 30);
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 0.003);
  std::vector<std::pair<uint32_t, Eigen::Vector3d>> batch;
  uint32_t next_id = static_cast<uint32_t>(w.points.size());
  std::vector<std::pair<Eigen::Vector3d, std::vector<uint32_t>>> rays;   // camera, points
  for (size_t k = 30; k < 40; ++k) {
    const auto& e = w.events[k];
    const auto own = w.batch(e);
    batch.insert(batch.end(), own.begin(), own.end());
    std::vector<uint32_t> seen = e.rays;
    for (size_t i = 0; i < e.new_points.size(); i += 10)   // a cluster around every tenth new point
      for (int j = 0; j < 3; ++j) {
        batch.emplace_back(next_id, w.points[e.new_points[i]] + Eigen::Vector3d(n(rng), n(rng), n(rng)));
        seen.push_back(next_id++);
      }
    rays.emplace_back(e.camera, seen);
  }
  const CarveCounters before = c.counters();
  ASSERT_TRUE(c.add_points(batch).empty());
  EXPECT_GT(c.counters().hole_stretches - before.hole_stretches, 1000u);
  EXPECT_EQ(c.carved_cells(), c.rebuilt().carved_cells());
  for (const auto& [camera, ids] : rays) ASSERT_TRUE(c.add_rays(camera, ids).empty());
  const Carver batch_rebuilt = c.rebuilt();
  EXPECT_EQ(c.carved_cells(), batch_rebuilt.carved_cells());
  EXPECT_EQ(facets(c.mesh()), facets(batch_rebuilt.mesh()));
}

TEST(Carve, CoplanarPointsAndSingleObservationsStillCarve) {
  // All points on one plane at first (a flat table): the box corners keep it 3D.
  Carver c({{-1, -1, -1}, {1, 1, 1}, 0.5});
  uint32_t id = 0;
  for (double x = -0.4; x <= 0.4; x += 0.1)
    for (double y = -0.4; y <= 0.4; y += 0.1) ASSERT_TRUE(c.add_point(id++, {x + 1e-4 * y, y, 0.0}));
  for (uint32_t i = 0; i < id; ++i) ASSERT_TRUE(c.add_ray(i, {0.0, 0.0, 0.8}));   // one observation each
  EXPECT_GT(c.counters().carved_cells, 0u);
  EXPECT_EQ(c.carved_cells(), c.rebuilt().carved_cells());
  const Mesh m = c.mesh();
  ASSERT_FALSE(m.triangles.empty());
  for (const auto& v : m.vertices) EXPECT_NEAR(v.z(), 0.0, 1e-12);
  for (const auto& n : m.normals) EXPECT_GT(n.z(), 0.9);   // facing up, where the camera is
}

// A lattice of points and cameras: cospherical and coplanar everywhere, rays exactly
// through other points and along facets; `jitter` moves every point by up to that much.
struct Lattice {
  std::vector<std::pair<uint32_t, Eigen::Vector3d>> points;
  std::vector<Eigen::Vector3d> cameras{{0, 0, 0.8}, {0.3, 0.3, 0.6}, {-0.4, 0.0, 0.4}};
};
Lattice lattice(double jitter) {
  Lattice l;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  uint32_t id = 0;
  for (int x = -3; x <= 3; ++x)
    for (int y = -3; y <= 3; ++y)
      for (int z = 0; z <= 2; ++z)
        l.points.emplace_back(id++, Eigen::Vector3d(0.1 * x + u(rng), 0.1 * y + u(rng), 0.1 * z + u(rng)));
  return l;
}
// Half the points as one batch, the rest one at a time, each point's rays right after it;
// then removals and moves.
void feed(Carver& c, const Lattice& l, bool reversed) {
  auto pts = l.points;
  if (reversed) std::reverse(pts.begin(), pts.end());
  const std::vector<std::pair<uint32_t, Eigen::Vector3d>> first(pts.begin(), pts.begin() + static_cast<long>(pts.size() / 2));
  ASSERT_TRUE(c.add_points(first).empty());
  for (const auto& [i, p] : first)
    for (const auto& o : l.cameras) ASSERT_TRUE(c.add_ray(i, o));
  for (size_t k = pts.size() / 2; k < pts.size(); ++k) {
    ASSERT_TRUE(c.add_point(pts[k].first, pts[k].second));
    for (const auto& o : l.cameras) ASSERT_TRUE(c.add_ray(pts[k].first, o));
  }
}
void edit(Carver& c, const Lattice& l) {
  for (uint32_t i = 0; i < l.points.size(); i += 7) ASSERT_TRUE(c.remove_point(i));
  for (uint32_t i = 3; i < l.points.size(); i += 11)
    if (i % 7) {
      ASSERT_TRUE(c.move_point(i, l.points[i].second + Eigen::Vector3d(0.05, 0.0, 0.0)));
    }
}

TEST(Carve, NearDegenerateGeometryStillEqualsTheBatchRebuild) {
  // Off the lattice by a nanometre: too close to call in floating point, decided exactly.
  const Lattice l = lattice(1e-9);
  Carver c({{-1, -1, -1}, {1, 1, 1}, 0.5});
  feed(c, l, false);
  EXPECT_EQ(c.carved_cells(), c.rebuilt().carved_cells());
  edit(c, l);
  EXPECT_EQ(c.carved_cells(), c.rebuilt().carved_cells());
  EXPECT_GT(c.counters().carved_cells, 100u);
  EXPECT_GT(c.counters().unsure_crossings, 0u);
}

TEST(Carve, ABatchIntoACarvedNearDegenerateLatticeEqualsTheBatchRebuild) {
  // Every other point one at a time with its rays, then the rest as one batch: its holes
  // meet rays through points and along facets, too close to call in floating point.
  const Lattice l = lattice(1e-9);
  Carver c({{-1, -1, -1}, {1, 1, 1}, 0.5});
  std::vector<std::pair<uint32_t, Eigen::Vector3d>> rest;
  for (const auto& [i, p] : l.points) {
    if (i % 2) {
      rest.emplace_back(i, p);
      continue;
    }
    ASSERT_TRUE(c.add_point(i, p));
    for (const auto& o : l.cameras) ASSERT_TRUE(c.add_ray(i, o));
  }
  ASSERT_GT(c.counters().carved_cells, 50u);
  ASSERT_TRUE(c.add_points(rest).empty());
  EXPECT_EQ(c.carved_cells(), c.rebuilt().carved_cells());
  for (const auto& [i, p] : rest)
    for (const auto& o : l.cameras) ASSERT_TRUE(c.add_ray(i, o));
  EXPECT_EQ(c.carved_cells(), c.rebuilt().carved_cells());
}

TEST(Carve, OnDegenerateGeometryTheBatchCarvingDoesNotDependOnOrder) {
  // Exactly on the lattice, the rays that cross a cell are defined exactly, whichever way
  // the points came.
  const Lattice l = lattice(0.0);
  Carver a({{-1, -1, -1}, {1, 1, 1}, 0.5}), b({{-1, -1, -1}, {1, 1, 1}, 0.5});
  feed(a, l, false);
  feed(b, l, true);
  EXPECT_EQ(a.rebuilt().carved_cells(), b.rebuilt().carved_cells());
  EXPECT_GT(a.counters().degenerate_walks, 0u);
}

TEST(Carve, WritesPlyAndObj) {
  Carver c({{-1, -1, -1}, {1, 1, 1}, 0.5});
  uint32_t id = 0;
  for (double x = -0.3; x <= 0.3; x += 0.1)
    for (double y = -0.3; y <= 0.3; y += 0.1) ASSERT_TRUE(c.add_point(id++, {x, y + 1e-4 * x, 0.01 * x * y}));
  for (uint32_t i = 0; i < id; ++i) ASSERT_TRUE(c.add_ray(i, {0.05, 0.02, 0.7}));
  const Mesh m = c.mesh();
  const auto dir = std::filesystem::temp_directory_path() / "pd_carve_test";
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(write_ply(m, (dir / "mesh.ply").string()));
  ASSERT_TRUE(write_obj(m, (dir / "mesh.obj").string()));
  std::ifstream ply(dir / "mesh.ply");
  std::string text((std::istreambuf_iterator<char>(ply)), {});
  EXPECT_NE(text.find("element vertex " + std::to_string(m.vertices.size())), std::string::npos);
  EXPECT_NE(text.find("element face " + std::to_string(m.triangles.size())), std::string::npos);
  std::ifstream obj(dir / "mesh.obj");
  size_t faces = 0;
  for (std::string line; std::getline(obj, line);) faces += line.rfind("f ", 0) == 0;
  EXPECT_EQ(faces, m.triangles.size());
  auto bad = write_ply(m, "/nonexistent/dir/mesh.ply");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("/nonexistent/dir/mesh.ply"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pd::carve
