#include "console/display/window_display.h"

#define GLFW_INCLUDE_ES3
#include <GLFW/glfw3.h>
#include <fmt/format.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>

#include "core/render/egl_context.h"

namespace pd::display {

namespace {
std::string g_glfw_error;   // GLFW reports errors through a callback; the last one explains a failure
}  // namespace

void WindowDisplay::key_callback(GLFWwindow* w, int key, int, int action, int) {
  auto* self = static_cast<WindowDisplay*>(glfwGetWindowUserPointer(w));
  if (self && action == GLFW_PRESS) self->keys_.push_back(key);
}

std::expected<std::unique_ptr<WindowDisplay>, std::string> WindowDisplay::open(const WindowConfig& config) {
  glfwSetErrorCallback([](int, const char* d) { g_glfw_error = d; });
  if (!glfwInit())
    return std::unexpected(fmt::format("no window system ({}): is DISPLAY set?", g_glfw_error));
  std::unique_ptr<WindowDisplay> d(new WindowDisplay());
  glfwWindowHint(GLFW_CLIENT_API, GLFW_OPENGL_ES_API);
  glfwWindowHint(GLFW_CONTEXT_CREATION_API, GLFW_EGL_CONTEXT_API);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 0);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
  GLFWmonitor* monitor = config.fullscreen ? glfwGetPrimaryMonitor() : nullptr;
  int w = config.width, h = config.height;
  if (config.fullscreen) {
    const GLFWvidmode* mode = monitor ? glfwGetVideoMode(monitor) : nullptr;
    if (!mode) return std::unexpected(fmt::format("--fullscreen: no monitor to fill ({})", g_glfw_error));
    w = mode->width, h = mode->height;
  }
  d->window_ = glfwCreateWindow(w, h, config.title.c_str(), monitor, nullptr);
  if (!d->window_)
    return std::unexpected(fmt::format("could not open a {}x{} window with OpenGL ES 3 through EGL: {}", w, h,
                                       g_glfw_error));
  render::pin_gl_drivers();   // sanitizer builds: see there
  glfwSetWindowUserPointer(d->window_, d.get());
  glfwSetKeyCallback(d->window_, key_callback);   // before ImGui's, which chains to it
  glfwMakeContextCurrent(d->window_);
  glfwSwapInterval(config.vsync ? 1 : 0);
  d->create_imgui();
  d->imgui_glfw_ = ImGui_ImplGlfw_InitForOpenGL(d->window_, true);
  if (!d->imgui_glfw_) return std::unexpected("the HUD (Dear ImGui) could not start on this window");
  if (auto r = d->init_drawing(); !r) return std::unexpected(r.error());
  return d;
}

WindowDisplay::~WindowDisplay() {
  if (window_) glfwMakeContextCurrent(window_);
  shutdown_drawing();
  if (imgui_glfw_) ImGui_ImplGlfw_Shutdown();
  destroy_imgui();
  if (window_) glfwDestroyWindow(window_);
  glfwTerminate();
}

bool WindowDisplay::should_close() const { return glfwWindowShouldClose(window_); }

void WindowDisplay::make_current() { glfwMakeContextCurrent(window_); }

double WindowDisplay::monitor_refresh_hz() const {
  GLFWmonitor* m = glfwGetWindowMonitor(window_);
  if (!m) m = glfwGetPrimaryMonitor();
  const GLFWvidmode* mode = m ? glfwGetVideoMode(m) : nullptr;
  return mode && mode->refreshRate > 0 ? mode->refreshRate : 60.0;
}

std::vector<int> WindowDisplay::poll_keys() {
  glfwPollEvents();
  // Keys typed into an ImGui text field are not commands (the HUD has none today).
  if (ImGui::GetCurrentContext() && ImGui::GetIO().WantTextInput) keys_.clear();
  return std::exchange(keys_, {});
}

void WindowDisplay::sizes(int& fb_w, int& fb_h, int& win_w, int& win_h) {
  glfwGetFramebufferSize(window_, &fb_w, &fb_h);
  glfwGetWindowSize(window_, &win_w, &win_h);
}

void WindowDisplay::platform_new_frame() { ImGui_ImplGlfw_NewFrame(); }

void WindowDisplay::bind_target() { glBindFramebuffer(GL_FRAMEBUFFER, 0); }

void WindowDisplay::swap() { glfwSwapBuffers(window_); }

}  // namespace pd::display
