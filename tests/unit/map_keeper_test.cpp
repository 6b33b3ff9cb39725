// The remote site's durable tier: keyframe images in the keyframe store, the map file naming
// them (format 2), what is reported stored and what a restart gets back.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <opencv2/imgproc.hpp>

#include "core/link/frame_codec.h"
#include "core/recon/map_file.h"
#include "core/site/map_keeper.h"

namespace pd::site {
namespace {

namespace fs = std::filesystem;
using recon::Descriptor;
using recon::Keyframe;
using recon::KeyframeId;
using recon::KeyframeImage;
using recon::Map;

geo::Pose camera_at(double x) {
  geo::Pose T = geo::Pose::Identity();
  T.translation() = geo::Vec3(x, 0, 0.6);
  return T;
}

Map small_map(int keyframes) {
  Map m;
  for (KeyframeId id = 1; id <= static_cast<KeyframeId>(keyframes); ++id) {
    auto img = std::make_shared<KeyframeImage>();
    img->id = id;
    img->capture_time = TimePoint(std::chrono::milliseconds(100 * id));
    img->camera = geo::CameraIntrinsics::elbow_camera(64, 48);
    img->rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(10 * id, 20, 30));
    cv::circle(img->rgb, {8 + static_cast<int>(id), 20}, 5, cv::Scalar(200, 100, 50), -1);
    cv::cvtColor(img->rgb, img->grey, cv::COLOR_RGB2GRAY);
    img->features.pixels = {{1, 2}, {3, 4}};
    img->features.normalized = {{0.1, 0.2}, {0.3, 0.4}};
    img->features.descriptors = {Descriptor{1, 2, 3, 4}, Descriptor{5, 6, 7, 8}};
    img->features.octave = {0, 1};
    img->T_world_prior = camera_at(0.01 * id);
    Keyframe kf;
    kf.image = img;
    kf.T_world_camera = camera_at(0.01 * id);
    kf.point_of = {0, 0};
    m.add_keyframe(kf);
  }
  m.add_point({0.1, 0.2, 0.3}, Descriptor{9, 9, 9, 9}, {{1, 0}, {2, 1}});
  return m;
}

RemoteModelConfig test_model() {
  RemoteModelConfig c;
  c.recon.mapping_thread = false;
  return c;
}

class MapKeeperTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("pd_map_keeper_" + std::to_string(::getpid()) + "_" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    config.map_path = (dir / "remote.map").string();
    config.save_every_s = 1;
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path dir;
  MapKeeperConfig config;
  const std::chrono::steady_clock::time_point t0{std::chrono::seconds(100)};
};

TEST_F(MapKeeperTest, MovesAVersion1MapsImagesToTheStoreAndReportsThemOnceTheFileNamesThem) {
  ASSERT_TRUE(recon::write_map(small_map(2), config.map_path));   // images inside the file
  RemoteModel model(test_model());
  auto keeper = MapKeeper::open(config, model);
  ASSERT_TRUE(keeper) << keeper.error();
  auto loaded = (*keeper)->load();
  ASSERT_TRUE(loaded) << loaded.error();
  EXPECT_TRUE(*loaded);
  EXPECT_EQ((*keeper)->stored_keyframes(), 0u);
  auto r = (*keeper)->tick(t0);   // new to the store: saved at once, whatever save_every says
  ASSERT_TRUE(r && *r) << (r ? r->error() : "no save");
  EXPECT_EQ((**r).stored, (std::vector<uint32_t>{1, 2}));
  EXPECT_EQ((**r).keyframes, 2u);
  EXPECT_EQ((*keeper)->stored_keyframes(), 2u);
  EXPECT_FALSE((*keeper)->tick(t0 + std::chrono::seconds(5)));   // nothing changed: nothing written
  EXPECT_TRUE(fs::exists(dir / "remote.map.keyframes" / "kf-00000001.pdkf"));

  // The file now names its images: without the store it does not read, and says why.
  auto alone = recon::read_map(config.map_path);
  ASSERT_FALSE(alone);
  EXPECT_NE(alone.error().find("keyframe store"), std::string::npos) << alone.error();
  EXPECT_LT(fs::file_size(config.map_path), 2000u);   // no PNG inside any more

  // A restart gets every keyframe back, images and all (read from the store, checked, and then
  // held by the store alone: the map keeps their features and poses).
  keeper->reset();
  RemoteModel again(test_model());
  auto k2 = MapKeeper::open(config, again);
  ASSERT_TRUE(k2) << k2.error();
  auto l2 = (*k2)->load();
  ASSERT_TRUE(l2 && *l2) << (l2 ? "" : l2.error());
  const auto snap = again.reconstruction().snapshot();
  ASSERT_EQ(snap->keyframes.size(), 2u);
  const Map truth = small_map(2);
  const auto content = again.content();
  ASSERT_TRUE(content->fetch);
  for (const auto& k : snap->keyframes) {
    const auto* t = truth.keyframe(k.id());
    ASSERT_NE(t, nullptr);
    EXPECT_TRUE(k.image->rgb.empty() && k.image->grey.empty()) << "keyframe " << k.id();
    EXPECT_EQ(k.image->features.descriptors, t->image->features.descriptors);
    auto rgb = content->fetch(k.id());
    ASSERT_TRUE(rgb) << rgb.error();
    EXPECT_EQ(cv::norm(*rgb, t->image->rgb, cv::NORM_INF), 0) << "keyframe " << k.id();
    EXPECT_EQ(k.image->capture_time, t->image->capture_time);
    EXPECT_TRUE(k.T_world_camera.isApprox(t->T_world_camera));
  }
  EXPECT_EQ(snap->points.size(), 1u);
  EXPECT_FALSE((*k2)->tick(t0));   // loaded from the store: nothing new to write
}

TEST_F(MapKeeperTest, AFailedSaveReportsNothingAndTheNextOneReportsWhatItStored) {
  ASSERT_TRUE(recon::write_map(small_map(2), config.map_path));
  RemoteModel model(test_model());
  auto keeper = MapKeeper::open(config, model);
  ASSERT_TRUE(keeper) << keeper.error();
  ASSERT_TRUE((*keeper)->load());
  // The map file cannot be replaced (a folder stands where its temporary file goes): the
  // images reach the store, but no file names them yet, so none is reported stored.
  fs::create_directories(config.map_path + ".tmp");
  auto bad = (*keeper)->tick(t0);
  ASSERT_TRUE(bad);
  ASSERT_FALSE(*bad);
  EXPECT_EQ((*keeper)->counters().save_failures, 1u);
  EXPECT_FALSE((*keeper)->tick(t0 + std::chrono::milliseconds(100)));   // retried after save_every, not at once
  fs::remove(config.map_path + ".tmp");
  auto good = (*keeper)->tick(t0 + std::chrono::seconds(2));
  ASSERT_TRUE(good && *good) << (good ? good->error() : "no save");
  EXPECT_EQ((**good).stored, (std::vector<uint32_t>{1, 2}));
  // The version 1 file was untouched by the failed save: what it held is still there.
  EXPECT_EQ((*keeper)->counters().keyframes_stored, 2u);
}

TEST_F(MapKeeperTest, RefusesAStoreWithNoMapAndSetsAsideWhatNoMapNames) {
  const std::string kdir = config.keyframes();
  {
    auto s = store::KeyframeStore::open({kdir});
    ASSERT_TRUE(s);
    store::StoredKeyframe k;
    k.id = 7;
    k.camera = geo::CameraIntrinsics::elbow_camera(64, 48);
    k.rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(1, 2, 3));
    ASSERT_TRUE((*s)->put(k));
  }
  {
    RemoteModel model(test_model());
    auto keeper = MapKeeper::open(config, model);
    ASSERT_TRUE(keeper) << keeper.error();
    auto l = (*keeper)->load();   // keyframe 7 with no map: another map's, and its ids would collide
    ASSERT_FALSE(l);
    EXPECT_NE(l.error().find("another map"), std::string::npos) << l.error();
    EXPECT_TRUE(fs::exists(fs::path(kdir) / "kf-00000007.pdkf"));   // nothing deleted
  }
  // A map file that holds its own images (format 1): whatever the store holds is not its;
  // renamed, not deleted, so that its keyframe 7 is never taken for this map's.
  ASSERT_TRUE(recon::write_map(small_map(2), config.map_path));
  {
    RemoteModel model(test_model());
    auto keeper = MapKeeper::open(config, model);
    ASSERT_TRUE(keeper);
    ASSERT_TRUE((*keeper)->load());
    EXPECT_TRUE(fs::exists(fs::path(kdir) / "kf-00000007.pdkf.orphan"));
    EXPECT_FALSE(fs::exists(fs::path(kdir) / "kf-00000007.pdkf"));
    ASSERT_TRUE((*keeper)->tick(t0));   // now 1 and 2 in the store, the file format 2
  }
  // A keyframe in the store that the map file does not name: stored by a save whose map file
  // a crash cut short (never reported stored). Set aside the same way.
  {
    auto s = store::KeyframeStore::open({kdir});
    ASSERT_TRUE(s);
    store::StoredKeyframe k;
    k.id = 9;
    k.camera = geo::CameraIntrinsics::elbow_camera(64, 48);
    k.rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(4, 5, 6));
    ASSERT_TRUE((*s)->put(k));
  }
  RemoteModel model(test_model());
  auto keeper = MapKeeper::open(config, model);
  ASSERT_TRUE(keeper);
  auto l = (*keeper)->load();
  ASSERT_TRUE(l) << l.error();
  EXPECT_EQ((*keeper)->stored_keyframes(), 2u);
  EXPECT_EQ(model.reconstruction().snapshot()->keyframes.size(), 2u);
  EXPECT_FALSE(fs::exists(fs::path(kdir) / "kf-00000009.pdkf"));
  EXPECT_TRUE(fs::exists(fs::path(kdir) / "kf-00000009.pdkf.orphan"));
}

TEST_F(MapKeeperTest, AMissingOrDamagedStoreImageFailsTheLoadNamingTheKeyframeAndChangesNothing) {
  ASSERT_TRUE(recon::write_map(small_map(2), config.map_path));
  {
    RemoteModel model(test_model());
    auto keeper = MapKeeper::open(config, model);
    ASSERT_TRUE(keeper && (*keeper)->load());
    ASSERT_TRUE((*keeper)->tick(t0));
  }
  const fs::path kf2 = fs::path(config.keyframes()) / "kf-00000002.pdkf";
  {
    std::fstream f(kf2, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(40);
    f.put('\x5a');   // the CRC no longer matches
  }
  const auto map_bytes = fs::file_size(config.map_path);
  RemoteModel model(test_model());
  auto keeper = MapKeeper::open(config, model);
  ASSERT_TRUE(keeper) << keeper.error();
  auto l = (*keeper)->load();
  ASSERT_FALSE(l);
  EXPECT_NE(l.error().find("keyframe 2"), std::string::npos) << l.error();
  EXPECT_EQ(fs::file_size(config.map_path), map_bytes);
  EXPECT_TRUE(fs::exists(kf2));
  EXPECT_TRUE(model.reconstruction().snapshot()->keyframes.empty());
}

TEST_F(MapKeeperTest, ANewMapIsWrittenEmptyBeforeAnyKeyframeGoesToTheStore) {
  RemoteModel model(test_model());
  auto keeper = MapKeeper::open(config, model);
  ASSERT_TRUE(keeper) << keeper.error();
  auto l = (*keeper)->load();
  ASSERT_TRUE(l) << l.error();
  EXPECT_FALSE(*l);
  ASSERT_TRUE(fs::exists(config.map_path));   // a crash before the first keyframe's save restarts from it
  RemoteModel again(test_model());
  auto k2 = MapKeeper::open(config, again);
  ASSERT_TRUE(k2);
  auto l2 = (*k2)->load();
  ASSERT_TRUE(l2) << l2.error();
  EXPECT_TRUE(*l2);
  EXPECT_TRUE(again.reconstruction().snapshot()->keyframes.empty());
}

// The paper's main-memory tier: once durable, a keyframe's pixels leave the map, and only the
// store's quota of decoded images stays in memory; the publisher reads a keyframe it has not
// sent (a console that connects later) from the store, and one the store cannot read is
// counted and left out, never sent wrong.
TEST_F(MapKeeperTest, DurableKeyframesLeaveTheMapsMemoryAndThePublisherReadsThemFromTheStore) {
  const size_t image_bytes = 64 * 48 * 3;
  config.keyframe_memory_bytes = 2 * image_bytes + 100;   // two decoded images
  ASSERT_TRUE(recon::write_map(small_map(6), config.map_path));
  RemoteModel model(test_model());
  auto keeper = MapKeeper::open(config, model);
  ASSERT_TRUE(keeper) << keeper.error();
  ASSERT_TRUE((*keeper)->load());
  // Loaded from a file that holds its images: not durable in the store yet, so still in the map.
  for (const auto& k : model.reconstruction().snapshot()->keyframes) EXPECT_FALSE(k.image->rgb.empty());
  EXPECT_EQ((*keeper)->counters().pixels_dropped, 0u);
  auto r = (*keeper)->tick(t0);
  ASSERT_TRUE(r && *r) << (r ? r->error() : "no save");
  EXPECT_EQ((**r).stored.size(), 6u);
  EXPECT_EQ((*keeper)->counters().pixels_dropped, 6u);
  EXPECT_LE((*keeper)->image_memory_bytes(), config.keyframe_memory_bytes);
  const auto snap = model.reconstruction().snapshot();
  for (const auto& k : snap->keyframes) {
    EXPECT_TRUE(k.image->rgb.empty() && k.image->grey.empty()) << "keyframe " << k.id();
    EXPECT_EQ(k.image->features.pixels.size(), 2u);
  }
  EXPECT_EQ(snap->pixels_dropped, 6u);

  const Map truth = small_map(6);
  auto expect_sent_as_stored = [&](const link::msg::ModelUpdate& u, std::vector<uint32_t> ids) {
    std::vector<uint32_t> sent;
    for (const auto& f : u.keyframes_added()) {
      sent.push_back(f.sequence());
      std::vector<uint8_t> px;
      ASSERT_TRUE(link::frame_pixels(f, px));
      const cv::Mat rgb(48, 64, CV_8UC3, px.data());
      EXPECT_EQ(cv::norm(rgb, truth.keyframe(f.sequence())->image->rgb, cv::NORM_INF), 0) << "keyframe " << f.sequence();
    }
    std::sort(sent.begin(), sent.end());
    EXPECT_EQ(sent, ids);
  };
  ModelPublisherConfig pc;
  pc.jpeg_quality = 0;   // raw: the pixels arrive exactly
  pc.keyframes_per_update = 10;
  const auto content = model.content();
  for (const auto& k : content->keyframes) EXPECT_TRUE(k.rgb.empty());
  ModelPublisher first(pc);
  auto u = first.update(*content);
  ASSERT_TRUE(u);
  expect_sent_as_stored(*u, {1, 2, 3, 4, 5, 6});
  EXPECT_EQ(first.counters().fetch_errors, 0u);
  EXPECT_LE((*keeper)->image_memory_bytes(), config.keyframe_memory_bytes);

  // Keyframe 1's file gone from under the store (and not among the two it holds decoded).
  fs::remove(fs::path(config.keyframes()) / "kf-00000001.pdkf");
  (void)content->fetch(6);
  (void)content->fetch(5);
  ModelPublisher later(pc);
  auto v = later.update(*model.content());
  ASSERT_TRUE(v);
  expect_sent_as_stored(*v, {2, 3, 4, 5, 6});
  EXPECT_EQ(later.counters().fetch_errors, 1u);
  EXPECT_NE(later.counters().last_fetch_error.find("keyframe 1"), std::string::npos) << later.counters().last_fetch_error;
  EXPECT_EQ(later.counters().encode_errors, 0u);
}

TEST(MapKeeperConfig, ChecksNameWhatIsWrong) {
  MapKeeperConfig c;
  EXPECT_FALSE(c.Check());
  const fs::path dir = fs::temp_directory_path() / ("pd_map_keeper_cfg_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  c.map_path = (dir / "m.map").string();
  EXPECT_TRUE(c.Check());
  EXPECT_EQ(c.keyframes(), c.map_path + ".keyframes");
  { std::ofstream(dir / "m.map.keyframes") << "x"; }
  auto file = c.Check();
  ASSERT_FALSE(file);
  EXPECT_NE(file.error().find("is a file, not a folder"), std::string::npos) << file.error();
  c.keyframe_dir = (dir / "nowhere" / "kf").string();
  auto nowhere = c.Check();
  ASSERT_FALSE(nowhere);
  EXPECT_NE(nowhere.error().find("does not exist"), std::string::npos) << nowhere.error();
  c.keyframe_dir.clear();
  c.map_path = dir.string();
  auto folder = c.Check();
  ASSERT_FALSE(folder);
  EXPECT_NE(folder.error().find("is a folder"), std::string::npos) << folder.error();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace pd::site
