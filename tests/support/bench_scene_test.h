#pragma once
// A test suite's headless GL context, the synthetic work bench and the mock camera's
// renderer for it through the elbow camera's lens at W x H, set up once per suite.
#include <gtest/gtest.h>

#include <memory>

#include <opencv2/core.hpp>

#include "core/render/egl_context.h"
#include "mocks/scene/scene_renderer.h"

namespace pd::test {

template <int W, int H>
class BenchSceneTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto gl = render::EglContext::create_headless();
    ASSERT_TRUE(gl) << gl.error();
    gl_ = std::move(*gl);
    scene_ = std::make_unique<mocks::SyntheticScene>(mocks::SyntheticScene::workbench());
    camera_ = geo::CameraIntrinsics::elbow_camera(W, H);
    auto r = mocks::SceneRenderer::create(*scene_, camera_);
    ASSERT_TRUE(r) << r.error();
    renderer_ = std::move(*r);
  }
  static void TearDownTestSuite() {
    renderer_.reset();
    scene_.reset();
    gl_.reset();
  }
  // The mock camera's view from `pose`.
  static cv::Mat render(const geo::Pose& pose) {
    cv::Mat out;
    auto r = renderer_->render(pose, out);
    EXPECT_TRUE(r) << r.error();
    return out;
  }
  static inline std::unique_ptr<render::EglContext> gl_;
  static inline std::unique_ptr<mocks::SyntheticScene> scene_;
  static inline geo::CameraIntrinsics camera_;
  static inline std::unique_ptr<mocks::SceneRenderer> renderer_;
};

}  // namespace pd::test
