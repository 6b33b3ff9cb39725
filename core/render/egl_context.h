#pragma once
// An OpenGL ES 3 context without a window: Mesa's surfaceless platform (llvmpipe on CPU, or a
// Mesa GPU driver), else an EGL device (e.g. NVIDIA's), else the default display. Rendering
// goes to framebuffer objects, so no display server is needed.
#include <expected>
#include <memory>
#include <string>

namespace pd::render {

// Sanitizer builds (PD_SANITIZE) only, a no-op otherwise; call once a display is initialised:
// keeps Mesa's driver (*_dri.so) loaded past eglTerminate. Unloaded, its teardown leaves two
// list nodes that only its own globals pointed at, and LeakSanitizer reports them in every
// process that drew, with a stack it can no longer name, which no suppression could match.
void pin_gl_drivers();

class EglContext {
 public:
  static std::expected<std::unique_ptr<EglContext>, std::string> create_headless();
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  std::expected<void, std::string> make_current();
  const std::string& renderer() const { return renderer_; }
  const std::string& platform() const { return platform_; }

 private:
  EglContext() = default;
  void* display_ = nullptr;
  void* context_ = nullptr;
  std::string renderer_;
  std::string platform_;
};

}  // namespace pd::render
