#pragma once
// A real lens on the GPU. Scenes are rendered through a pinhole over a field of view a little
// wider than the lens sees (`PinholeFrame`), then resampled per output pixel through the lens
// distortion (`LensPass`), so the result is what the camera would capture. Needs a current GL
// context.
#include <expected>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/camera_model.h"
#include "core/geometry/pose.h"
#include "core/render/gl_program.h"
#include "core/render/offscreen_target.h"

namespace pd::render {

// The undistorted normalized coordinates every pixel of `camera` sees, as a pinhole image
// with at least the lens's central sampling density.
struct PinholeFrame {
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;
  int width = 0, height = 0;
  static PinholeFrame covering(const geo::CameraIntrinsics& camera);
};

// GL's view-projection for a camera at T_world_camera (x right, y down, z forward) over
// `frame`, with depth from `near` to `far` metres.
Eigen::Matrix4f view_projection(const geo::Pose& T_world_camera, const PinholeFrame& frame, double near, double far);
// Eye depth (metres) back from a depth-buffer value of that projection.
inline double eye_depth(double depth01, double near, double far) {
  return 2.0 * near * far / (far + near - (2.0 * depth01 - 1.0) * (far - near));
}

class LensPass {
 public:
  static std::expected<std::unique_ptr<LensPass>, std::string> create(const geo::CameraIntrinsics& camera);
  ~LensPass();
  const PinholeFrame& frame() const { return frame_; }
  const geo::CameraIntrinsics& camera() const { return camera_; }
  // Resamples `pinhole` (a texture over frame()) through the lens into the output target.
  std::expected<void, std::string> apply(GLuint pinhole);
  // The last output, top row first: RGB, or RGBA with the pinhole image's alpha.
  void read_rgb(std::vector<uint8_t>& out) const { output_.read_rgb(out); }
  void read_rgba(std::vector<uint8_t>& out) const { output_.read_rgba(out); }

 private:
  LensPass(geo::CameraIntrinsics camera, PinholeFrame frame, GlProgram program, OffscreenTarget output);
  geo::CameraIntrinsics camera_;
  PinholeFrame frame_;
  GlProgram program_;
  OffscreenTarget output_;
  GLuint vao_ = 0, lut_ = 0;
};

}  // namespace pd::render
