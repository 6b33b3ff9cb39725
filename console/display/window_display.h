#pragma once
// The console's window: a GLFW window with an OpenGL ES 3 context through EGL (on a desktop,
// under Xvfb, or on any EGL-capable driver), the predicted view drawn through the late
// latch's homography, the HUD (Dear ImGui) on top, and the buffer swap timed.
#include <chrono>
#include <expected>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

struct GLFWwindow;
namespace pd::render {
class GlProgram;
}

namespace pd::display {

struct WindowConfig {
  int width = 640, height = 480;   // the window (the view is scaled into it, its aspect kept)
  bool fullscreen = false;         // on the primary monitor, at its mode
  bool vsync = true;               // swap on the display's refresh (Xvfb has none: the caller paces)
  std::string title = "pd-console";
};

struct SwapTimes {
  std::chrono::steady_clock::time_point before_swap, after_swap;   // after_swap: the frame is finished
};

class WindowDisplay {
 public:
  static std::expected<std::unique_ptr<WindowDisplay>, std::string> open(const WindowConfig& config);
  ~WindowDisplay();
  WindowDisplay(const WindowDisplay&) = delete;
  WindowDisplay& operator=(const WindowDisplay&) = delete;

  bool should_close() const;
  // The window's GL context on this thread (a program that also renders offscreen on the
  // same thread switches back before drawing here).
  void make_current();
  // Processes the window's events; returns the GLFW keys pressed since the last call.
  std::vector<int> poll_keys();
  // Uploads the view to show (RGB, the view's size, top row first).
  std::expected<void, std::string> set_view(const cv::Mat& rgb);
  // Starts a frame: the HUD's ImGui frame opens, and the view's place in the window is known.
  void begin_frame();
  // The view's rectangle in the window, in window pixels (the HUD's coordinates).
  float view_x() const { return view_x_; }
  float view_y() const { return view_y_; }
  float view_scale() const { return view_scale_; }   // window pixels per view pixel
  // Draws the view through H (shown view pixel -> uploaded view pixel), then the HUD; reads
  // the window's pixels back when asked (RGB, top row first); swaps and waits for the frame.
  std::expected<SwapTimes, std::string> present(const Eigen::Matrix3d& H, cv::Mat* readback);
  // The refresh rate of the monitor the window is on (the primary's when windowed); 60 when
  // the monitor reports none.
  double monitor_refresh_hz() const;
  int framebuffer_width() const { return fb_w_; }
  int framebuffer_height() const { return fb_h_; }
  const std::string& renderer() const { return renderer_; }

 private:
  WindowDisplay() = default;
  GLFWwindow* window_ = nullptr;
  std::unique_ptr<render::GlProgram> program_;
  unsigned texture_ = 0, vao_ = 0;
  int u_h_ = -1, u_view_ = -1, u_rect_ = -1;
  int tex_w_ = 0, tex_h_ = 0;
  int fb_w_ = 0, fb_h_ = 0, win_w_ = 0, win_h_ = 0;
  float view_x_ = 0, view_y_ = 0, view_scale_ = 1;
  bool imgui_ = false, imgui_glfw_ = false, imgui_gl_ = false;   // what started, so shut down
  std::vector<int> keys_;
  std::string renderer_;
  static void key_callback(GLFWwindow* w, int key, int scancode, int action, int mods);
};

}  // namespace pd::display
