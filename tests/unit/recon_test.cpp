// The reconstruction's estimators, each alone on synthetic data with known truth.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>

#include <zlib.h>

#include <opencv2/imgproc.hpp>

#include "core/recon/bundle_adjustment.h"
#include "core/recon/features.h"
#include "core/recon/keyframe_policy.h"
#include "core/recon/map.h"
#include "core/recon/map_file.h"
#include "core/recon/pose_solver.h"
#include "core/recon/reconstruction.h"
#include "core/recon/triangulation.h"

namespace pd::recon {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kF = 520.0;

// A camera about 0.6 m above a bench near z = 0, looking down.
geo::Pose camera_at(const geo::Vec3& eye, const geo::Vec3& target = {0, 0, 0}) {
  return geo::look_at(eye, target, geo::Vec3(0, -1, 0));
}

std::vector<geo::Vec3> bench_points(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> xy(-0.25, 0.25), z(0.0, 0.08);
  std::vector<geo::Vec3> p;
  for (int i = 0; i < n; ++i) p.emplace_back(xy(rng), xy(rng), z(rng));
  return p;
}

Eigen::Vector2d observe(const geo::Pose& T_wc, const geo::Vec3& X, double noise_px, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, noise_px / kF);
  const geo::Vec3 Xc = T_wc.inverse() * X;
  return Xc.head<2>() / Xc.z() + Eigen::Vector2d(n(rng), n(rng));
}

geo::Pose perturb(const geo::Pose& T, double m, double rad, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const geo::Vec3 dt(n(rng) * m, n(rng) * m, n(rng) * m);
  const geo::Vec3 dr(n(rng) * rad, n(rng) * rad, n(rng) * rad);
  return geo::make_pose(geo::exp_rotation(dr) * T.linear(), T.translation() + dt);
}

TEST(Triangulation, RecoversAPointFromTwoViewsAndItsParallax) {
  const geo::Pose a = camera_at({-0.05, 0, 0.6}), b = camera_at({0.05, 0, 0.6});
  const geo::Vec3 X(0.03, -0.02, 0.04);
  std::mt19937 rng(1);
  const auto t = triangulate(a, observe(a, X, 0, rng), b, observe(b, X, 0, rng));
  ASSERT_TRUE(t);
  EXPECT_LT((t->X - X).norm(), 1e-9);
  EXPECT_NEAR(t->parallax_rad, std::acos((X - a.translation()).normalized().dot((X - b.translation()).normalized())), 1e-9);
  EXPECT_LT(t->error_a, 1e-9);
  EXPECT_NEAR(epipolar_distance(a, observe(a, X, 0, rng), b, observe(b, X, 0, rng)), 0.0, 1e-12);
  // Rays that meet behind the cameras are no point.
  const geo::Vec3 behind(0.01, 0.02, 1.0);
  const geo::Vec3 Xa = a.inverse() * behind, Xb = b.inverse() * behind;
  ASSERT_LT(Xa.z(), 0);
  EXPECT_FALSE(triangulate(a, Xa.head<2>() / Xa.z(), b, Xb.head<2>() / Xb.z()));
}

TEST(Triangulation, PixelNoiseGivesMillimetresAtSixtyCentimetres) {
  std::mt19937 rng(2);
  const geo::Pose a = camera_at({-0.04, 0, 0.6}), b = camera_at({0.04, 0.01, 0.6});
  std::vector<double> errors;
  for (const auto& X : bench_points(200, rng)) {
    const auto t = triangulate(a, observe(a, X, 0.5, rng), b, observe(b, X, 0.5, rng));
    ASSERT_TRUE(t);
    errors.push_back((t->X - X).norm());
  }
  // 8 cm baseline, 0.5 px: the depth error's sigma is z^2 / (b f) 0.5 px = 4.3 mm.
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(errors[100], 0.005);
  EXPECT_LT(errors.back(), 0.03);
}

TEST(PoseSolver, RansacFindsThePoseThroughAThirdOfOutliers) {
  std::mt19937 rng(3);
  const geo::Pose truth = camera_at({0.05, -0.1, 0.55}, {0.02, 0.0, 0.0});
  std::vector<Correspondence> c;
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  int outliers = 0;
  for (const auto& X : bench_points(300, rng)) {
    Correspondence k{X, observe(truth, X, 0.5, rng)};
    if (c.size() % 3 == 0) {
      k.x += Eigen::Vector2d(u(rng), u(rng)) * 0.2;   // a wrong match, tens of pixels off
      ++outliers;
    }
    c.push_back(k);
  }
  PoseSolverConfig config;
  config.focal_px = kF;
  const auto e = ransac_pose(c, std::nullopt, config, 30);
  ASSERT_TRUE(e);
  EXPECT_LT((e->T_world_camera.translation() - truth.translation()).norm(), 0.002);
  EXPECT_LT(geo::rotation_angle(e->T_world_camera.linear(), truth.linear()), 0.1 * kDeg);
  int wrong = 0;
  for (size_t i = 0; i < c.size(); ++i) wrong += e->inlier[i] != (i % 3 != 0);
  EXPECT_LT(wrong, 10);   // a few outliers fall within 3 px by chance
  EXPECT_LT(e->rms_px, 1.0);
  ASSERT_TRUE(e->covariance);
  const auto [pos95, rot95] = confidence_95(*e->covariance);
  EXPECT_GT(pos95, 0.0);
  EXPECT_LT(pos95, 0.004);
  EXPECT_LT(rot95, 0.3 * kDeg);
  // Five correspondences cannot be trusted.
  EXPECT_FALSE(ransac_pose(std::vector<Correspondence>(c.begin() + 1, c.begin() + 6), std::nullopt, config, 30));
}

TEST(PoseSolver, ThePriorDecidesWhereVisionCannotAndVisionWhereItCan) {
  std::mt19937 rng(4);
  const geo::Pose truth = camera_at({0.0, -0.05, 0.6});
  const geo::Pose prior_pose = perturb(truth, 0.003, 0.3 * kDeg, rng);
  PoseSolverConfig config;
  config.focal_px = kF;
  PosePrior prior{prior_pose, 0.001, 0.2 * kDeg};
  // No observations: the prior, and no vision covariance.
  const auto alone = refine_pose({}, truth, prior, config);
  EXPECT_LT((alone.T_world_camera.translation() - prior_pose.translation()).norm(), 1e-6);
  EXPECT_FALSE(alone.covariance);
  // Many good observations: close to the truth, much closer than the prior.
  std::vector<Correspondence> c;
  for (const auto& X : bench_points(400, rng)) c.push_back({X, observe(truth, X, 0.3, rng)});
  const auto seen = refine_pose(c, prior_pose, prior, config);
  EXPECT_LT((seen.T_world_camera.translation() - truth.translation()).norm(),
            0.5 * (prior_pose.translation() - truth.translation()).norm());
  EXPECT_EQ(seen.inliers, 400);
}

TEST(BundleAdjustment, ConvergesFromPerturbedPointsAndPoses) {
  std::mt19937 rng(5);
  BaProblem p;
  std::vector<geo::Pose> truth;
  for (int k = 0; k < 5; ++k) {
    truth.push_back(camera_at({-0.1 + 0.05 * k, 0.02 * (k % 2), 0.6}, {0.01 * k, 0, 0}));
    p.keyframes.push_back({static_cast<uint32_t>(k + 1), perturb(truth.back(), 0.004, 0.4 * kDeg, rng),
                           perturb(truth.back(), 0.001, 0.1 * kDeg, rng), k == 0});
  }
  p.keyframes[0].T_world_camera = truth[0];
  const auto X = bench_points(300, rng);
  std::normal_distribution<double> n(0.0, 0.01);
  for (size_t i = 0; i < X.size(); ++i) {
    p.points.push_back({static_cast<uint32_t>(i + 1), X[i] + geo::Vec3(n(rng), n(rng), n(rng))});
    for (size_t k = 0; k < truth.size(); ++k) p.observations.push_back({k, i, observe(truth[k], X[i], 0.5, rng)});
  }
  double before = 0;
  for (size_t i = 0; i < X.size(); ++i) before += (p.points[i].X - X[i]).norm();
  BaConfig config;
  config.focal_px = kF;
  config.prior_sigma_rad = 0.1 * kDeg;
  const auto r = bundle_adjust(p, config);
  EXPECT_GT(r.initial_rms_px, 5.0);
  EXPECT_LT(r.final_rms_px, 1.0);
  double after = 0;
  for (size_t i = 0; i < X.size(); ++i) after += (p.points[i].X - X[i]).norm();
  // Five views of 1 mm prior noise leave the scale uncertain by about 1%: mm at 0.6 m.
  EXPECT_LT(after, 0.3 * before);
  EXPECT_LT(after / static_cast<double>(X.size()), 0.005);
  for (size_t k = 1; k < truth.size(); ++k)
    EXPECT_LT((p.keyframes[k].T_world_camera.translation() - truth[k].translation()).norm(), 0.003) << k;
  EXPECT_EQ(p.keyframes[0].T_world_camera.translation(), truth[0].translation());   // held fixed
}

TEST(KeyframePolicy, CertainAndNovelOrNot) {
  const KeyframePolicy policy;
  const geo::Pose here = camera_at({0, 0, 0.6});
  Eigen::Matrix<double, 6, 6> tight = Eigen::Matrix<double, 6, 6>::Identity() * 1e-8;
  Eigen::Matrix<double, 6, 6> loose = Eigen::Matrix<double, 6, 6>::Identity() * 1e-4;   // 1 cm sigma
  const std::vector<geo::Pose> none;
  const auto first = decide_keyframe(policy, tight, here, 0.6, none);
  EXPECT_TRUE(first.take()) << first.why;
  EXPECT_FALSE(decide_keyframe(policy, loose, here, 0.6, none).take());
  EXPECT_FALSE(decide_keyframe(policy, std::nullopt, here, 0.6, none).certain);
  // 3 cm from a keyframe at 0.6 m depth is 5%: not novel; 9 cm is 15%: novel.
  const std::vector<geo::Pose> one{camera_at({0.03, 0, 0.6}, {0.03, 0, 0})};
  const auto near = decide_keyframe(policy, tight, here, 0.6, one);
  EXPECT_FALSE(near.novel);
  EXPECT_NEAR(near.nearest_distance_fraction, 0.05, 1e-9);
  EXPECT_NE(near.why.find("not novel"), std::string::npos);
  const std::vector<geo::Pose> far{camera_at({0.09, 0, 0.6}, {0.09, 0, 0})};
  EXPECT_TRUE(decide_keyframe(policy, tight, here, 0.6, far).novel);
  // The same place turned by 15 degrees is a new view.
  const geo::Pose turned = geo::make_pose(here.linear() * geo::rot_x(15 * kDeg), here.translation());
  EXPECT_TRUE(decide_keyframe(policy, tight, turned, 0.6, std::vector<geo::Pose>{here}).novel);
}

cv::Mat textured(int w, int h, uint32_t seed) {
  cv::Mat small(h / 8, w / 8, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(small, cv::RNG::UNIFORM, 0, 255);
  cv::Mat img;
  cv::resize(small, img, {w, h}, 0, 0, cv::INTER_NEAREST);
  cv::GaussianBlur(img, img, {3, 3}, 0.8);
  return img;
}

TEST(Features, SpreadOverTheGridWithRays) {
  FeatureConfig config;
  FeatureExtractor x(config);
  const auto camera = geo::CameraIntrinsics::elbow_camera(640, 480);
  const cv::Mat img = textured(640, 480, 7);
  const Features f = x.extract(img, camera);
  ASSERT_GT(f.size(), 600u);
  EXPECT_LE(f.size(), static_cast<size_t>(config.max_features));
  std::vector<int> per_cell(static_cast<size_t>(config.grid_cols * config.grid_rows), 0);
  for (const auto& p : f.pixels)
    ++per_cell[static_cast<size_t>(static_cast<int>(p.y() * config.grid_rows / 480) * config.grid_cols +
                                   static_cast<int>(p.x() * config.grid_cols / 640))];
  for (int n : per_cell) EXPECT_GT(n, 0);
  for (size_t i = 0; i < f.size(); i += 50) {
    const auto px = geo::project(camera, f.normalized[i].homogeneous());
    ASSERT_TRUE(px);
    EXPECT_LT((*px - f.pixels[i]).norm(), 0.05);   // the ray projects back onto the keypoint
  }
  // The same image shifted by 3 pixels: most features find themselves again.
  cv::Mat shifted;
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 3, 0, 1, 0);
  cv::warpAffine(img, shifted, shift, img.size());
  const Features g = x.extract(shifted, camera);
  const FeatureGrid grid(g, 640, 480);
  std::vector<int> cand;
  int found = 0, tried = 0;
  for (size_t i = 0; i < f.size(); ++i) {
    if (f.pixels[i].x() > 620) continue;
    ++tried;
    grid.within(f.pixels[i] + Eigen::Vector2d(3, 0), 2.0, cand);
    found += best_match(f.descriptors[i], g, cand, 40, 0.9) >= 0;
  }
  EXPECT_GT(found, tried * 7 / 10);
}

TEST(Map, EventsNumberEveryChangeAndSnapshotsStayAsTheyWere) {
  Map m;
  auto img = std::make_shared<KeyframeImage>();
  img->id = 1;
  img->features.pixels.resize(3);
  img->features.descriptors.resize(3);
  img->features.normalized.resize(3);
  Keyframe kf;
  kf.image = img;
  kf.T_world_camera = camera_at({0, 0, 0.6});
  kf.point_of.assign(3, 0);
  m.add_keyframe(kf);
  const PointId a = m.add_point({0, 0, 0}, {}, {{1, 0}});
  const PointId b = m.add_point({0.1, 0, 0}, {}, {{1, 2}});
  const auto before = m.snapshot();
  m.move_point(a, {0, 0, 0.01});
  m.remove_point(b);
  EXPECT_EQ(m.keyframe(1)->point_of, (std::vector<PointId>{a, 0, 0}));
  const auto events = m.take_events();
  ASSERT_EQ(events.size(), 5u);
  for (size_t i = 0; i < events.size(); ++i) EXPECT_EQ(events[i].sequence, i + 1);
  EXPECT_EQ(events[0].kind, MapEventKind::KeyframeAdded);
  EXPECT_EQ(events[1].kind, MapEventKind::PointAdded);
  ASSERT_EQ(events[1].observers.size(), 1u);
  EXPECT_EQ(events[3].kind, MapEventKind::PointMoved);
  EXPECT_EQ(events[4].kind, MapEventKind::PointRemoved);
  EXPECT_EQ(events[4].id, b);
  EXPECT_EQ(before->points.size(), 2u);   // the old snapshot is untouched
  ASSERT_NE(before->point(a), nullptr);
  EXPECT_EQ(before->point(a)->X.z(), 0.0);
  EXPECT_EQ(m.snapshot()->points.size(), 1u);
  EXPECT_TRUE(m.take_events().empty());
}

Map small_map() {
  Map m;
  for (KeyframeId id = 1; id <= 2; ++id) {
    auto img = std::make_shared<KeyframeImage>();
    img->id = id;
    img->camera = geo::CameraIntrinsics::elbow_camera(64, 48);
    img->rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(10 * id, 20, 30));
    cv::cvtColor(img->rgb, img->grey, cv::COLOR_RGB2GRAY);
    img->features.pixels = {{1, 2}, {3, 4}};
    img->features.normalized = {{0.1, 0.2}, {0.3, 0.4}};
    img->features.descriptors = {Descriptor{1, 2, 3, 4}, Descriptor{5, 6, 7, 8}};
    img->features.octave = {0, 1};
    img->T_world_prior = camera_at({0.01 * id, 0, 0.6});
    Keyframe kf;
    kf.image = img;
    kf.T_world_camera = camera_at({0.01 * id, 0, 0.6});
    kf.point_of = {0, 0};
    m.add_keyframe(kf);
  }
  m.add_point({0.1, 0.2, 0.3}, Descriptor{9, 9, 9, 9}, {{1, 0}, {2, 1}});
  return m;
}

TEST(MapFile, RoundTripsAndRefusesDamageNamingIt) {
  const std::string path = (std::filesystem::temp_directory_path() / "pd_recon_test.map").string();
  const Map m = small_map();
  ASSERT_TRUE(write_map(m, path));
  auto back = read_map(path);
  ASSERT_TRUE(back) << back.error();
  ASSERT_EQ(back->keyframes().size(), 2u);
  ASSERT_EQ(back->points().size(), 1u);
  const auto& p = back->points().begin()->second;
  EXPECT_EQ(p.X, geo::Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(p.observations.size(), 2u);
  EXPECT_EQ(back->keyframe(2)->point_of[1], p.id);
  EXPECT_EQ(back->keyframe(2)->image->rgb.at<cv::Vec3b>(0, 0), cv::Vec3b(20, 20, 30));
  EXPECT_TRUE(back->keyframe(1)->T_world_camera.isApprox(m.keyframe(1)->T_world_camera));

  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto write = [&](const std::string& b) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << b;
  };
  write(bytes.substr(0, bytes.size() - 7));
  auto t = read_map(path);
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().find("truncated"), std::string::npos) << t.error();
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 0x40;
  write(flipped);
  auto c = read_map(path);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().find("CRC"), std::string::npos) << c.error();
  std::string newer = bytes;
  newer[8] = 3;
  write(newer);
  auto v = read_map(path);
  ASSERT_FALSE(v);
  EXPECT_NE(v.error().find("version 3"), std::string::npos) << v.error();
  write("not a map");
  EXPECT_FALSE(read_map(path));
  EXPECT_FALSE(read_map(path + ".missing"));
  std::filesystem::remove(path);
}

// Damage inside a payload whose CRC is made to match: the parser's own checks must catch it.
TEST(MapFile, AConsistentCrcDoesNotMakeAnInconsistentMap) {
  const std::string path = (std::filesystem::temp_directory_path() / "pd_recon_test3.map").string();
  ASSERT_TRUE(write_map(small_map(), path));
  std::ifstream in(path, std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Header 24, image placement 1 (format 2), sequence 8, count 4, then keyframe 1: id 4, time
  // 8, size 8, intrinsics 72, two poses 192, depth 8, feature count 4: its first feature starts
  // at byte 333.
  constexpr size_t kFeature0 = 333, kFeatureBytes = 72, kPointOf = 68;
  auto damaged = [&](size_t at, const void* value, size_t n) {
    std::string b = good;
    std::memcpy(b.data() + at, value, n);
    const uint32_t crc = static_cast<uint32_t>(crc32_z(0L, reinterpret_cast<const Bytef*>(b.data() + 24), b.size() - 24));
    std::memcpy(b.data() + 20, &crc, 4);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << b;
    out.close();
    return read_map(path);
  };
  const uint32_t none = 0, one = 1;
  auto a = damaged(kFeature0 + kPointOf, &none, 4);   // feature 0 forgets the point that lists it
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().find("which is not it"), std::string::npos) << a.error();
  auto b = damaged(kFeature0 + kFeatureBytes + kPointOf, &one, 4);   // feature 1 claims a point that does not list it
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().find("does not list it"), std::string::npos) << b.error();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto c = damaged(kFeature0, &nan, 8);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().find("outside the image"), std::string::npos) << c.error();
  const int32_t huge = 1 << 20;
  auto d = damaged(24 + 1 + 8 + 4 + 4 + 8, &huge, 4);   // the width: the image would be 1M pixels wide
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().find("not plausible"), std::string::npos) << d.error();
  EXPECT_TRUE(damaged(0, good.data(), 0)) << "the helper itself keeps a good file good";
  std::filesystem::remove(path);
}

// A point id near the top of uint32_t loads, and the map's next id after it wraps round to 0,
// the "no point" id (found by reading, after tests/fuzz/map_file_fuzz). Ids up to 2^31 - 1
// load and the map goes on past them; a larger one is refused, naming it.
TEST(MapFile, AnIdTheMapsNextIdWouldWrapPastIsRefused) {
  const std::string path = (std::filesystem::temp_directory_path() / "pd_recon_test_ids.map").string();
  auto with_point_id = [](PointId id) {
    const Map m = small_map();
    std::vector<Keyframe> kfs = m.keyframes();
    std::vector<MapPoint> pts;
    for (const auto& [old, p] : m.points()) pts.push_back(p);
    pts.at(0).id = id;
    kfs.at(0).point_of[0] = id;
    kfs.at(1).point_of[1] = id;
    return Map::restore(kfs, pts, m.last_sequence());
  };
  ASSERT_TRUE(write_map(with_point_id(0x7FFFFFFFu), path));
  auto top = read_map(path);
  ASSERT_TRUE(top) << top.error();
  EXPECT_EQ(top->add_point({0, 0, 1}, Descriptor{}, {}), 0x80000000u);
  ASSERT_TRUE(write_map(with_point_id(0xFFFFFFFEu), path));
  auto wrap = read_map(path);
  ASSERT_FALSE(wrap);
  EXPECT_NE(wrap.error().find("point 0: id 4294967294 is beyond the ids"), std::string::npos) << wrap.error();
  std::filesystem::remove(path);
}

// Format 1 (every image inside, no placement byte) is what earlier builds wrote: it still
// reads. The placement byte of format 2 takes only its two values.
TEST(MapFile, ReadsFormat1AndRefusesAnUnknownImagePlacement) {
  const std::string path = (std::filesystem::temp_directory_path() / "pd_recon_test4.map").string();
  ASSERT_TRUE(write_map(small_map(), path));
  std::ifstream in(path, std::ios::binary);
  const std::string v2((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(v2[24], 1) << "images inside the file";
  auto rewrite = [&](std::string b, uint32_t version) {
    const uint64_t n = b.size() - 24;
    std::memcpy(b.data() + 8, &version, 4);
    std::memcpy(b.data() + 12, &n, 8);
    const uint32_t crc = static_cast<uint32_t>(crc32_z(0L, reinterpret_cast<const Bytef*>(b.data() + 24), n));
    std::memcpy(b.data() + 20, &crc, 4);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << b;
  };
  rewrite(v2.substr(0, 24) + v2.substr(25), 1);
  auto old = read_map(path);
  ASSERT_TRUE(old) << old.error();
  EXPECT_EQ(old->keyframes().size(), 2u);
  EXPECT_EQ(old->keyframe(2)->image->rgb.at<cv::Vec3b>(0, 0), cv::Vec3b(20, 20, 30));
  std::string odd = v2;
  odd[24] = 2;
  rewrite(odd, 2);
  auto bad = read_map(path);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("image placement 2"), std::string::npos) << bad.error();
  std::string stored = v2;
  stored[24] = 0;
  rewrite(stored, 2);
  auto none = read_map(path);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().find("keyframe store, and none was given"), std::string::npos) << none.error();
  std::filesystem::remove(path);
}

TEST(MapFile, AFailedLoadKeepsTheMapAndAGoodOneResetsReaders) {
  const std::string path = (std::filesystem::temp_directory_path() / "pd_recon_test2.map").string();
  ASSERT_TRUE(write_map(small_map(), path));
  ReconConfig config;
  config.tracker.camera = geo::CameraIntrinsics::elbow_camera(64, 48);
  Reconstruction recon(config);
  auto good = recon.load(path);
  ASSERT_TRUE(good) << good.error();
  const auto loaded = recon.snapshot();
  EXPECT_EQ(loaded->keyframes.size(), 2u);
  EXPECT_EQ(loaded->points.size(), 1u);
  auto events = recon.events_since(0);
  ASSERT_TRUE(events);
  ASSERT_FALSE(events->empty());
  EXPECT_EQ(events->front().kind, MapEventKind::MapReset);
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << "PDMAP";
  }
  auto bad = recon.load(path);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find(path), std::string::npos);
  EXPECT_EQ(recon.snapshot(), loaded);   // the same map, not even a new snapshot
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace pd::recon
