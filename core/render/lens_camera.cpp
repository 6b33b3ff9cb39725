#include "core/render/lens_camera.h"

#include <algorithm>
#include <cmath>

namespace pd::render {
namespace {

const char* kLensVs = R"(#version 300 es
void main() {
  vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
  gl_Position = vec4(p, 0.0, 1.0);
})";

// Per output pixel: the undistorted ray from the look-up table, then the pinhole image there.
const char* kLensFs = R"(#version 300 es
precision highp float;
uniform highp sampler2D rays;
uniform sampler2D pinhole;
uniform vec4 bounds;   // xmin, xmax, ymin, ymax of undistorted normalized coordinates
out vec4 colour;
void main() {
  vec2 xu = texelFetch(rays, ivec2(gl_FragCoord.xy), 0).xy;
  vec2 st = vec2((xu.x - bounds.x) / (bounds.y - bounds.x), (bounds.w - xu.y) / (bounds.w - bounds.z));
  colour = texture(pinhole, st);
})";

// Undistorted rays of every pixel, rows in GL order (bottom first).
std::vector<float> pixel_rays(const geo::CameraIntrinsics& cam) {
  std::vector<float> rays(static_cast<size_t>(cam.width) * cam.height * 2);
  for (int gy = 0; gy < cam.height; ++gy) {
    const int row = cam.height - 1 - gy;
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector2d xu = geo::pixel_to_normalized(cam, {double(x), double(row)});
      rays[2 * (static_cast<size_t>(gy) * cam.width + x)] = static_cast<float>(xu.x());
      rays[2 * (static_cast<size_t>(gy) * cam.width + x) + 1] = static_cast<float>(xu.y());
    }
  }
  return rays;
}

}  // namespace

PinholeFrame PinholeFrame::covering(const geo::CameraIntrinsics& cam) {
  PinholeFrame f{1e9, -1e9, 1e9, -1e9, 0, 0};
  auto extend = [&](double x, double y) {
    const Eigen::Vector2d xu = geo::pixel_to_normalized(cam, {x, y});
    f.xmin = std::min(f.xmin, xu.x()), f.xmax = std::max(f.xmax, xu.x());
    f.ymin = std::min(f.ymin, xu.y()), f.ymax = std::max(f.ymax, xu.y());
  };
  // The border holds the extremes for radial-tangential lenses of real cameras.
  for (int x = 0; x < cam.width; ++x) extend(x, 0), extend(x, cam.height - 1);
  for (int y = 0; y < cam.height; ++y) extend(0, y), extend(cam.width - 1, y);
  // A little margin for bilinear sampling at the edges.
  const double mx = 2.0 / cam.fx, my = 2.0 / cam.fy;
  f.xmin -= mx, f.xmax += mx, f.ymin -= my, f.ymax += my;
  f.width = static_cast<int>(std::ceil((f.xmax - f.xmin) * cam.fx));
  f.height = static_cast<int>(std::ceil((f.ymax - f.ymin) * cam.fy));
  return f;
}

Eigen::Matrix4f view_projection(const geo::Pose& T_world_camera, const PinholeFrame& fr, double n, double f) {
  // Camera coordinates (x right, y down, z forward) to GL eye coordinates (y up, -z forward).
  Eigen::Matrix4d flip = Eigen::Matrix4d::Identity();
  flip(1, 1) = -1;
  flip(2, 2) = -1;
  const Eigen::Matrix4d view = flip * T_world_camera.inverse().matrix();
  const double l = fr.xmin * n, r = fr.xmax * n, b = -fr.ymax * n, t = -fr.ymin * n;
  Eigen::Matrix4d proj = Eigen::Matrix4d::Zero();
  proj(0, 0) = 2 * n / (r - l);
  proj(0, 2) = (r + l) / (r - l);
  proj(1, 1) = 2 * n / (t - b);
  proj(1, 2) = (t + b) / (t - b);
  proj(2, 2) = -(f + n) / (f - n);
  proj(2, 3) = -2 * f * n / (f - n);
  proj(3, 2) = -1;
  return (proj * view).cast<float>();
}

LensPass::LensPass(geo::CameraIntrinsics camera, PinholeFrame frame, GlProgram program, OffscreenTarget output)
    : camera_(camera), frame_(frame), program_(std::move(program)), output_(std::move(output)) {}

LensPass::~LensPass() {
  if (lut_) glDeleteTextures(1, &lut_);
  if (vao_) glDeleteVertexArrays(1, &vao_);
}

std::expected<std::unique_ptr<LensPass>, std::string> LensPass::create(const geo::CameraIntrinsics& cam) {
  auto program = GlProgram::build(kLensVs, kLensFs);
  if (!program) return std::unexpected("lens shader: " + program.error());
  auto output = OffscreenTarget::create(cam.width, cam.height, false);
  if (!output) return std::unexpected(output.error());
  auto p = std::unique_ptr<LensPass>(new LensPass(cam, PinholeFrame::covering(cam), std::move(*program), std::move(*output)));
  const std::vector<float> rays = pixel_rays(cam);
  glGenTextures(1, &p->lut_);
  glBindTexture(GL_TEXTURE_2D, p->lut_);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RG32F, cam.width, cam.height, 0, GL_RG, GL_FLOAT, rays.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glGenVertexArrays(1, &p->vao_);
  if (auto e = check_gl("lens pass upload"); !e) return std::unexpected(e.error());
  return p;
}

std::expected<void, std::string> LensPass::apply(GLuint pinhole) {
  output_.bind();
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  glUseProgram(program_.id());
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, lut_);
  glUniform1i(program_.uniform("rays"), 0);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, pinhole);
  glUniform1i(program_.uniform("pinhole"), 1);
  glUniform4f(program_.uniform("bounds"), float(frame_.xmin), float(frame_.xmax), float(frame_.ymin), float(frame_.ymax));
  glBindVertexArray(vao_);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glBindVertexArray(0);
  glActiveTexture(GL_TEXTURE0);
  return check_gl("lens pass");
}

}  // namespace pd::render
