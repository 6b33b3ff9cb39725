// The simulated camera at the buffer level, through the camera driver and the reconnecting
// connection: every pixel format it sends decodes to the rendered view; dropped frames,
// corrupt MJPEG and stalls are counted; an unplugged camera is reported once and reopened.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/render/egl_context.h"
#include "drivers/camera/camera_connection.h"
#include "drivers/camera/camera_driver.h"
#include "mocks/camera/sim_camera_source.h"
#include "mocks/scene/scene_renderer.h"
#include "tests/support/bench_scene_test.h"

namespace pd {
namespace {

using drivers::PixelFormat;

class CameraMockTest : public test::BenchSceneTest<320, 240> {
 protected:
  static geo::Pose home() { return geo::look_at({0.0, 0.0, 0.85}, {0.0, 0.0, 0.0}, {0.0, -1.0, 0.0}); }
  static cv::Mat as_mat(const drivers::Image& i) {
    return cv::Mat(i.height, i.width, CV_8UC3, const_cast<uint8_t*>(i.pixels.data())).clone();
  }
  // Frames over `ms` of simulated time, and the errors.
  std::vector<drivers::Frame> run(SimClock& clock, drivers::CameraDriver& cam, int ms, std::vector<std::string>* errors = nullptr) {
    std::vector<drivers::Frame> out;
    for (int k = 0; k < ms; ++k) {
      clock.advance_to(clock.now() + std::chrono::milliseconds(1));
      auto f = cam.next(std::chrono::milliseconds(0));
      if (!f) {
        if (errors) errors->push_back(f.error());
        continue;
      }
      if (*f) out.push_back(std::move(**f));
    }
    return out;
  }
};

TEST_F(CameraMockTest, EveryFormatDecodesToTheRenderedView) {
  cv::Mat truth;
  ASSERT_TRUE(renderer_->render(home(), truth));
  for (PixelFormat f : {PixelFormat::Rgb24, PixelFormat::Grey, PixelFormat::Yuyv, PixelFormat::Mjpeg}) {
    SimClock clock;
    mocks::SimCameraConfig cfg;
    cfg.noise_sigma = 0;
    cfg.format = f;
    mocks::SimCameraSource src(clock, *renderer_, [] { return home(); }, cfg);
    drivers::CameraDriver cam(src, 0);
    auto frames = run(clock, cam, 100);
    ASSERT_GE(frames.size(), 3u) << static_cast<int>(f);
    cv::Mat got = as_mat(frames.back().image), want = truth;
    if (f == PixelFormat::Grey) {
      cv::cvtColor(truth, want, cv::COLOR_RGB2GRAY);
      cv::cvtColor(want, want, cv::COLOR_GRAY2RGB);
    }
    const double psnr = cv::PSNR(got, want);
    EXPECT_GT(psnr, f == PixelFormat::Rgb24 || f == PixelFormat::Grey ? 45.0 : 28.0) << static_cast<int>(f);
    EXPECT_EQ(cam.counters().bad_buffers, 0u);
  }
}

TEST_F(CameraMockTest, DroppedCorruptAndStalledFramesAreCounted) {
  SimClock clock;
  mocks::SimCameraConfig cfg;
  cfg.format = PixelFormat::Mjpeg;
  mocks::SimCameraSource src(clock, *renderer_, [] { return home(); }, cfg);
  src.drop_every(5);
  src.corrupt_every(7);
  drivers::CameraDriver cam(src, 0);
  std::vector<std::string> errors;
  auto frames = run(clock, cam, 1000, &errors);   // 30 frames due
  EXPECT_GE(cam.counters().dropped, 5u);
  EXPECT_GE(cam.counters().bad_buffers, 3u);
  EXPECT_EQ(errors.size(), cam.counters().bad_buffers);
  EXPECT_GE(frames.size(), 18u);
  const uint64_t dropped = cam.counters().dropped;
  src.drop_every(0);
  src.corrupt_every(0);
  src.stall_until(clock.now() + std::chrono::milliseconds(500));
  auto during = run(clock, cam, 490);
  EXPECT_TRUE(during.empty());
  auto after = run(clock, cam, 200);
  EXPECT_FALSE(after.empty());
  EXPECT_GE(cam.counters().dropped - dropped, 13u);   // the stall's frames show as a gap
}

TEST_F(CameraMockTest, AnUnpluggedCameraIsReportedOnceAndReopened) {
  SimClock clock;
  mocks::SimCameraSource device(clock, *renderer_, [] { return home(); }, {});
  drivers::CameraConnection connection([&] { return device.open(); }, "sim-camera", clock, std::chrono::milliseconds(200));
  drivers::CameraDriver cam(connection, 0);
  EXPECT_GE(run(clock, cam, 300).size(), 8u);
  EXPECT_EQ(connection.state(), drivers::CameraLinkState::connected);
  device.unplug();
  std::vector<std::string> errors;
  EXPECT_TRUE(run(clock, cam, 400, &errors).empty());
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("disconnected"), std::string::npos) << errors[0];
  EXPECT_EQ(connection.state(), drivers::CameraLinkState::disconnected);
  device.plug();
  auto back = run(clock, cam, 500, &errors);
  EXPECT_GE(back.size(), 8u);
  EXPECT_EQ(errors.size(), 1u);
  EXPECT_EQ(connection.counters().connects, 2u);
  EXPECT_EQ(connection.counters().disconnects, 1u);
  EXPECT_EQ(cam.counters().sequence_resets, 1u);   // the device counts from zero again
}

}  // namespace
}  // namespace pd
