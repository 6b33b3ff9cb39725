#include "core/predict/model_renderer.h"

#include <GLES3/gl3.h>

#include <algorithm>
#include <limits>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "core/render/gl_program.h"
#include "core/render/lens_camera.h"
#include "core/render/offscreen_target.h"

namespace pd::predict {
namespace {

constexpr int kMaxBlend = 8;   // the shader's uniform arrays

const char* kDepthVs = R"(#version 300 es
layout(location = 0) in vec3 position;
uniform mat4 view_projection;
void main() { gl_Position = view_projection * vec4(position, 1.0); })";

const char* kDepthFs = R"(#version 300 es
precision mediump float;
void main() {})";

// Each keyframe's camera coordinates are affine in the world position, so they are
// computed per vertex and interpolated exactly, not multiplied out per fragment.
const char* kModelVs = R"(#version 300 es
layout(location = 0) in vec3 position;
uniform mat4 view_projection;
uniform mat4 world_to_camera[8];   // x right, y down, z forward
out vec3 v_world;
out vec3 v_camera[8];
void main() {
  v_world = position;
  for (int k = 0; k < 8; ++k) v_camera[k] = (world_to_camera[k] * vec4(position, 1.0)).xyz;
  gl_Position = view_projection * vec4(position, 1.0);
})";

// Per fragment and keyframe: through its depth pre-pass (a pinhole image over `bounds` of
// undistorted coordinates), through its lens to a raw pixel, weighted; the weighted mean of
// the texels.
const char* kModelFs = R"(#version 300 es
precision highp float;
precision highp sampler2DArray;
in vec3 v_world;
in vec3 v_camera[8];
uniform int n_keyframes;
uniform vec4 bounds[8];            // xmin, xmax, ymin, ymax of the depth pre-pass
uniform vec4 focal[8];             // fx, fy, cx, cy
uniform vec4 radial[8];            // k1, k2, k3, layer
uniform vec4 tangential[8];        // p1, p2, width, height
uniform vec3 centre[8];
uniform vec3 eye;
uniform float angle_sigma, border_px, near_m, far_m;
uniform bool visibility;
uniform sampler2DArray images;
uniform sampler2DArray depths;
out vec4 colour;
float eye_depth(float d) { return 2.0 * near_m * far_m / (far_m + near_m - (2.0 * d - 1.0) * (far_m - near_m)); }
void main() {
  vec3 to_eye = eye - v_world;
  float dist_eye = length(to_eye);
  to_eye /= dist_eye;
  vec3 sum = vec3(0.0);
  float wsum = 0.0;
  for (int k = 0; k < 8; ++k) {
    if (k >= n_keyframes) break;
    vec3 c = v_camera[k];
    if (c.z <= near_m) continue;
    float layer = radial[k].w;
    vec2 xu = c.xy / c.z;
    vec4 b = bounds[k];
    vec2 st = vec2((xu.x - b.x) / (b.y - b.x), (b.w - xu.y) / (b.w - b.z));
    if (st.x < 0.0 || st.x > 1.0 || st.y < 0.0 || st.y > 1.0) continue;
    if (visibility && c.z > eye_depth(texture(depths, vec3(st, layer)).r) * 1.01 + 0.003) continue;   // hidden from it
    float r2 = dot(xu, xu);
    float p1 = tangential[k].x, p2 = tangential[k].y;
    float rad = 1.0 + r2 * (radial[k].x + r2 * (radial[k].y + r2 * radial[k].z));
    vec2 xd = xu * rad + vec2(2.0 * p1 * xu.x * xu.y + p2 * (r2 + 2.0 * xu.x * xu.x),
                              p1 * (r2 + 2.0 * xu.y * xu.y) + 2.0 * p2 * xu.x * xu.y);
    vec2 px = focal[k].xy * xd + focal[k].zw;
    vec2 size = tangential[k].zw;
    float border = min(min(px.x, size.x - 1.0 - px.x), min(px.y, size.y - 1.0 - px.y));
    if (border < 0.0) continue;
    vec3 to_kf = centre[k] - v_world;
    float dist_kf = length(to_kf);
    // 1 - cos(angle) is angle^2 / 2 for the small angles that matter: no acos per texel.
    float one_minus_cos = 1.0 - dot(to_eye, to_kf / dist_kf);
    float w = min(border / border_px, 1.0) *
              (exp(-one_minus_cos / (angle_sigma * angle_sigma)) * min(1.0, dist_eye / dist_kf) + 1e-4);
    sum += w * texture(images, vec3((px + 0.5) / size, layer)).rgb;
    wsum += w;
  }
  colour = wsum > 0.0 ? vec4(sum / wsum, 1.0) : vec4(0.0);
})";

Eigen::Matrix4f world_to_camera(const geo::Pose& T_world_camera) { return T_world_camera.inverse().matrix().cast<float>(); }

}  // namespace

struct ModelRenderer::Impl {
  ModelRenderConfig config;
  std::unique_ptr<render::LensPass> lens;
  render::OffscreenTarget pinhole;
  render::GlProgram depth_program, model_program;
  GLuint vao = 0, vbo = 0, ebo = 0;
  GLsizei index_count = 0;
  uint64_t mesh_version = 0;
  GLuint images = 0, depths = 0, depth_fbo = 0;
  int image_w = 0, image_h = 0;
  struct Slot {
    bool used = false;
    uint32_t id = 0;
    uint64_t depth_mesh_version = 0;
    geo::Pose pose = geo::Pose::Identity();
    render::PinholeFrame frame;
  };
  std::vector<Slot> slots;
  std::vector<uint8_t> readback;

  Impl(ModelRenderConfig c, std::unique_ptr<render::LensPass> l, render::OffscreenTarget p, render::GlProgram d,
       render::GlProgram m)
      : config(c), lens(std::move(l)), pinhole(std::move(p)), depth_program(std::move(d)), model_program(std::move(m)) {
    slots.resize(static_cast<size_t>(c.texture_slots));
  }
  ~Impl() {
    if (images) glDeleteTextures(1, &images);
    if (depths) glDeleteTextures(1, &depths);
    if (depth_fbo) glDeleteFramebuffers(1, &depth_fbo);
    if (ebo) glDeleteBuffers(1, &ebo);
    if (vbo) glDeleteBuffers(1, &vbo);
    if (vao) glDeleteVertexArrays(1, &vao);
  }

  // Texture memory sized by the first keyframe; every other must match it.
  std::expected<void, std::string> allocate(const ModelKeyframe& k) {
    image_w = k.rgb.cols, image_h = k.rgb.rows;
    const int n = config.texture_slots;
    glGenTextures(1, &images);
    glBindTexture(GL_TEXTURE_2D_ARRAY, images);
    // One level: keyframes are seen at about their own resolution, and the views sample
    // them in per-fragment branches, where mipmap selection would be undefined anyway.
    glTexStorage3D(GL_TEXTURE_2D_ARRAY, 1, GL_RGB8, image_w, image_h, n);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glGenTextures(1, &depths);
    glBindTexture(GL_TEXTURE_2D_ARRAY, depths);
    glTexStorage3D(GL_TEXTURE_2D_ARRAY, 1, GL_DEPTH_COMPONENT32F, config.shadow_size, config.shadow_size, n);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_COMPARE_MODE, GL_NONE);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glGenFramebuffers(1, &depth_fbo);
    return render::check_gl("model texture memory");
  }

  // The slot holding keyframe k; one not resident is uploaded into a free slot, else into
  // the slot of the keyframe farthest from this view that the view does not need.
  std::expected<int, std::string> slot_for(const ModelKeyframe& k, const std::vector<bool>& needed,
                                           const geo::Pose& view, int& uploads) {
    for (size_t i = 0; i < slots.size(); ++i)
      if (slots[i].used && slots[i].id == k.id) {
        // The same id with a refined pose: its depth pre-pass is stale.
        if (!slots[i].pose.isApprox(k.T_world_camera, 1e-12)) {
          slots[i].pose = k.T_world_camera;
          slots[i].depth_mesh_version = 0;
        }
        return static_cast<int>(i);
      }
    auto farness = [&](const Slot& s) { return geo::view_gap(s.pose, view); };   // as main memory measures
    int best = -1;
    for (size_t i = 0; i < slots.size(); ++i) {
      if (needed[i]) continue;
      if (!slots[i].used) {
        best = static_cast<int>(i);
        break;
      }
      if (best < 0 || farness(slots[i]) > farness(slots[static_cast<size_t>(best)])) best = static_cast<int>(i);
    }
    if (best < 0) return std::unexpected(std::string("no texture slot free"));
    const cv::Mat rgb = k.rgb.isContinuous() ? k.rgb : k.rgb.clone();
    glBindTexture(GL_TEXTURE_2D_ARRAY, images);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, best, image_w, image_h, 1, GL_RGB, GL_UNSIGNED_BYTE, rgb.data);
    Slot& s = slots[static_cast<size_t>(best)];
    s = Slot{true, k.id, 0, k.T_world_camera, render::PinholeFrame::covering(k.intrinsics)};
    ++uploads;
    return best;
  }

  void draw_mesh() const {
    glBindVertexArray(vao);
    glDrawElements(GL_TRIANGLES, index_count, GL_UNSIGNED_INT, nullptr);
    glBindVertexArray(0);
  }

  void depth_pass(int layer) {
    const Slot& s = slots[static_cast<size_t>(layer)];
    glBindFramebuffer(GL_FRAMEBUFFER, depth_fbo);
    glFramebufferTextureLayer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, depths, 0, layer);
    const GLenum none = GL_NONE;
    glDrawBuffers(1, &none);
    glViewport(0, 0, config.shadow_size, config.shadow_size);
    glEnable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glClear(GL_DEPTH_BUFFER_BIT);
    glUseProgram(depth_program.id());
    const Eigen::Matrix4f vp = render::view_projection(s.pose, s.frame, config.near_m, config.far_m);
    glUniformMatrix4fv(depth_program.uniform("view_projection"), 1, GL_FALSE, vp.data());
    draw_mesh();
  }
};

ModelRenderer::ModelRenderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ModelRenderer::~ModelRenderer() = default;

std::expected<std::unique_ptr<ModelRenderer>, std::string> ModelRenderer::create(const geo::CameraIntrinsics& display,
                                                                                 ModelRenderConfig config) {
  if (config.texture_slots < 1 || config.texture_slots > 64)
    return std::unexpected(fmt::format("model renderer: texture_slots {} is not in 1..64", config.texture_slots));
  auto lens = render::LensPass::create(display);
  if (!lens) return std::unexpected(lens.error());
  auto pinhole = render::OffscreenTarget::create((*lens)->frame().width, (*lens)->frame().height, true);
  if (!pinhole) return std::unexpected(pinhole.error());
  auto depth = render::GlProgram::build(kDepthVs, kDepthFs);
  if (!depth) return std::unexpected("model depth shader: " + depth.error());
  auto model = render::GlProgram::build(kModelVs, kModelFs);
  if (!model) return std::unexpected("model shader: " + model.error());
  auto impl = std::make_unique<Impl>(config, std::move(*lens), std::move(*pinhole), std::move(*depth), std::move(*model));
  glGenVertexArrays(1, &impl->vao);
  glGenBuffers(1, &impl->vbo);
  glGenBuffers(1, &impl->ebo);
  glBindVertexArray(impl->vao);
  glBindBuffer(GL_ARRAY_BUFFER, impl->vbo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, impl->ebo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
  glBindVertexArray(0);
  if (auto e = render::check_gl("model renderer"); !e) return std::unexpected(e.error());
  return std::unique_ptr<ModelRenderer>(new ModelRenderer(std::move(impl)));
}

const geo::CameraIntrinsics& ModelRenderer::display() const { return impl_->lens->camera(); }

std::vector<uint32_t> ModelRenderer::resident() const {
  std::vector<uint32_t> out;
  for (const auto& s : impl_->slots)
    if (s.used) out.push_back(s.id);
  return out;
}

std::expected<void, std::string> ModelRenderer::set_mesh(const std::vector<Eigen::Vector3f>& vertices,
                                                         const std::vector<std::array<uint32_t, 3>>& triangles) {
  for (size_t i = 0; i < triangles.size(); ++i)
    for (uint32_t v : triangles[i])
      if (v >= vertices.size())
        return std::unexpected(fmt::format("model mesh: triangle {} uses vertex {} of {}", i, v, vertices.size()));
  auto& m = *impl_;
  glBindVertexArray(m.vao);
  glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(Eigen::Vector3f)), vertices.data(),
               GL_DYNAMIC_DRAW);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(triangles.size() * sizeof(triangles[0])),
               triangles.data(), GL_DYNAMIC_DRAW);
  glBindVertexArray(0);
  m.index_count = static_cast<GLsizei>(triangles.size() * 3);
  ++m.mesh_version;
  return render::check_gl("model mesh upload");
}

std::expected<ModelRenderStats, std::string> ModelRenderer::render(const geo::Pose& T_world_desired,
                                                                   const std::vector<const ModelKeyframe*>& keyframes,
                                                                   cv::Mat& out, cv::Mat* coverage) {
  auto& m = *impl_;
  const size_t n = std::min<size_t>({keyframes.size(), m.slots.size(), size_t{kMaxBlend}});
  ModelRenderStats stats;
  for (size_t i = 0; i < n; ++i) {
    const ModelKeyframe& k = *keyframes[i];
    if (k.rgb.type() != CV_8UC3 || k.rgb.cols != k.intrinsics.width || k.rgb.rows != k.intrinsics.height)
      return std::unexpected(fmt::format("model view: keyframe {}: image {}x{} (type {}) does not match its {}x{} camera",
                                         k.id, k.rgb.cols, k.rgb.rows, k.rgb.type(), k.intrinsics.width,
                                         k.intrinsics.height));
    if (m.images == 0) {
      if (auto e = m.allocate(k); !e) return std::unexpected(e.error());
    } else if (k.rgb.cols != m.image_w || k.rgb.rows != m.image_h) {
      return std::unexpected(fmt::format("model view: keyframe {} is {}x{}; texture memory holds {}x{}", k.id,
                                         k.rgb.cols, k.rgb.rows, m.image_w, m.image_h));
    }
  }
  // Resident keyframes first, so an upload never evicts one this view needs.
  std::vector<bool> needed(m.slots.size(), false);
  for (size_t i = 0; i < n; ++i)
    for (size_t s = 0; s < m.slots.size(); ++s)
      if (m.slots[s].used && m.slots[s].id == keyframes[i]->id) needed[s] = true;
  std::vector<int> layer(n);
  for (size_t i = 0; i < n; ++i) {
    auto s = m.slot_for(*keyframes[i], needed, T_world_desired, stats.uploads);
    if (!s) return std::unexpected(fmt::format("model view: keyframe {}: {}", keyframes[i]->id, s.error()));
    layer[i] = *s;
    needed[static_cast<size_t>(*s)] = true;
  }
  for (size_t i = 0; i < n; ++i) {
    auto& s = m.slots[static_cast<size_t>(layer[i])];
    if (s.depth_mesh_version == m.mesh_version) continue;
    m.depth_pass(layer[i]);
    s.depth_mesh_version = m.mesh_version;
    ++stats.depth_passes;
  }

  // The view through a pinhole over the display's field of view, then the display's lens.
  m.pinhole.bind();
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glClearColor(0, 0, 0, 0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  const GLuint p = m.model_program.id();
  glUseProgram(p);
  const Eigen::Matrix4f vp = render::view_projection(T_world_desired, m.lens->frame(), m.config.near_m, m.config.far_m);
  glUniformMatrix4fv(m.model_program.uniform("view_projection"), 1, GL_FALSE, vp.data());
  std::vector<float> w2c(16 * kMaxBlend), bounds(4 * kMaxBlend), focal(4 * kMaxBlend), radial(4 * kMaxBlend),
      tangential(4 * kMaxBlend), centre(3 * kMaxBlend);
  for (size_t i = 0; i < n; ++i) {
    const ModelKeyframe& k = *keyframes[i];
    const auto& s = m.slots[static_cast<size_t>(layer[i])];
    const Eigen::Matrix4f a = world_to_camera(k.T_world_camera);
    std::copy_n(a.data(), 16, &w2c[16 * i]);
    const float b[4] = {float(s.frame.xmin), float(s.frame.xmax), float(s.frame.ymin), float(s.frame.ymax)};
    std::copy_n(b, 4, &bounds[4 * i]);
    const auto& c = k.intrinsics;
    const float f[4] = {float(c.fx), float(c.fy), float(c.cx), float(c.cy)};
    const float r[4] = {float(c.k1), float(c.k2), float(c.k3), float(layer[i])};
    const float t[4] = {float(c.p1), float(c.p2), float(c.width), float(c.height)};
    std::copy_n(f, 4, &focal[4 * i]);
    std::copy_n(r, 4, &radial[4 * i]);
    std::copy_n(t, 4, &tangential[4 * i]);
    for (int j = 0; j < 3; ++j) centre[3 * i + j] = float(k.T_world_camera.translation()[j]);
  }
  glUniform1i(m.model_program.uniform("n_keyframes"), static_cast<GLint>(n));
  glUniformMatrix4fv(m.model_program.uniform("world_to_camera"), kMaxBlend, GL_FALSE, w2c.data());
  glUniform4fv(m.model_program.uniform("bounds"), kMaxBlend, bounds.data());
  glUniform4fv(m.model_program.uniform("focal"), kMaxBlend, focal.data());
  glUniform4fv(m.model_program.uniform("radial"), kMaxBlend, radial.data());
  glUniform4fv(m.model_program.uniform("tangential"), kMaxBlend, tangential.data());
  glUniform3fv(m.model_program.uniform("centre"), kMaxBlend, centre.data());
  const Eigen::Vector3f eye = T_world_desired.translation().cast<float>();
  glUniform3f(m.model_program.uniform("eye"), eye.x(), eye.y(), eye.z());
  glUniform1f(m.model_program.uniform("angle_sigma"), float(m.config.angle_sigma_rad));
  glUniform1f(m.model_program.uniform("border_px"), float(m.config.border_px));
  glUniform1f(m.model_program.uniform("near_m"), float(m.config.near_m));
  glUniform1f(m.model_program.uniform("far_m"), float(m.config.far_m));
  glUniform1i(m.model_program.uniform("visibility"), m.config.visibility ? 1 : 0);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D_ARRAY, m.images);
  glUniform1i(m.model_program.uniform("images"), 0);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D_ARRAY, m.depths);
  glUniform1i(m.model_program.uniform("depths"), 1);
  if (m.index_count > 0 && n > 0) m.draw_mesh();
  glActiveTexture(GL_TEXTURE0);
  if (auto e = render::check_gl("model view"); !e) return std::unexpected(e.error());
  if (auto e = m.lens->apply(m.pinhole.color_texture()); !e) return std::unexpected(e.error());

  const auto& d = m.lens->camera();
  m.lens->read_rgba(m.readback);
  cv::Mat rgba(d.height, d.width, CV_8UC4, m.readback.data());
  out.create(d.height, d.width, CV_8UC3);
  cv::Mat mask(d.height, d.width, CV_8UC1);
  const int pairs[] = {0, 0, 1, 1, 2, 2, 3, 3};
  cv::Mat dst[] = {out, mask};
  cv::mixChannels(&rgba, 1, dst, 2, pairs, 4);
  cv::threshold(mask, mask, 127, 255, cv::THRESH_BINARY);
  stats.keyframes = static_cast<int>(n);
  stats.coverage = cv::countNonZero(mask) / static_cast<double>(mask.total());
  if (coverage) *coverage = mask;
  return stats;
}

}  // namespace pd::predict
