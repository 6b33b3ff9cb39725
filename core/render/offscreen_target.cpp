#include "core/render/offscreen_target.h"

#include <algorithm>

#include <cstring>

#include <fmt/format.h>

namespace pd::render {

std::expected<OffscreenTarget, std::string> OffscreenTarget::create(int width, int height, bool with_depth) {
  if (width <= 0 || height <= 0) return std::unexpected(fmt::format("offscreen target {}x{}: bad size", width, height));
  OffscreenTarget t;
  t.width_ = width;
  t.height_ = height;
  glGenFramebuffers(1, &t.fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, t.fbo_);
  glGenTextures(1, &t.color_);
  glBindTexture(GL_TEXTURE_2D, t.color_);
  glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA8, width, height);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t.color_, 0);
  if (with_depth) {
    glGenRenderbuffers(1, &t.depth_);
    glBindRenderbuffer(GL_RENDERBUFFER, t.depth_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, t.depth_);
  }
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    return std::unexpected(fmt::format("offscreen target {}x{}: framebuffer incomplete (0x{:04X})", width, height, status));
  return t;
}

OffscreenTarget::OffscreenTarget(OffscreenTarget&& o) noexcept
    : width_(o.width_), height_(o.height_), fbo_(o.fbo_), color_(o.color_), depth_(o.depth_) {
  o.fbo_ = o.color_ = o.depth_ = 0;
}

OffscreenTarget::~OffscreenTarget() {
  if (depth_) glDeleteRenderbuffers(1, &depth_);
  if (color_) glDeleteTextures(1, &color_);
  if (fbo_) glDeleteFramebuffers(1, &fbo_);
}

void OffscreenTarget::bind() const {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, width_, height_);
}

void OffscreenTarget::read_rgba(std::vector<uint8_t>& out) const {
  std::vector<uint8_t> rgba(static_cast<size_t>(width_) * height_ * 4);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  out.resize(rgba.size());
  const size_t row = static_cast<size_t>(width_) * 4;
  for (int y = 0; y < height_; ++y)
    std::copy_n(rgba.data() + static_cast<size_t>(height_ - 1 - y) * row, row, out.data() + static_cast<size_t>(y) * row);
}

void OffscreenTarget::read_rgb(std::vector<uint8_t>& out) const {
  std::vector<uint8_t> rgba;
  read_rgba(rgba);
  out.resize(static_cast<size_t>(width_) * height_ * 3);
  for (size_t i = 0, n = static_cast<size_t>(width_) * height_; i < n; ++i) {
    out[3 * i] = rgba[4 * i];
    out[3 * i + 1] = rgba[4 * i + 1];
    out[3 * i + 2] = rgba[4 * i + 2];
  }
}

}  // namespace pd::render
