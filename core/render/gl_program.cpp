#include "core/render/gl_program.h"

#include <vector>

#include <fmt/format.h>

namespace pd::render {
namespace {

std::expected<GLuint, std::string> compile(GLenum type, const std::string& src) {
  GLuint s = glCreateShader(type);
  const char* p = src.c_str();
  glShaderSource(s, 1, &p, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    GLint len = 0;
    glGetShaderiv(s, GL_INFO_LOG_LENGTH, &len);
    std::vector<char> log(static_cast<size_t>(len) + 1);
    glGetShaderInfoLog(s, len, nullptr, log.data());
    glDeleteShader(s);
    return std::unexpected(fmt::format("{} shader: {}", type == GL_VERTEX_SHADER ? "vertex" : "fragment", log.data()));
  }
  return s;
}

}  // namespace

std::expected<GlProgram, std::string> GlProgram::build(const std::string& vs, const std::string& fs) {
  auto v = compile(GL_VERTEX_SHADER, vs);
  if (!v) return std::unexpected(v.error());
  auto f = compile(GL_FRAGMENT_SHADER, fs);
  if (!f) {
    glDeleteShader(*v);
    return std::unexpected(f.error());
  }
  GLuint p = glCreateProgram();
  glAttachShader(p, *v);
  glAttachShader(p, *f);
  glLinkProgram(p);
  glDeleteShader(*v);
  glDeleteShader(*f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint len = 0;
    glGetProgramiv(p, GL_INFO_LOG_LENGTH, &len);
    std::vector<char> log(static_cast<size_t>(len) + 1);
    glGetProgramInfoLog(p, len, nullptr, log.data());
    glDeleteProgram(p);
    return std::unexpected(fmt::format("link: {}", log.data()));
  }
  return GlProgram(p);
}

GlProgram& GlProgram::operator=(GlProgram&& o) noexcept {
  if (this != &o) {
    if (id_) glDeleteProgram(id_);
    id_ = o.id_;
    o.id_ = 0;
  }
  return *this;
}

GlProgram::~GlProgram() {
  if (id_) glDeleteProgram(id_);
}

std::expected<void, std::string> check_gl(const char* where) {
  const GLenum e = glGetError();
  if (e != GL_NO_ERROR) return std::unexpected(fmt::format("GL error 0x{:04X} at {}", e, where));
  return {};
}

}  // namespace pd::render
