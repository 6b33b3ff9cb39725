#pragma once
// The console on a desktop: a GLFW window with an OpenGL ES 3 context through EGL (X11,
// Wayland, Xvfb), its keys, its monitor's refresh rate, the buffer swap.
#include <expected>
#include <memory>
#include <string>
#include <vector>

#include "console/display/console_display.h"

struct GLFWwindow;

namespace pd::display {

struct WindowConfig {
  int width = 640, height = 480;   // the window (the view is scaled into it, its aspect kept)
  bool fullscreen = false;         // on the primary monitor, at its mode
  bool vsync = true;               // swap on the display's refresh (Xvfb has none: the caller paces)
  std::string title = "pd-console";
};

class WindowDisplay final : public ConsoleDisplay {
 public:
  static std::expected<std::unique_ptr<WindowDisplay>, std::string> open(const WindowConfig& config);
  ~WindowDisplay() override;

  bool should_close() const override;
  std::vector<int> poll_keys() override;
  void make_current() override;
  double monitor_refresh_hz() const override;

 private:
  WindowDisplay() = default;
  void sizes(int& fb_w, int& fb_h, int& win_w, int& win_h) override;
  void platform_new_frame() override;
  void bind_target() override;
  void swap() override;
  GLFWwindow* window_ = nullptr;
  bool imgui_glfw_ = false;
  std::vector<int> keys_;
  static void key_callback(GLFWwindow* w, int key, int scancode, int action, int mods);
};

}  // namespace pd::display
