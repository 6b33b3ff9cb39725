// The operator display's logic without a window: the late latch's homography, the HUD's
// layout and warnings, the key table, and the alignment task (its residual, its trials, and
// its letter outlines against the mock camera's view of the bench).
#include <gtest/gtest.h>

#include <set>

#include <GLFW/glfw3.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "console/display/alignment_task.h"
#include "console/display/console_keys.h"
#include "console/display/hud.h"
#include "console/display/timewarp.h"
#include "console/sim/alignment_targets.h"
#include "tests/support/bench_scene_test.h"

namespace pd::display {
namespace {

using namespace std::chrono_literals;

geo::Pose pose(const geo::Vec3& t, const geo::Vec3& axis_angle) {
  geo::Pose p = geo::Pose::Identity();
  if (axis_angle.norm() > 0) p.linear() = Eigen::AngleAxisd(axis_angle.norm(), axis_angle.normalized()).toRotationMatrix();
  p.translation() = t;
  return p;
}

// A pinhole (the homography leaves the lens out), its pixel of a camera-frame point.
Eigen::Vector2d pixel(const geo::CameraIntrinsics& c, const Eigen::Vector3d& X) {
  const Eigen::Vector3d x = c.K() * X;
  return x.head<2>() / x.z();
}

TEST(Timewarp, TheSamePoseIsTheIdentity) {
  const auto c = geo::CameraIntrinsics::elbow_camera(640, 480);
  const geo::Pose p = pose({0.1, -0.2, 0.8}, {0.3, 0.1, -0.2});
  EXPECT_TRUE(timewarp_homography(c, p, p, 0.5).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
}

TEST(Timewarp, PointsOnThePlaneLandWhereTheRenderedCameraSawThem) {
  auto c = geo::CameraIntrinsics::elbow_camera(640, 480);
  c.k1 = c.k2 = c.p1 = c.p2 = c.k3 = 0;
  const geo::Pose rendered = pose({0.1, -0.2, 0.8}, {3.0, 0.1, -0.2});
  // The pose the operator moved to in the milliseconds since: 8 mm and 1.5 degrees.
  const geo::Pose shown = rendered * pose({0.005, -0.004, 0.005}, {0.01, -0.02, 0.012});
  const double depth = 0.55;
  const Eigen::Matrix3d H = timewarp_homography(c, rendered, shown, depth);
  for (double u : {40.0, 320.0, 600.0})
    for (double v : {30.0, 240.0, 450.0}) {
      // The point of the plane (depth in front of the shown camera) seen at (u, v).
      const Eigen::Vector3d ray = c.K().inverse() * Eigen::Vector3d(u, v, 1);
      const Eigen::Vector3d X_shown = ray * (depth / ray.z());
      const Eigen::Vector3d X_rendered = rendered.inverse() * (shown * X_shown);
      const Eigen::Vector3d h = H * Eigen::Vector3d(u, v, 1);
      EXPECT_LT((h.head<2>() / h.z() - pixel(c, X_rendered)).norm(), 1e-6) << u << "," << v;
    }
  // Not the identity: the correction is worth pixels here.
  const Eigen::Vector3d h = H * Eigen::Vector3d(320, 240, 1);
  EXPECT_GT((h.head<2>() / h.z() - Eigen::Vector2d(320, 240)).norm(), 5.0);
}

TEST(Timewarp, ARotationAloneDoesNotDependOnTheDepth) {
  const auto c = geo::CameraIntrinsics::elbow_camera(640, 480);
  const geo::Pose rendered = pose({0.1, -0.2, 0.8}, {3.0, 0.1, -0.2});
  const geo::Pose shown = rendered * pose({0, 0, 0}, {0.02, 0.01, -0.03});
  EXPECT_TRUE(timewarp_homography(c, rendered, shown, 0.3).isApprox(timewarp_homography(c, rendered, shown, 3.0), 1e-9));
}

TEST(Hud, ThePanelsNeverCoverTheCentreOfTheView) {
  for (auto [w, h] : {std::pair{640.f, 480.f}, {1280.f, 720.f}, {320.f, 240.f}, {1920.f, 1080.f}, {800.f, 800.f}}) {
    for (float x0 : {0.f, 100.f}) {
      const HudLayout l = hud_layout(x0, 20, w, h);
      const Rect view{x0, 20, w, h};
      for (const Rect& r : {l.banner, l.left, l.right}) {
        EXPECT_FALSE(r.intersects(l.centre)) << w << "x" << h;
        EXPECT_GE(r.x, view.x);
        EXPECT_GE(r.y, view.y);
        EXPECT_LE(r.x + r.w, view.x + view.w);
        EXPECT_LE(r.y + r.h, view.y + view.h);
        EXPECT_GT(r.w * r.h, 0);
      }
      EXPECT_NEAR(l.centre.w, w / 2, 1e-3);
      EXPECT_NEAR(l.centre.x, x0 + w / 4, 1e-3);
      EXPECT_FALSE(l.left.intersects(l.right));
    }
  }
}

HudState healthy() {
  HudState s;
  s.mode = "model";
  s.link_up = true;
  s.rtt_ms = 302;
  s.has_view = true;
  s.view_age_ms = 180;
  s.arm_known = true;
  s.arm_lifecycle = "active";
  s.arm_powered = true;
  return s;
}

TEST(Hud, AHealthyRigShowsNoBannerAndTheLinesNameTheModeAndTheDelay) {
  const HudState s = healthy();
  EXPECT_TRUE(hud_warnings(s, {}).empty());
  const auto lines = hud_lines(s, {});
  EXPECT_NE(std::find(lines.begin(), lines.end(), "MODE model"), lines.end());
  EXPECT_NE(std::find(lines.begin(), lines.end(), "delay (rtt) 302 ms"), lines.end());
  EXPECT_NE(std::find(lines.begin(), lines.end(), "frame age 180 ms"), lines.end());
}

TEST(Hud, TheBannerWarnsOfAFaultAnOldViewALostLinkAndTheRawVideo) {
  HudState s = healthy();
  s.view_age_ms = 1500;
  auto w = hud_warnings(s, {1000});
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("VIEW IS OLD: 1500 ms"), std::string::npos);
  EXPECT_TRUE(hud_warnings(s, {2000}).empty()) << "the bound is the caller's";
  s.arm_lifecycle = "fault";
  s.arm_fault = "joint 3 position error";
  s.link_up = false;
  s.raw_delayed = true;
  w = hud_warnings(s, {1000});
  ASSERT_EQ(w.size(), 4u);
  EXPECT_EQ(w[0], "ARM FAULT: joint 3 position error") << "the worst first";
  EXPECT_NE(w[1].find("LINK DOWN"), std::string::npos);
  EXPECT_NE(w[3].find("RAW DELAYED"), std::string::npos);
  s = healthy();
  s.arm_powered = false;
  w = hud_warnings(s, {});
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0], "ARM HAS NO MOTOR POWER");
  s = healthy();
  s.view_age_ms = -1;   // video, but the clocks are not synced yet: no age to judge
  EXPECT_TRUE(hud_warnings(s, {}).empty());
  const auto lines = hud_lines(s, {});
  EXPECT_NE(std::find(lines.begin(), lines.end(), "frame age n/a (clocks not synced yet)"), lines.end());
  s.has_view = false;
  EXPECT_EQ(hud_warnings(s, {}), std::vector<std::string>{"NO VIDEO YET"});
}

TEST(ConsoleKeys, EveryActionHasAKeyAndNoKeyDoesTwoThings) {
  std::set<int> keys;
  std::set<ConsoleAction> actions;
  for (const auto& b : key_bindings()) {
    EXPECT_TRUE(keys.insert(b.key).second) << "key " << b.key << " bound twice";
    actions.insert(b.action);
  }
  EXPECT_EQ(actions.size(), size_t(ConsoleAction::Quit) + 1) << "an action without a key";
  EXPECT_EQ(action_for_key(GLFW_KEY_5), ConsoleAction::ModeRawDelayed);
  EXPECT_EQ(action_for_key(GLFW_KEY_F12), ConsoleAction::Screenshot);
  EXPECT_FALSE(action_for_key(GLFW_KEY_Q));
  EXPECT_NE(key_help().find("raw delayed video"), std::string::npos);
}

TEST(AlignmentResidual, IsZeroAtTheTargetAndInTheTargetsFrame) {
  const geo::Pose target = pose({0.2, 0.1, 0.5}, {3.0, 0.2, 0.1});
  EXPECT_LT(alignment_residual(target, target).norm(), 1e-12);
  const Residual r = alignment_residual(target, target * pose({0.01, -0.02, 0.003}, {0, 0, 0.05}));
  EXPECT_TRUE(r.head<3>().isApprox(Eigen::Vector3d(0.01, -0.02, 0.003), 1e-12));
  EXPECT_TRUE(r.tail<3>().isApprox(Eigen::Vector3d(0, 0, 0.05), 1e-12));
}

TEST(AlignmentTask, ATrialEndsWhenTheCameraHasStayedWithinToleranceForTheHoldTime) {
  const geo::Pose a = pose({0, 0, 0.5}, {3.1, 0, 0}), b = pose({0.3, 0, 0.5}, {3.1, 0, 0});
  AlignmentTask task({{'A', a, {}}, {'B', b, {}}}, {0.01, 0.035, 0.5});
  TimePoint t{};
  EXPECT_FALSE(task.update(t, a, a, "model")) << "no trial running";
  task.start_next(t);
  ASSERT_NE(task.active(), nullptr);
  EXPECT_EQ(task.active()->letter, 'A');
  const geo::Pose near = a * pose({0.004, 0, 0}, {0, 0.01, 0});
  const geo::Pose far = a * pose({0.05, 0, 0}, {0, 0, 0});
  EXPECT_FALSE(task.update(t += 100ms, far, far, "model"));
  EXPECT_FALSE(task.update(t += 100ms, near, near, "model"));   // within from 0.2 s
  EXPECT_TRUE(task.within());
  EXPECT_FALSE(task.update(t += 300ms, near, near, "model"));
  EXPECT_FALSE(task.update(t += 100ms, far, far, "model")) << "left the tolerance before the hold time";
  EXPECT_FALSE(task.within());
  EXPECT_FALSE(task.update(t += 100ms, near, near, "plane"));   // within again from 0.7 s
  EXPECT_FALSE(task.update(t += 400ms, near, near, "model"));
  const auto done = task.update(t += 100ms, near, near, "model");   // 0.5 s within at 1.2 s
  ASSERT_TRUE(done);
  EXPECT_TRUE((*done)["aligned"].get<bool>());
  EXPECT_EQ((*done)["letter"], "A");
  EXPECT_NEAR((*done)["time_to_align_s"].get<double>(), 0.7, 1e-9);
  EXPECT_NEAR((*done)["duration_s"].get<double>(), 1.2, 1e-9);
  EXPECT_EQ((*done)["samples"].size(), 7u);
  EXPECT_EQ((*done)["samples"][4][13], "plane");
  EXPECT_NEAR((*done)["final_residual"]["position_m"].get<double>(), 0.004, 1e-9);
  EXPECT_EQ(task.active(), nullptr);

  // The next letter; starting another abandons it, unaligned.
  task.start_next(t);
  EXPECT_EQ(task.active()->letter, 'B');
  task.start_next(t += 1s);
  const auto abandoned = task.update(t, b, b, "model");
  ASSERT_TRUE(abandoned);
  EXPECT_FALSE((*abandoned)["aligned"].get<bool>());
  EXPECT_EQ((*abandoned)["letter"], "B");
  EXPECT_TRUE((*abandoned)["time_to_align_s"].is_null());
  EXPECT_EQ(task.active()->letter, 'A') << "the letters come round again";
  task.abort(t);
  EXPECT_TRUE(task.update(t, a, a, "model"));
  EXPECT_EQ(task.active(), nullptr);
}

TEST(AlignmentTask, ACommandedPoseAloneDoesNotAlign) {
  const geo::Pose a = pose({0, 0, 0.5}, {3.1, 0, 0});
  AlignmentTask task({{'A', a, {}}}, {0.01, 0.035, 0.5});
  TimePoint t{};
  task.start_next(t);
  // The operator commands the target, but the camera is still 5 cm off, then no frame at all.
  const geo::Pose lagging = a * pose({0.05, 0, 0}, {0, 0, 0});
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(task.update(t += 100ms, a, lagging, "model"));
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(task.update(t += 100ms, a, std::nullopt, "model"));
  EXPECT_FALSE(task.within());
  EXPECT_NEAR(task.last_commanded_residual().norm(), 0.0, 1e-12);
  task.abort(t);
  const auto r = task.update(t, a, std::nullopt, "model");
  ASSERT_TRUE(r);
  EXPECT_FALSE((*r)["aligned"].get<bool>());
  EXPECT_NEAR((*r)["final_residual"]["position_m"].get<double>(), 0.05, 1e-9) << "the camera's, as last seen";
  EXPECT_NEAR((*r)["final_commanded_residual"]["position_m"].get<double>(), 0.0, 1e-9);
  EXPECT_TRUE((*r)["samples"][15][7].is_null()) << "no camera pose: no camera residual";
}

using AlignmentTargets = test::BenchSceneTest<640, 480>;

// How well the outline (filled, even-odd: the letter's holes stay open) covers the letter's
// ink in `view`: intersection over union, near the outline.
double ink_overlap(const std::vector<std::vector<Eigen::Vector2d>>& outline, const cv::Mat& view) {
  std::vector<std::vector<cv::Point>> polys;
  for (const auto& line : outline) {
    polys.emplace_back();
    for (const auto& p : line) polys.back().emplace_back(int(std::lround(p.x())), int(std::lround(p.y())));
  }
  cv::Mat filled = cv::Mat::zeros(view.size(), CV_8U);
  cv::fillPoly(filled, polys, 255);
  cv::Rect near = cv::boundingRect(filled);
  near = (near + cv::Size(20, 20) - cv::Point(10, 10)) & cv::Rect(0, 0, view.cols, view.rows);
  cv::Mat grey;
  cv::cvtColor(view, grey, cv::COLOR_RGB2GRAY);
  const cv::Mat ink = grey(near) < 110, shape = filled(near) > 0;
  return double(cv::countNonZero(ink & shape)) / std::max(1, cv::countNonZero(ink | shape));
}

TEST_F(AlignmentTargets, EachLettersOutlineLiesOnTheLetterSeenFromItsTargetPose) {
  const auto targets = sim::alignment_targets(*scene_);
  ASSERT_EQ(targets.size(), 4u);
  std::string letters;
  for (size_t i = 0; i < targets.size(); ++i) {
    const auto& t = targets[i];
    letters += t.letter;
    ASSERT_FALSE(t.outline.empty()) << t.letter;
    const auto outline = outline_in_view(t, camera_);
    size_t points = 0;
    for (const auto& l : outline) points += l.size();
    EXPECT_GT(points, 20u) << t.letter;
    const cv::Mat aligned = render(t.T_world_camera);
    const double at = ink_overlap(outline, aligned);
    if (std::getenv("PD_DEBUG_OUTLINE")) {
      cv::Mat dbg = aligned.clone();
      for (const auto& l : outline)
        for (const auto& p : l) dbg.at<cv::Vec3b>(int(p.y()), int(p.x())) = cv::Vec3b(0, 0, 255);
      cv::imwrite(std::string("/tmp/outline_") + t.letter + ".png", dbg);
    }
    // The letter is some 30 px tall here and blurred by the lens: its strokes are a few pixels
    // wide, so half the ink and the outline's shape agree (0.48-0.62 measured).
    EXPECT_GT(at, 0.4) << t.letter << ": the outline against the view from its pose";
    // From 1 cm aside the same outline misses the letter: the check can tell.
    const cv::Mat aside = render(t.T_world_camera * pose({0.007, 0.007, 0}, {0, 0, 0}));
    const double off = ink_overlap(outline, aside);
    EXPECT_LT(off, at / 2) << t.letter;   // 0.05-0.12 measured
    std::printf("%c: ink overlap %.2f aligned, %.2f from 1 cm aside\n", t.letter, at, off);
  }
  EXPECT_EQ(letters, "ABCD");
}

}  // namespace
}  // namespace pd::display
