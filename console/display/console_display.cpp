#include "console/display/console_display.h"

#include <GLES3/gl3.h>
#include <fmt/format.h>
#include <imgui.h>
#include <backends/imgui_impl_opengl3.h>
#include <opencv2/imgproc.hpp>

#include "core/render/gl_program.h"

namespace pd::display {

namespace {
// A quad over the view's rectangle; each corner carries H times its view-pixel position, and
// the division per fragment makes the interpolation projective.
const char* kWarpVertex = R"(#version 300 es
uniform mat3 u_H;
uniform vec2 u_view;    // the view's size, pixels
uniform vec4 u_rect;    // the view's rectangle in normalized device coordinates: x0 y0 x1 y1
out vec3 v_src;
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));   // (0,0) top left .. (1,1)
  vec2 px = corner * u_view - 0.5;                                      // pixel edges
  v_src = u_H * vec3(px, 1.0);
  gl_Position = vec4(mix(u_rect.x, u_rect.z, corner.x), mix(u_rect.w, u_rect.y, corner.y), 0.0, 1.0);
}
)";
const char* kWarpFragment = R"(#version 300 es
precision highp float;
uniform sampler2D u_image;
uniform vec2 u_view;
in vec3 v_src;
out vec4 colour;
void main() {
  vec2 uv = (v_src.xy / v_src.z + 0.5) / u_view;
  if (v_src.z <= 0.0 || any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) {
    colour = vec4(0.08, 0.08, 0.08, 1.0);   // outside what was rendered
  } else {
    colour = vec4(texture(u_image, uv).rgb, 1.0);
  }
}
)";
}  // namespace

ConsoleDisplay::ConsoleDisplay() = default;
ConsoleDisplay::~ConsoleDisplay() = default;

void ConsoleDisplay::create_imgui() {
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  imgui_ = true;
  ImGui::GetIO().IniFilename = nullptr;   // the layout is fixed: nothing to remember between runs
  ImGui::StyleColorsDark();
}

std::expected<void, std::string> ConsoleDisplay::init_drawing() {
  renderer_ = fmt::format("{} ({})", reinterpret_cast<const char*>(glGetString(GL_RENDERER)),
                          reinterpret_cast<const char*>(glGetString(GL_VERSION)));
  auto program = render::GlProgram::build(kWarpVertex, kWarpFragment);
  if (!program) return std::unexpected("the console's view shader: " + program.error());
  program_ = std::make_unique<render::GlProgram>(std::move(*program));
  const unsigned id = program_->id();
  u_h_ = glGetUniformLocation(id, "u_H");
  u_view_ = glGetUniformLocation(id, "u_view");
  u_rect_ = glGetUniformLocation(id, "u_rect");
  glGenVertexArrays(1, &vao_);
  glGenTextures(1, &texture_);
  glBindTexture(GL_TEXTURE_2D, texture_);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  if (!imgui_) create_imgui();
  imgui_gl_ = ImGui_ImplOpenGL3_Init("#version 300 es");
  if (!imgui_gl_) return std::unexpected("the HUD (Dear ImGui) could not start on this context");
  return render::check_gl("starting the console's display");
}

void ConsoleDisplay::shutdown_drawing() {
  if (imgui_gl_) ImGui_ImplOpenGL3_Shutdown();
  imgui_gl_ = false;
  if (texture_) glDeleteTextures(1, &texture_);
  if (vao_) glDeleteVertexArrays(1, &vao_);
  texture_ = vao_ = 0;
  program_.reset();
}

void ConsoleDisplay::destroy_imgui() {
  if (imgui_) ImGui::DestroyContext();
  imgui_ = false;
}

std::expected<void, std::string> ConsoleDisplay::set_view(const cv::Mat& rgb) {
  if (rgb.empty() || rgb.type() != CV_8UC3) return std::unexpected("the view to show is not an RGB image");
  cv::Mat c = rgb.isContinuous() ? rgb : rgb.clone();
  glBindTexture(GL_TEXTURE_2D, texture_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  if (c.cols != tex_w_ || c.rows != tex_h_) {
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, c.cols, c.rows, 0, GL_RGB, GL_UNSIGNED_BYTE, c.data);
    tex_w_ = c.cols, tex_h_ = c.rows;
  } else {
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, c.cols, c.rows, GL_RGB, GL_UNSIGNED_BYTE, c.data);
  }
  return render::check_gl("uploading the view");
}

void ConsoleDisplay::refresh_size() { sizes(fb_w_, fb_h_, win_w_, win_h_); }

void ConsoleDisplay::begin_frame() {
  refresh_size();
  const float vw = float(tex_w_ ? tex_w_ : 640), vh = float(tex_h_ ? tex_h_ : 480);
  view_scale_ = std::min(win_w_ / vw, win_h_ / vh);
  view_x_ = (win_w_ - vw * view_scale_) / 2;
  view_y_ = (win_h_ - vh * view_scale_) / 2;
  ImGui_ImplOpenGL3_NewFrame();
  platform_new_frame();
  ImGui::NewFrame();
}

std::expected<SwapTimes, std::string> ConsoleDisplay::present(const Eigen::Matrix3d& H, cv::Mat* readback) {
  ImGui::Render();
  bind_target();
  glViewport(0, 0, fb_w_, fb_h_);
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  if (tex_w_ > 0 && win_w_ > 0 && win_h_ > 0) {
    glUseProgram(program_->id());
    const Eigen::Matrix3f Hf = H.cast<float>();
    glUniformMatrix3fv(u_h_, 1, GL_FALSE, Hf.data());   // Eigen is column-major, as GL wants
    glUniform2f(u_view_, float(tex_w_), float(tex_h_));
    auto ndc_x = [&](float x) { return 2 * x / win_w_ - 1; };
    auto ndc_y = [&](float y) { return 1 - 2 * y / win_h_; };
    glUniform4f(u_rect_, ndc_x(view_x_), ndc_y(view_y_ + tex_h_ * view_scale_), ndc_x(view_x_ + tex_w_ * view_scale_),
                ndc_y(view_y_));
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, texture_);
    glBindVertexArray(vao_);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    glBindVertexArray(0);
  }
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  if (readback) {
    cv::Mat rgba(fb_h_, fb_w_, CV_8UC4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, fb_w_, fb_h_, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
    cv::Mat flipped;
    cv::flip(rgba, flipped, 0);   // GL's first row is the bottom one
    cv::cvtColor(flipped, *readback, cv::COLOR_RGBA2RGB);
  }
  if (auto e = render::check_gl("drawing the console"); !e) return std::unexpected(e.error());
  SwapTimes t;
  t.before_swap = std::chrono::steady_clock::now();
  swap();
  glFinish();   // the frame is out only when it is finished: what the latency must count
  t.after_swap = std::chrono::steady_clock::now();
  return t;
}

}  // namespace pd::display
