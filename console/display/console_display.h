#pragma once
// Where the operator's console draws: the view through the late latch's homography, the HUD
// (Dear ImGui) on top, each frame timed to its end. A window on a desktop (WindowDisplay) or a
// plain EGL surface where there is none (OffscreenDisplay): the console's loop is the same.
// The drawing lives here; a backend gives the GL context, the target, its size and the swap.
#include <chrono>
#include <expected>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace pd::render {
class GlProgram;
}

namespace pd::display {

struct SwapTimes {
  std::chrono::steady_clock::time_point before_swap, after_swap;   // after_swap: the frame is finished
};

class ConsoleDisplay {
 public:
  virtual ~ConsoleDisplay();
  ConsoleDisplay(const ConsoleDisplay&) = delete;
  ConsoleDisplay& operator=(const ConsoleDisplay&) = delete;

  virtual bool should_close() const = 0;
  // Processes the display's events; returns the GLFW keys pressed since the last call.
  virtual std::vector<int> poll_keys() = 0;
  // The display's GL context on this thread (a program that also renders offscreen on the
  // same thread switches back before drawing here).
  virtual void make_current() = 0;
  // The rate frames go out at (the monitor's refresh; 60 where there is none to ask).
  virtual double monitor_refresh_hz() const = 0;

  // Uploads the view to show (RGB, the view's size, top row first).
  std::expected<void, std::string> set_view(const cv::Mat& rgb);
  // Starts a frame: the HUD's ImGui frame opens, and the view's place is known (as large as
  // the display takes, centred, unless place_view puts it elsewhere).
  void begin_frame();
  // The view's rectangle in the display, in its (window) pixels: the HUD's coordinates.
  float view_x() const { return view_x_; }
  float view_y() const { return view_y_; }
  float view_scale() const { return view_scale_; }   // display pixels per view pixel
  // After begin_frame: the view drawn at (x, y), `scale` display pixels per view pixel (the
  // console's layout, which leaves room beside it for the HUD).
  void place_view(float x, float y, float scale) { view_x_ = x, view_y_ = y, view_scale_ = scale; }
  // The display's size in its (window) pixels, as of begin_frame.
  int window_width() const { return win_w_; }
  int window_height() const { return win_h_; }
  // Draws the view through H (shown view pixel -> uploaded view pixel), then the HUD; reads
  // the pixels back when asked (RGB, top row first); swaps and waits for the frame.
  std::expected<SwapTimes, std::string> present(const Eigen::Matrix3d& H, cv::Mat* readback);
  // The size the next frame will have (begin_frame() asks too).
  void refresh_size();
  int framebuffer_width() const { return fb_w_; }
  int framebuffer_height() const { return fb_h_; }
  const std::string& renderer() const { return renderer_; }

 protected:
  ConsoleDisplay();
  // With the backend's context current: the view's shader and texture, ImGui's renderer.
  // ImGui's context is created before (the backend's platform part starts on it).
  void create_imgui();
  std::expected<void, std::string> init_drawing();
  // Before the backend's context goes: what init_drawing made; then, after the backend's
  // platform part, ImGui itself.
  void shutdown_drawing();
  void destroy_imgui();
  virtual void sizes(int& fb_w, int& fb_h, int& win_w, int& win_h) = 0;
  virtual void platform_new_frame() = 0;   // ImGui's platform side: size, time, input
  virtual void bind_target() = 0;          // the framebuffer to draw into
  virtual void swap() = 0;                 // put the frame out
  std::string renderer_;

 private:
  std::unique_ptr<render::GlProgram> program_;
  unsigned texture_ = 0, vao_ = 0;
  int u_h_ = -1, u_view_ = -1, u_rect_ = -1;
  int tex_w_ = 0, tex_h_ = 0;
  int fb_w_ = 0, fb_h_ = 0, win_w_ = 0, win_h_ = 0;
  float view_x_ = 0, view_y_ = 0, view_scale_ = 1;
  bool imgui_ = false, imgui_gl_ = false;
};

}  // namespace pd::display
