// The model on the link: the publisher's updates, applied by the console's replica, keep it
// equal to the remote's model through any sequence of changes; a gap or a malformed update
// changes nothing and asks for a snapshot, which brings it back.
#include <gtest/gtest.h>

#include <random>

#include <opencv2/imgproc.hpp>

#include "core/link/codec.h"
#include "core/predict/image_quality.h"
#include "core/site/model_sync.h"

namespace pd::site {
namespace {

geo::CameraIntrinsics small_camera() {
  geo::CameraIntrinsics k;
  k.width = 64;
  k.height = 48;
  k.fx = k.fy = 60;
  k.cx = 32;
  k.cy = 24;
  return k;
}

// A model that changes the way the remote's does: points added, moved, removed; keyframes
// added and refined; the mesh's vertices and facets replaced around the change.
class ModelSource {
 public:
  explicit ModelSource(uint64_t seed) : rng_(seed) {
    for (int i = 0; i < 300; ++i) add_point();
    for (int i = 0; i < 3; ++i) add_keyframe();
  }
  void add_point() { points_[next_point_++] = random_point(); }
  void add_keyframe() {
    ModelContent::Keyframe k;
    k.id = next_keyframe_++;
    k.capture_time = TimePoint{} + std::chrono::milliseconds(100 * k.id);
    k.camera = small_camera();
    k.T_world_camera = geo::look_at(random_point() + geo::Vec3(0, 0, 0.8), {0, 0, 0}, {0, -1, 0});
    k.rgb.create(48, 64, CV_8UC3);
    cv::randu(k.rgb, 0, 255);
    keyframes_.push_back(k);
  }
  // One random change of the kinds the map makes.
  void change() {
    switch (std::uniform_int_distribution<int>(0, 5)(rng_)) {
      case 0:
        for (int i = 0; i < 20; ++i) add_point();
        break;
      case 1:   // bundle adjustment moves some points, a little or a lot
        for (auto& [id, X] : points_)
          if (std::bernoulli_distribution(0.2)(rng_)) X += geo::Vec3::Constant(std::normal_distribution<double>(0, 0.01)(rng_));
        break;
      case 2:   // outliers go
        for (auto it = points_.begin(); it != points_.end();)
          it = std::bernoulli_distribution(0.05)(rng_) ? points_.erase(it) : std::next(it);
        break;
      case 3:
        add_keyframe();
        break;
      case 4:
        for (auto& k : keyframes_) k.T_world_camera.translation() += geo::Vec3(0.002, 0, 0);
        break;
      case 5:
        if (keyframes_.size() > 1) keyframes_.erase(keyframes_.begin());
        break;
    }
  }
  ModelContent content() const {
    ModelContent c;
    c.version = ++version_;
    for (const auto& [id, X] : points_) c.points.emplace_back(id, X);
    c.keyframes = keyframes_;
    // The mesh: every third point a vertex (where the carver last put it), a fan of facets.
    std::vector<uint32_t> ids;
    for (const auto& [id, X] : points_)
      if (id % 3 == 0) ids.push_back(id), c.mesh_vertices.emplace_back(id, X);
    for (size_t i = 2; i < ids.size(); ++i) c.facets.push_back({ids[0], ids[i - 1], ids[i]});
    return c;
  }

 private:
  geo::Vec3 random_point() {
    std::uniform_real_distribution<double> u(-0.4, 0.4);
    return {u(rng_), u(rng_), u(rng_) * 0.2};
  }
  std::mt19937_64 rng_;
  std::map<uint32_t, geo::Vec3> points_;
  std::vector<ModelContent::Keyframe> keyframes_;
  uint32_t next_point_ = 1, next_keyframe_ = 1;
  mutable uint64_t version_ = 0;
};

ModelPublisherConfig exact() {
  ModelPublisherConfig c;
  c.point_move_m = 0;
  c.pose_move_m = 0;
  c.pose_turn_rad = 0;
  c.jpeg_quality = 0;   // raw: the images compare exactly
  c.keyframes_per_update = 100;
  return c;
}

// The replica holds exactly the source's content.
void expect_equal(const ModelReplica& r, const ModelContent& c) {
  const auto m = r.model();
  ASSERT_TRUE(m);
  ASSERT_EQ(m->points.size(), c.points.size());
  std::set<std::tuple<float, float, float>> want, got;
  for (const auto& [id, X] : c.points) want.insert({float(X.x()), float(X.y()), float(X.z())});
  for (const auto& X : m->points) got.insert({float(X.x()), float(X.y()), float(X.z())});
  EXPECT_EQ(got, want);
  ASSERT_EQ(m->keyframes.size(), c.keyframes.size());
  for (size_t i = 0; i < c.keyframes.size(); ++i) {
    EXPECT_EQ(m->keyframes[i].id, c.keyframes[i].id);
    EXPECT_LT((m->keyframes[i].T_world_camera.matrix() - c.keyframes[i].T_world_camera.matrix()).norm(), 1e-9);
    EXPECT_EQ(cv::norm(m->keyframes[i].rgb, c.keyframes[i].rgb, cv::NORM_INF), 0);
    EXPECT_EQ(m->keyframe_capture_times[i], c.keyframes[i].capture_time);
  }
  // Facets as vertex positions: the same triangles, the same orientation.
  auto key = [](const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& d) {
    std::array<std::tuple<float, float, float>, 3> t{std::tuple{a.x(), a.y(), a.z()}, std::tuple{b.x(), b.y(), b.z()},
                                                     std::tuple{d.x(), d.y(), d.z()}};
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    return t;
  };
  std::map<uint32_t, Eigen::Vector3f> v;
  for (const auto& [id, X] : c.mesh_vertices) v[id] = X.cast<float>();
  std::set<std::array<std::tuple<float, float, float>, 3>> want_f, got_f;
  for (const auto& t : c.facets) want_f.insert(key(v[t[0]], v[t[1]], v[t[2]]));
  for (const auto& t : m->mesh_triangles)
    got_f.insert(key(m->mesh_vertices[t[0]], m->mesh_vertices[t[1]], m->mesh_vertices[t[2]]));
  EXPECT_EQ(got_f, want_f);
}

TEST(ModelSync, ASnapshotThenDeltasKeepTheReplicaEqualToTheSourceThroughRandomChanges) {
  ModelSource source(7);
  ModelPublisher pub(exact());
  ModelReplica replica;
  auto first = pub.update(source.content());
  ASSERT_TRUE(first);
  EXPECT_TRUE(first->snapshot());
  ASSERT_TRUE(replica.apply(*first));
  expect_equal(replica, source.content());
  size_t delta_bytes = 0, snapshot_bytes = first->ByteSizeLong();
  for (int step = 0; step < 60; ++step) {
    source.change();
    const ModelContent now = source.content();
    auto u = pub.update(now);
    ASSERT_TRUE(u) << "step " << step << " changed something";
    EXPECT_FALSE(u->snapshot());
    auto r = replica.apply(*u);
    ASSERT_TRUE(r) << "step " << step << ": " << r.error();
    EXPECT_EQ(replica.version(), u->version());
    expect_equal(replica, now);
    if (u->keyframes_added_size() == 0) delta_bytes = std::max(delta_bytes, u->ByteSizeLong());
  }
  // A delta without images is much smaller than the whole (what makes deltas worth it).
  EXPECT_LT(delta_bytes, snapshot_bytes);
}

TEST(ModelSync, NothingChangedSendsNothingAndSmallMovesWaitUntilTheyAddUp) {
  ModelSource source(3);
  ModelPublisherConfig c = exact();
  c.point_move_m = 0.001;
  ModelPublisher pub(c);
  ModelReplica replica;
  ModelContent now = source.content();
  ASSERT_TRUE(replica.apply(*pub.update(now)));
  EXPECT_FALSE(pub.update(now)) << "the same content again";
  now.version = 1000;
  EXPECT_FALSE(pub.update(now)) << "a new version with the same content";
  for (auto& [id, X] : now.points) X.x() += 0.0004;   // below the threshold
  now.version = 1001;
  EXPECT_FALSE(pub.update(now));
  for (auto& [id, X] : now.points) X.x() += 0.0008;   // 1.2 mm from what was sent
  now.version = 1002;
  auto u = pub.update(now);
  ASSERT_TRUE(u);
  EXPECT_EQ(size_t(u->point_ids_size()), now.points.size());
  ASSERT_TRUE(replica.apply(*u));
}

TEST(ModelSync, KeyframesBeyondTheBoundPerUpdateFollowInTheNextOnes) {
  ModelSource source(5);
  for (int i = 0; i < 7; ++i) source.add_keyframe();   // 10 in all
  ModelPublisherConfig c = exact();
  c.keyframes_per_update = 4;
  ModelPublisher pub(c);
  ModelReplica replica;
  const ModelContent now = source.content();
  std::vector<int> per_update;
  while (auto u = pub.update(now)) {
    per_update.push_back(u->keyframes_added_size());
    ASSERT_TRUE(replica.apply(*u));
  }
  EXPECT_EQ(per_update, (std::vector<int>{4, 4, 2}));
  EXPECT_FALSE(pub.pending());
  expect_equal(replica, now);
}

TEST(ModelSync, ALargeModelGoesInPartsUnderTheBoundAndWhatTheConsoleWouldRefuseIsNotSent) {
  ModelSource source(19);
  for (int i = 0; i < 700; ++i) source.add_point();   // 1000 points, 333 mesh vertices, 331 facets
  ModelPublisherConfig c = exact();
  c.max_update_bytes = 16 * 200;   // 200 entries an update
  ModelPublisher pub(c);
  ModelReplica replica;
  ModelContent now = source.content();
  // What a console would refuse: a point beyond float range, a keyframe with no focal length.
  now.points.emplace_back(900000, geo::Vec3(1e300, 0, 0));
  auto bad = now.keyframes.front();
  bad.id = 777;
  bad.camera.fx = 0;
  now.keyframes.push_back(bad);
  int updates = 0;
  while (auto u = pub.update(now)) {
    ++updates;
    EXPECT_LE(u->point_ids_size() + u->mesh_vertex_ids_size() + u->facets_added_size() / 3, 200);
    auto r = replica.apply(*u);
    ASSERT_TRUE(r) << r.error();
    ASSERT_LT(updates, 50);
  }
  EXPECT_GE(updates, 8);
  now.points.pop_back();
  now.keyframes.pop_back();
  expect_equal(replica, now);
}

TEST(ModelSync, AGapIsRefusedUntilASnapshotComes) {
  ModelSource source(11);
  ModelPublisher pub(exact());
  ModelReplica replica;
  ASSERT_TRUE(replica.apply(*pub.update(source.content())));
  source.change();
  auto lost = pub.update(source.content());   // never arrives
  ASSERT_TRUE(lost);
  source.add_keyframe();
  auto next = pub.update(source.content());
  ASSERT_TRUE(next);
  const auto before = replica.model();
  auto r = replica.apply(*next);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("gap"), std::string::npos) << r.error();
  EXPECT_TRUE(replica.resync_due());
  EXPECT_EQ(replica.model(), before) << "nothing changed";
  // Deltas after it are not applied either, even one that would follow the version held.
  source.add_point();
  auto later = pub.update(source.content());
  EXPECT_FALSE(replica.apply(*later));
  EXPECT_EQ(replica.counters().ignored, 1u);
  // The console asked; the remote's next update is a snapshot, and all is back.
  pub.reset();
  source.add_point();
  auto snap = pub.update(source.content());
  ASSERT_TRUE(snap && snap->snapshot());
  ASSERT_TRUE(replica.apply(*snap));
  EXPECT_FALSE(replica.resync_due());
  expect_equal(replica, source.content());
}

TEST(ModelSync, AMalformedUpdateChangesNothingAndSaysWhatWasWrong) {
  ModelSource source(13);
  ModelPublisher pub(exact());
  ModelReplica replica;
  const auto snapshot = *pub.update(source.content());
  source.change();
  source.add_keyframe();
  const auto good = *pub.update(source.content());
  ASSERT_GT(good.keyframes_added_size(), 0);
  struct Case {
    const char* what;
    std::function<void(link::msg::ModelUpdate&)> damage;
  } cases[] = {
      {"coordinates", [](auto& u) { u.add_point_ids(999999); }},
      {"not finite", [](auto& u) { u.add_point_ids(999999), u.add_point_xyz(NAN), u.add_point_xyz(0), u.add_point_xyz(0); }},
      {"threes", [](auto& u) { u.add_facets_added(1); }},
      {"has no vertex", [](auto& u) { u.add_facets_added(1), u.add_facets_added(999998), u.add_facets_added(999999); }},
      {"which it does not have", [](auto& u) { u.add_keyframes_removed(4242); }},
      {"facets it keeps",
       [&](auto& u) {
         u.clear_facets_added();
         u.clear_facets_removed();
         u.add_mesh_vertices_removed(snapshot.facets_added(0));
       }},
      {"which it does not have", [](auto& u) { u.add_points_removed(4242); }},
      {"rigid", [](auto& u) { u.mutable_keyframes_added(0)->mutable_camera_pose()->set_qw(3); }},
      {"intrinsics", [](auto& u) { u.mutable_keyframes_added(0)->mutable_intrinsics()->set_fx(-1); }},
      {"keyframe", [](auto& u) { u.mutable_keyframes_added(0)->mutable_data()->resize(10); }},
  };
  for (const auto& c : cases) {
    ModelReplica r;
    ASSERT_TRUE(r.apply(snapshot));
    const auto held = r.model();
    auto bad = good;
    c.damage(bad);
    auto a = r.apply(bad);
    ASSERT_FALSE(a) << c.what;
    EXPECT_NE(a.error().find(c.what), std::string::npos) << a.error();
    EXPECT_EQ(r.model(), held) << c.what;
    EXPECT_EQ(r.version(), snapshot.version());
    EXPECT_TRUE(r.resync_due());
    // The same update undamaged, after the snapshot it asks for, applies.
    ASSERT_TRUE(r.apply(snapshot));
    EXPECT_TRUE(r.apply(good)) << c.what;
  }
}

TEST(ModelSync, KeyframeImagesCrossAsJpegCloseToTheOriginal) {
  ModelSource source(17);
  ModelPublisherConfig c;
  c.jpeg_quality = 90;
  ModelPublisher pub(c);
  ModelReplica replica;
  ModelContent now = source.content();
  for (auto& k : now.keyframes) cv::GaussianBlur(k.rgb, k.rgb, {7, 7}, 2.0);   // an image, not noise
  auto u = pub.update(now);
  ASSERT_TRUE(u);
  ASSERT_TRUE(replica.apply(*u));
  const auto m = replica.model();
  ASSERT_EQ(m->keyframes.size(), now.keyframes.size());
  for (size_t i = 0; i < now.keyframes.size(); ++i)
    EXPECT_GT(predict::psnr_db(m->keyframes[i].rgb, now.keyframes[i].rgb), 35.0);
}

}  // namespace
}  // namespace pd::site
