#include "core/render/egl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>

#include <cstring>
#include <vector>

#include <fmt/format.h>

#ifdef PD_SANITIZE
#include <dlfcn.h>
#include <link.h>

#include <string>
#include <string_view>
#endif

namespace pd::render {
namespace {

bool has_extension(const char* list, const char* name) {
  if (!list) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)); p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

struct Candidate {
  EGLDisplay display;
  std::string platform;
};

std::vector<Candidate> candidate_displays() {
  std::vector<Candidate> out;
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto get_platform_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display && has_extension(client, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay d = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (d != EGL_NO_DISPLAY) out.push_back({d, "surfaceless"});
  }
  auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  if (get_platform_display && query_devices && has_extension(client, "EGL_EXT_platform_device")) {
    EGLDeviceEXT devices[8];
    EGLint n = 0;
    if (query_devices(8, devices, &n))
      for (EGLint i = 0; i < n; ++i) {
        EGLDisplay d = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        if (d != EGL_NO_DISPLAY) out.push_back({d, fmt::format("device {}", i)});
      }
  }
  if (EGLDisplay d = eglGetDisplay(EGL_DEFAULT_DISPLAY); d != EGL_NO_DISPLAY) out.push_back({d, "default"});
  return out;
}

}  // namespace

// Mesa 22.3's swrast_dri.so leaves two 56-byte nodes at teardown; pinned (RTLD_NODELETE), the
// driver stays mapped after eglTerminate and its globals still point at them.
void pin_gl_drivers() {
#ifdef PD_SANITIZE
  std::vector<std::string> drivers;
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void* out) {
        const std::string_view name = info->dlpi_name ? info->dlpi_name : "";
        if (name.ends_with("_dri.so")) static_cast<std::vector<std::string>*>(out)->emplace_back(name);
        return 0;
      },
      &drivers);
  for (const auto& d : drivers) (void)dlopen(d.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
#endif
}

std::expected<std::unique_ptr<EglContext>, std::string> EglContext::create_headless() {
  std::string tried;
  for (const auto& c : candidate_displays()) {
    EGLint major = 0, minor = 0;
    if (!eglInitialize(c.display, &major, &minor)) {
      tried += fmt::format(" {}: eglInitialize failed (0x{:X});", c.platform, eglGetError());
      continue;
    }
    pin_gl_drivers();
    if (!has_extension(eglQueryString(c.display, EGL_EXTENSIONS), "EGL_KHR_surfaceless_context")) {
      tried += fmt::format(" {}: no EGL_KHR_surfaceless_context;", c.platform);
      eglTerminate(c.display);
      continue;
    }
    // No window will ever exist: ask for a pbuffer-capable config (every headless platform
    // has those), or none at all where EGL_KHR_no_config_context allows.
    const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT,
                                     EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    eglBindAPI(EGL_OPENGL_ES_API);
    if (!eglChooseConfig(c.display, config_attribs, &config, 1, &count) || count == 0) {
      if (!has_extension(eglQueryString(c.display, EGL_EXTENSIONS), "EGL_KHR_no_config_context")) {
        tried += fmt::format(" {}: no GLES 3 config;", c.platform);
        eglTerminate(c.display);
        continue;
      }
      config = EGL_NO_CONFIG_KHR;
    }
    const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0, EGL_NONE};
    EGLContext ctx = eglCreateContext(c.display, config, EGL_NO_CONTEXT, context_attribs);
    if (ctx == EGL_NO_CONTEXT) {
      tried += fmt::format(" {}: eglCreateContext failed (0x{:X});", c.platform, eglGetError());
      eglTerminate(c.display);
      continue;
    }
    if (!eglMakeCurrent(c.display, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
      tried += fmt::format(" {}: eglMakeCurrent failed (0x{:X});", c.platform, eglGetError());
      eglDestroyContext(c.display, ctx);
      eglTerminate(c.display);
      continue;
    }
    auto out = std::unique_ptr<EglContext>(new EglContext());
    out->display_ = c.display;
    out->context_ = ctx;
    out->platform_ = c.platform;
    const auto* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    out->renderer_ = r ? r : "unknown";
    return out;
  }
  return std::unexpected(fmt::format("no headless OpenGL ES 3 context could be made:{} (install libegl-mesa0 "
                                     "and libgl1-mesa-dri for Mesa's software renderer)",
                                     tried.empty() ? " no EGL display found" : tried));
}

EglContext::~EglContext() {
  if (display_) {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_) eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }
}

std::expected<void, std::string> EglContext::make_current() {
  if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
    return std::unexpected(fmt::format("eglMakeCurrent failed (0x{:X})", eglGetError()));
  return {};
}

}  // namespace pd::render
