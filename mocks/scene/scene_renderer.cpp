#include "mocks/scene/scene_renderer.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace pd::mocks {
namespace {

const char* kSceneVs = R"(#version 300 es
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;
uniform mat4 view_projection;
out vec3 v_normal;
out vec2 v_uv;
void main() {
  v_normal = normal;
  v_uv = uv;
  gl_Position = view_projection * vec4(position, 1.0);
})";

const char* kSceneFs = R"(#version 300 es
precision highp float;
in vec3 v_normal;
in vec2 v_uv;
uniform sampler2D albedo;
out vec4 colour;
void main() {
  vec3 light = normalize(vec3(0.35, 0.25, 1.0));
  float shade = 0.55 + 0.45 * max(dot(normalize(v_normal), light), 0.0);
  colour = vec4(texture(albedo, v_uv).rgb * shade, 1.0);
})";

// Per output pixel: the undistorted ray from the look-up table, then the pinhole image there.
const char* kLensVs = R"(#version 300 es
void main() {
  vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
  gl_Position = vec4(p, 0.0, 1.0);
})";

const char* kLensFs = R"(#version 300 es
precision highp float;
uniform highp sampler2D rays;
uniform sampler2D pinhole;
uniform vec4 bounds;   // xmin, xmax, ymin, ymax of undistorted normalized coordinates
out vec4 colour;
void main() {
  vec2 xu = texelFetch(rays, ivec2(gl_FragCoord.xy), 0).xy;
  vec2 st = vec2((xu.x - bounds.x) / (bounds.y - bounds.x), (bounds.w - xu.y) / (bounds.w - bounds.z));
  colour = vec4(texture(pinhole, st).rgb, 1.0);
})";

struct Vertex {
  float p[3], n[3], uv[2];
};

void add_quad(std::vector<Vertex>& v, const geo::Vec3& a, const geo::Vec3& b, const geo::Vec3& c, const geo::Vec3& d,
              const geo::Vec3& n, float u0, float v0, float u1, float v1) {
  auto vert = [&](const geo::Vec3& p, float u, float vv) {
    return Vertex{{float(p.x()), float(p.y()), float(p.z())}, {float(n.x()), float(n.y()), float(n.z())}, {u, vv}};
  };
  // a-b-c-d counter-clockwise seen from outside.
  v.push_back(vert(a, u0, v0));
  v.push_back(vert(b, u1, v0));
  v.push_back(vert(c, u1, v1));
  v.push_back(vert(a, u0, v0));
  v.push_back(vert(c, u1, v1));
  v.push_back(vert(d, u0, v1));
}

GLuint upload_texture(const cv::Mat& rgb) {
  GLuint t = 0;
  glGenTextures(1, &t);
  glBindTexture(GL_TEXTURE_2D, t);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  const cv::Mat c = rgb.isContinuous() ? rgb : rgb.clone();
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, c.cols, c.rows, 0, GL_RGB, GL_UNSIGNED_BYTE, c.data);
  glGenerateMipmap(GL_TEXTURE_2D);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
  return t;
}

}  // namespace

SceneRenderer::SceneRenderer(geo::CameraIntrinsics camera, render::GlProgram scene, render::GlProgram lens,
                             render::OffscreenTarget pinhole, render::OffscreenTarget output)
    : camera_(camera),
      scene_program_(std::move(scene)),
      lens_program_(std::move(lens)),
      pinhole_(std::move(pinhole)),
      output_(std::move(output)) {}

SceneRenderer::~SceneRenderer() {
  if (!textures_.empty()) glDeleteTextures(static_cast<GLsizei>(textures_.size()), textures_.data());
  if (lut_) glDeleteTextures(1, &lut_);
  if (vbo_) glDeleteBuffers(1, &vbo_);
  if (vao_) glDeleteVertexArrays(1, &vao_);
  if (lens_vao_) glDeleteVertexArrays(1, &lens_vao_);
}

std::expected<std::unique_ptr<SceneRenderer>, std::string> SceneRenderer::create(const SyntheticScene& scene,
                                                                                 const geo::CameraIntrinsics& cam) {
  auto sp = render::GlProgram::build(kSceneVs, kSceneFs);
  if (!sp) return std::unexpected("scene shader: " + sp.error());
  auto lp = render::GlProgram::build(kLensVs, kLensFs);
  if (!lp) return std::unexpected("lens shader: " + lp.error());

  // Undistorted rays of every output pixel, rows in GL order (bottom first), and their bounds.
  std::vector<float> rays(static_cast<size_t>(cam.width) * cam.height * 2);
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (int gy = 0; gy < cam.height; ++gy) {
    const int row = cam.height - 1 - gy;
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector2d xu = geo::pixel_to_normalized(cam, {double(x), double(row)});
      rays[2 * (static_cast<size_t>(gy) * cam.width + x)] = static_cast<float>(xu.x());
      rays[2 * (static_cast<size_t>(gy) * cam.width + x) + 1] = static_cast<float>(xu.y());
      xmin = std::min(xmin, xu.x()), xmax = std::max(xmax, xu.x());
      ymin = std::min(ymin, xu.y()), ymax = std::max(ymax, xu.y());
    }
  }
  // A little margin for bilinear sampling at the edges.
  const double mx = 2.0 / cam.fx, my = 2.0 / cam.fy;
  xmin -= mx, xmax += mx, ymin -= my, ymax += my;
  // Keep at least the lens's central sampling density across the wider pinhole image.
  const int pw = static_cast<int>(std::ceil((xmax - xmin) * cam.fx));
  const int ph = static_cast<int>(std::ceil((ymax - ymin) * cam.fy));
  auto pinhole = render::OffscreenTarget::create(pw, ph, true);
  if (!pinhole) return std::unexpected(pinhole.error());
  auto output = render::OffscreenTarget::create(cam.width, cam.height, false);
  if (!output) return std::unexpected(output.error());

  auto r = std::unique_ptr<SceneRenderer>(
      new SceneRenderer(cam, std::move(*sp), std::move(*lp), std::move(*pinhole), std::move(*output)));
  r->xmin_ = xmin, r->xmax_ = xmax, r->ymin_ = ymin, r->ymax_ = ymax;

  glGenTextures(1, &r->lut_);
  glBindTexture(GL_TEXTURE_2D, r->lut_);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RG32F, cam.width, cam.height, 0, GL_RG, GL_FLOAT, rays.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);

  for (const auto& t : scene.textures) r->textures_.push_back(upload_texture(t));

  // Geometry, grouped by texture so each texture is one draw.
  std::map<int, std::vector<Vertex>> by_texture;
  for (const auto& b : scene.boxes) {
    const geo::Vec3 lo = b.min, hi = b.max;
    const geo::Vec3 c000(lo.x(), lo.y(), lo.z()), c100(hi.x(), lo.y(), lo.z()), c110(hi.x(), hi.y(), lo.z()),
        c010(lo.x(), hi.y(), lo.z()), c001(lo.x(), lo.y(), hi.z()), c101(hi.x(), lo.y(), hi.z()),
        c111(hi.x(), hi.y(), hi.z()), c011(lo.x(), hi.y(), hi.z());
    // Top: the texture spans the face's longer side, undistorted; image rows run along -y so
    // text reads from above.
    const double longest = std::max(hi.x() - lo.x(), hi.y() - lo.y());
    const float tu = float((hi.x() - lo.x()) / longest), tv = float((hi.y() - lo.y()) / longest);
    add_quad(by_texture[b.top_texture], c001, c101, c111, c011, {0, 0, 1}, 0, tv, tu, 0);
    const float sx = float((hi.x() - lo.x()) * b.side_texels_per_m / 64.0);
    const float sy = float((hi.y() - lo.y()) * b.side_texels_per_m / 64.0);
    const float sz = float((hi.z() - lo.z()) * b.side_texels_per_m / 64.0);
    auto& side = by_texture[b.side_texture];
    add_quad(side, c000, c100, c101, c001, {0, -1, 0}, 0, 0, sx, sz);
    add_quad(side, c100, c110, c111, c101, {1, 0, 0}, 0, 0, sy, sz);
    add_quad(side, c110, c010, c011, c111, {0, 1, 0}, 0, 0, sx, sz);
    add_quad(side, c010, c000, c001, c011, {-1, 0, 0}, 0, 0, sy, sz);
  }
  std::vector<Vertex> all;
  for (auto& [tex, verts] : by_texture) {
    r->batches_.push_back({r->textures_.at(tex), static_cast<GLint>(all.size()), static_cast<GLsizei>(verts.size())});
    all.insert(all.end(), verts.begin(), verts.end());
  }
  glGenVertexArrays(1, &r->vao_);
  glBindVertexArray(r->vao_);
  glGenBuffers(1, &r->vbo_);
  glBindBuffer(GL_ARRAY_BUFFER, r->vbo_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(all.size() * sizeof(Vertex)), all.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(offsetof(Vertex, p)));
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(offsetof(Vertex, n)));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(offsetof(Vertex, uv)));
  glGenVertexArrays(1, &r->lens_vao_);
  glBindVertexArray(0);
  if (auto e = render::check_gl("scene upload"); !e) return std::unexpected(e.error());
  return r;
}

std::expected<void, std::string> SceneRenderer::render(const geo::Pose& T_world_camera, cv::Mat& out) {
  // View: camera coordinates (x right, y down, z forward) to GL eye coordinates (y up, -z forward).
  Eigen::Matrix4d flip = Eigen::Matrix4d::Identity();
  flip(1, 1) = -1;
  flip(2, 2) = -1;
  const Eigen::Matrix4d view = flip * T_world_camera.inverse().matrix();
  const double n = 0.02, f = 5.0;
  const double l = xmin_ * n, r = xmax_ * n, b = -ymax_ * n, t = -ymin_ * n;
  Eigen::Matrix4d proj = Eigen::Matrix4d::Zero();
  proj(0, 0) = 2 * n / (r - l);
  proj(0, 2) = (r + l) / (r - l);
  proj(1, 1) = 2 * n / (t - b);
  proj(1, 2) = (t + b) / (t - b);
  proj(2, 2) = -(f + n) / (f - n);
  proj(2, 3) = -2 * f * n / (f - n);
  proj(3, 2) = -1;
  const Eigen::Matrix4f vp = (proj * view).cast<float>();

  pinhole_.bind();
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  glClearColor(0.1f, 0.1f, 0.1f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glUseProgram(scene_program_.id());
  glUniformMatrix4fv(scene_program_.uniform("view_projection"), 1, GL_FALSE, vp.data());
  glUniform1i(scene_program_.uniform("albedo"), 0);
  glActiveTexture(GL_TEXTURE0);
  glBindVertexArray(vao_);
  for (const auto& batch : batches_) {
    glBindTexture(GL_TEXTURE_2D, batch.texture);
    glDrawArrays(GL_TRIANGLES, batch.first, batch.count);
  }

  output_.bind();
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glUseProgram(lens_program_.id());
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, lut_);
  glUniform1i(lens_program_.uniform("rays"), 0);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, pinhole_.color_texture());
  glUniform1i(lens_program_.uniform("pinhole"), 1);
  glUniform4f(lens_program_.uniform("bounds"), float(xmin_), float(xmax_), float(ymin_), float(ymax_));
  glBindVertexArray(lens_vao_);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glBindVertexArray(0);
  glActiveTexture(GL_TEXTURE0);
  if (auto e = render::check_gl("scene render"); !e) return std::unexpected(e.error());

  output_.read_rgb(readback_);
  out.create(camera_.height, camera_.width, CV_8UC3);
  std::copy(readback_.begin(), readback_.end(), out.data);
  // The lens and sensor are not perfectly sharp (MTF, demosaicing).
  if (blur_sigma_px_ > 0) cv::GaussianBlur(out, out, {0, 0}, blur_sigma_px_);
  return {};
}

}  // namespace pd::mocks
