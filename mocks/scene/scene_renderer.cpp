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

SceneRenderer::SceneRenderer(geo::CameraIntrinsics camera, render::GlProgram scene, std::unique_ptr<render::LensPass> lens,
                             render::OffscreenTarget pinhole)
    : camera_(camera), scene_program_(std::move(scene)), lens_(std::move(lens)), pinhole_(std::move(pinhole)) {}

SceneRenderer::~SceneRenderer() {
  if (!textures_.empty()) glDeleteTextures(static_cast<GLsizei>(textures_.size()), textures_.data());
  if (vbo_) glDeleteBuffers(1, &vbo_);
  if (vao_) glDeleteVertexArrays(1, &vao_);
}

std::expected<std::unique_ptr<SceneRenderer>, std::string> SceneRenderer::create(const SyntheticScene& scene,
                                                                                 const geo::CameraIntrinsics& cam) {
  auto sp = render::GlProgram::build(kSceneVs, kSceneFs);
  if (!sp) return std::unexpected("scene shader: " + sp.error());
  auto lens = render::LensPass::create(cam);
  if (!lens) return std::unexpected(lens.error());
  auto pinhole = render::OffscreenTarget::create((*lens)->frame().width, (*lens)->frame().height, true);
  if (!pinhole) return std::unexpected(pinhole.error());
  auto r = std::unique_ptr<SceneRenderer>(new SceneRenderer(cam, std::move(*sp), std::move(*lens), std::move(*pinhole)));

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
  glBindVertexArray(0);
  if (auto e = render::check_gl("scene upload"); !e) return std::unexpected(e.error());
  return r;
}

std::expected<void, std::string> SceneRenderer::render(const geo::Pose& T_world_camera, cv::Mat& out) {
  const Eigen::Matrix4f vp = render::view_projection(T_world_camera, lens_->frame(), 0.02, 5.0);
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
  glBindVertexArray(0);
  if (auto e = render::check_gl("scene render"); !e) return std::unexpected(e.error());
  if (auto e = lens_->apply(pinhole_.color_texture()); !e) return std::unexpected(e.error());

  lens_->read_rgb(readback_);
  out.create(camera_.height, camera_.width, CV_8UC3);
  std::copy(readback_.begin(), readback_.end(), out.data);
  // The lens and sensor are not perfectly sharp (MTF, demosaicing).
  if (blur_sigma_px_ > 0) cv::GaussianBlur(out, out, {0, 0}, blur_sigma_px_);
  return {};
}

}  // namespace pd::mocks
