#pragma once
// A framebuffer object with an RGBA8 colour texture and a depth buffer, with readback.
#include <GLES3/gl3.h>

#include <cstdint>
#include <expected>
#include <string>
#include <vector>

namespace pd::render {

class OffscreenTarget {
 public:
  static std::expected<OffscreenTarget, std::string> create(int width, int height, bool with_depth = true);
  OffscreenTarget(OffscreenTarget&& o) noexcept;
  OffscreenTarget& operator=(OffscreenTarget&&) = delete;
  ~OffscreenTarget();

  void bind() const;
  int width() const { return width_; }
  int height() const { return height_; }
  GLuint color_texture() const { return color_; }
  // RGB rows, top row first (GL's origin is the bottom row).
  void read_rgb(std::vector<uint8_t>& out) const;
  void read_rgba(std::vector<uint8_t>& out) const;

 private:
  OffscreenTarget() = default;
  int width_ = 0, height_ = 0;
  GLuint fbo_ = 0, color_ = 0, depth_ = 0;
};

}  // namespace pd::render
