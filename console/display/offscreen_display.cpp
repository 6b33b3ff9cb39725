#include "console/display/offscreen_display.h"

#include <GLES3/gl3.h>
#include <imgui.h>

namespace pd::display {

std::expected<std::unique_ptr<OffscreenDisplay>, std::string> OffscreenDisplay::open(int width, int height,
                                                                                    double frames_per_second) {
  std::unique_ptr<OffscreenDisplay> d(new OffscreenDisplay());
  auto gl = render::EglContext::create_headless();
  if (!gl) return std::unexpected("no EGL surface to draw the console on: " + gl.error());
  d->gl_ = std::move(*gl);
  auto target = render::OffscreenTarget::create(width, height, false);
  if (!target) return std::unexpected(target.error());
  d->target_.emplace(std::move(*target));
  d->width_ = width, d->height_ = height;
  d->hz_ = frames_per_second;
  d->create_imgui();
  ImGuiIO& io = ImGui::GetIO();
  io.BackendPlatformName = "pd offscreen (EGL)";
  io.DisplaySize = ImVec2(float(width), float(height));
  if (auto r = d->init_drawing(); !r) return std::unexpected(r.error());
  return d;
}

OffscreenDisplay::~OffscreenDisplay() {
  if (gl_) (void)gl_->make_current();
  shutdown_drawing();
  destroy_imgui();
  target_.reset();
}

void OffscreenDisplay::make_current() { (void)gl_->make_current(); }

void OffscreenDisplay::sizes(int& fb_w, int& fb_h, int& win_w, int& win_h) {
  fb_w = win_w = width_;
  fb_h = win_h = height_;
}

void OffscreenDisplay::platform_new_frame() {
  // What a platform backend would say: the size, and the time since the last frame.
  ImGuiIO& io = ImGui::GetIO();
  io.DisplaySize = ImVec2(float(width_), float(height_));
  const auto now = std::chrono::steady_clock::now();
  io.DeltaTime = last_frame_.time_since_epoch().count() == 0
                     ? float(1.0 / hz_)
                     : std::max(1e-4f, std::chrono::duration<float>(now - last_frame_).count());
  last_frame_ = now;
}

void OffscreenDisplay::bind_target() { target_->bind(); }

}  // namespace pd::display
