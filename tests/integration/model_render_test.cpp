// Model-based prediction: keyframes ranked by the paper's distance on hand-made poses, and
// the true bench mesh textured from keyframes the mock camera took (raw, distorted) against
// the mock camera's own view from a pose between them.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>

#include "core/predict/image_quality.h"
#include "core/predict/keyframe_ranking.h"
#include "core/predict/model_renderer.h"
#include "core/render/egl_context.h"
#include "mocks/scene/scene_renderer.h"
#include "tests/support/bench_scene_test.h"

namespace pd::predict {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

geo::Pose looking_down_from(const geo::Vec3& eye, const geo::Vec3& target) { return geo::look_at(eye, target, {0, -1, 0}); }

TEST(KeyframeRanking, ByCentreAngleAndWhereThePrincipalRaysMeetTheScene) {
  const geo::Pose desired = looking_down_from({0, 0, 0.8}, {0, 0, 0});
  const std::vector<geo::Pose> kf{
      looking_down_from({0.10, 0, 0.8}, {0.10, 0, 0}),   // 0: 10 cm aside, parallel
      looking_down_from({0.02, 0, 0.8}, {0.02, 0, 0}),   // 1: 2 cm aside, parallel: closest
      looking_down_from({0.10, 0, 0.8}, {0, 0, 0}),      // 2: 10 cm aside, aimed at the same spot
      looking_down_from({0, 0, 0.8}, {0, 0, 0}) * geo::Pose(Eigen::AngleAxisd(170 * kDeg, geo::Vec3::UnitX())),   // 3: looking up
      looking_down_from({0, 0, 0.4}, {0, 0, 0}),         // 4: half way down the same ray
  };
  const double depth = 0.8;
  // Same centre gap: aiming at the same spot beats looking parallel (the plane hits agree).
  EXPECT_LT(keyframe_distance(desired, kf[2], depth), keyframe_distance(desired, kf[0], depth));
  EXPECT_TRUE(std::isinf(keyframe_distance(desired, kf[3], depth)));
  EXPECT_NEAR(keyframe_distance(desired, kf[4], depth), 0.4, 1e-9);   // centres only: same ray, same hit
  EXPECT_NEAR(keyframe_distance(desired, desired, depth), 0.0, 1e-12);
  const auto order = closest_keyframes(desired, kf, 3, depth);
  ASSERT_EQ(order.size(), 3u);
  EXPECT_EQ(order[0], 1u);
  EXPECT_EQ(order[1], 2u);
  EXPECT_EQ(closest_keyframes(desired, kf, 10, depth).size(), 4u);   // never the one looking away
  // Weights in config: centres only make the parallel and the aimed keyframe tie.
  KeyframeDistanceWeights centres{1.0, 0.0, 0.0, 1.4};
  EXPECT_NEAR(keyframe_distance(desired, kf[0], depth, centres), keyframe_distance(desired, kf[2], depth, centres), 1e-12);
}

class ModelRenderTest : public test::BenchSceneTest<640, 480> {
 protected:
  static ModelKeyframe keyframe(uint32_t id, const geo::Pose& pose) { return {id, render(pose), camera_, pose}; }
  // PSNR over the masked pixels only.
  static double psnr_where(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
    cv::Mat d;
    cv::absdiff(a, b, d);
    d.convertTo(d, CV_64F);
    cv::Mat squared = d.mul(d);
    squared.setTo(0, mask == 0);
    const cv::Scalar sq = cv::sum(squared);
    const double n = 3.0 * cv::countNonZero(mask);
    return 10.0 * std::log10(255.0 * 255.0 / ((sq[0] + sq[1] + sq[2]) / n));
  }
};

TEST_F(ModelRenderTest, KeyframesProjectedThroughTheirLensReproduceTheTrueView) {
  ASSERT_NE(camera_.k1, 0.0);   // distortion on
  const geo::Vec3 target(0.0, 0.0, 0.0);
  std::vector<ModelKeyframe> kfs;
  uint32_t id = 1;
  for (double yaw : {-20.0, 0.0, 20.0})
    for (double dx : {-0.06, 0.06})
      kfs.push_back(keyframe(id++, looking_down_from(target + geo::rot_z(yaw * kDeg) * geo::Vec3(dx, -0.12, 0.62), target)));
  const geo::Pose desired = looking_down_from(target + geo::Vec3(0.015, -0.10, 0.60), target + geo::Vec3(0.01, 0.01, 0));
  auto renderer = ModelRenderer::create(camera_);
  ASSERT_TRUE(renderer) << renderer.error();
  const auto mesh = scene_->surface_mesh(0.05);
  ASSERT_TRUE((*renderer)->set_mesh(mesh.vertices, mesh.triangles));
  std::vector<geo::Pose> poses;
  for (const auto& k : kfs) poses.push_back(k.T_world_camera);
  std::vector<const ModelKeyframe*> chosen;
  for (size_t i : closest_keyframes(desired, poses, 4, 0.6)) chosen.push_back(&kfs[i]);
  ASSERT_EQ(chosen.size(), 4u);
  cv::Mat view, covered;
  auto stats = (*renderer)->render(desired, chosen, view, &covered);
  ASSERT_TRUE(stats) << stats.error();
  EXPECT_EQ(stats->keyframes, 4);
  EXPECT_EQ(stats->uploads, 4);
  EXPECT_EQ(stats->depth_passes, 4);
  EXPECT_GT(stats->coverage, 0.95);
  const cv::Mat truth = render(desired);
  const double psnr = psnr_where(view, truth, covered);
  EXPECT_GT(psnr, 30.0) << "textured view against the truth";
  RecordProperty("psnr_db", std::to_string(psnr));
  // The delayed frame alone, unwarped, is far worse: the test is not trivially passed.
  EXPECT_LT(psnr_db(kfs[0].rgb, truth) + 8, psnr);
  // Again from resident keyframes: nothing uploaded or redone.
  stats = (*renderer)->render(desired, chosen, view, &covered);
  ASSERT_TRUE(stats);
  EXPECT_EQ(stats->uploads, 0);
  EXPECT_EQ(stats->depth_passes, 0);
}

TEST_F(ModelRenderTest, SurfacesHiddenFromAKeyframeAreNotTexturedFromIt) {
  // One keyframe, low and oblique: the far sides of the raised parts are hidden from it. A
  // view from the other side must leave them uncovered rather than paint them with what lies
  // in front of them; without the depth pre-pass it does paint them, and is worse for it.
  const geo::Vec3 target(0.0, 0.0, 0.0);
  const ModelKeyframe low = keyframe(1, looking_down_from({0.0, -0.45, 0.25}, target));
  const geo::Pose desired = looking_down_from({0.0, 0.30, 0.45}, target);
  const cv::Mat truth = render(desired);
  const auto mesh = scene_->surface_mesh(0.05);
  struct Result {
    double psnr, coverage;
  };
  auto run = [&](bool visibility) {
    ModelRenderConfig config;
    config.visibility = visibility;
    auto renderer = ModelRenderer::create(camera_, config);
    EXPECT_TRUE(renderer) << renderer.error();
    EXPECT_TRUE((*renderer)->set_mesh(mesh.vertices, mesh.triangles));
    cv::Mat view, covered;
    auto stats = (*renderer)->render(desired, {&low}, view, &covered);
    EXPECT_TRUE(stats) << stats.error();
    return Result{psnr_where(view, truth, covered), stats->coverage};
  };
  const Result with = run(true), without = run(false);
  RecordProperty("psnr_with_visibility", std::to_string(with.psnr));
  RecordProperty("psnr_without_visibility", std::to_string(without.psnr));
  EXPECT_LT(with.coverage, without.coverage - 0.01);
  EXPECT_GT(with.psnr, without.psnr + 1.0) << with.psnr << " dB with the depth test, " << without.psnr << " without";
}

TEST_F(ModelRenderTest, TextureMemoryEvictsTheKeyframeFarthestFromTheViewAndRefusesMisfits) {
  ModelRenderConfig config;
  config.texture_slots = 2;
  auto renderer = ModelRenderer::create(camera_, config);
  ASSERT_TRUE(renderer) << renderer.error();
  const auto mesh = scene_->surface_mesh(0.1);
  ASSERT_TRUE((*renderer)->set_mesh(mesh.vertices, mesh.triangles));
  const ModelKeyframe a = keyframe(1, looking_down_from({0.05, -0.1, 0.6}, {0, 0, 0}));
  const ModelKeyframe b = keyframe(2, looking_down_from({-0.15, -0.1, 0.6}, {0, 0, 0}));
  const ModelKeyframe c = keyframe(3, looking_down_from({0.08, -0.12, 0.6}, {0, 0, 0}));
  cv::Mat view;
  ASSERT_TRUE((*renderer)->render(looking_down_from({0, -0.1, 0.6}, {0, 0, 0}), {&a}, view));
  ASSERT_TRUE((*renderer)->render(looking_down_from({0, -0.1, 0.6}, {0, 0, 0}), {&b}, view));
  // Near a and c: b goes, though a was used longer ago.
  auto s = (*renderer)->render(looking_down_from({0.07, -0.1, 0.6}, {0, 0, 0}), {&c}, view);
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(s->uploads, 1);
  auto resident = (*renderer)->resident();
  std::sort(resident.begin(), resident.end());
  EXPECT_EQ(resident, (std::vector<uint32_t>{1, 3}));
  const geo::Pose desired = looking_down_from({0, -0.1, 0.6}, {0, 0, 0});
  ModelKeyframe small = c;
  small.id = 4;
  small.intrinsics = camera_.scaled_to(320, 240);
  cv::resize(c.rgb, small.rgb, {320, 240});
  auto refused = (*renderer)->render(desired, {&small}, view);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find("keyframe 4"), std::string::npos) << refused.error();
  EXPECT_FALSE((*renderer)->set_mesh(mesh.vertices, {{0, 1, static_cast<uint32_t>(mesh.vertices.size())}}));
}

}  // namespace
}  // namespace pd::predict
