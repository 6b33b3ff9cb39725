#pragma once
// An OpenGL ES 3 context without a window: Mesa's surfaceless platform (llvmpipe on CPU, or a
// Mesa GPU driver), else an EGL device (e.g. NVIDIA's), else the default display. Rendering
// goes to framebuffer objects, so no display server is needed.
#include <expected>
#include <memory>
#include <string>

namespace pd::render {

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
