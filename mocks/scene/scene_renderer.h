#pragma once
// Renders the synthetic scene through a real lens with OpenGL ES 3 (headless EGL): a pinhole
// pass over a slightly wider field of view, then a pass that applies the lens distortion per
// output pixel. Needs a current GL context (render::EglContext).
#include <expected>
#include <memory>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "core/geometry/camera_model.h"
#include "core/geometry/pose.h"
#include "core/render/gl_program.h"
#include "core/render/lens_camera.h"
#include "core/render/offscreen_target.h"
#include "mocks/scene/synthetic_scene.h"

namespace pd::mocks {

class SceneRenderer {
 public:
  static std::expected<std::unique_ptr<SceneRenderer>, std::string> create(const SyntheticScene& scene,
                                                                           const geo::CameraIntrinsics& camera);
  ~SceneRenderer();
  // The view from T_world_camera as the camera would capture it (distorted, noise-free), RGB.
  std::expected<void, std::string> render(const geo::Pose& T_world_camera, cv::Mat& out_rgb);
  const geo::CameraIntrinsics& camera() const { return camera_; }
  // Optical blur of the simulated lens, Gaussian sigma in pixels.
  void set_blur(double sigma_px) { blur_sigma_px_ = sigma_px; }

 private:
  struct Batch {
    GLuint texture;
    GLint first;
    GLsizei count;
  };
  SceneRenderer(geo::CameraIntrinsics camera, render::GlProgram scene, std::unique_ptr<render::LensPass> lens,
                render::OffscreenTarget pinhole);
  geo::CameraIntrinsics camera_;
  render::GlProgram scene_program_;
  std::unique_ptr<render::LensPass> lens_;
  render::OffscreenTarget pinhole_;
  GLuint vao_ = 0, vbo_ = 0;
  std::vector<GLuint> textures_;
  std::vector<Batch> batches_;
  std::vector<uint8_t> readback_;
  double blur_sigma_px_ = 0.7;
};

}  // namespace pd::mocks
