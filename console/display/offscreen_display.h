#pragma once
// The console where there is no desktop: the same drawing on a plain EGL surface (Mesa's
// surfaceless platform, or a GPU's EGL device) into a framebuffer of the window's size. It has
// no keyboard; its frames go out as recordings and screenshots (the console's --record).
// A KMS/GBM backend for a bare machine's own screen would be a third ConsoleDisplay.
#include <chrono>
#include <expected>
#include <memory>
#include <optional>
#include <string>

#include "console/display/console_display.h"
#include "core/render/egl_context.h"
#include "core/render/offscreen_target.h"

namespace pd::display {

class OffscreenDisplay final : public ConsoleDisplay {
 public:
  static std::expected<std::unique_ptr<OffscreenDisplay>, std::string> open(int width, int height,
                                                                            double frames_per_second = 60);
  ~OffscreenDisplay() override;

  bool should_close() const override { return false; }
  std::vector<int> poll_keys() override { return {}; }
  void make_current() override;
  double monitor_refresh_hz() const override { return hz_; }

 private:
  OffscreenDisplay() = default;
  void sizes(int& fb_w, int& fb_h, int& win_w, int& win_h) override;
  void platform_new_frame() override;
  void bind_target() override;
  void swap() override {}
  std::unique_ptr<render::EglContext> gl_;
  std::optional<render::OffscreenTarget> target_;
  int width_ = 0, height_ = 0;
  double hz_ = 60;
  std::chrono::steady_clock::time_point last_frame_{};
};

}  // namespace pd::display
