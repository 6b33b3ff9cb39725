#pragma once
// A linked GLSL ES program; compile and link errors come back with the driver's log.
#include <GLES3/gl3.h>

#include <expected>
#include <string>

namespace pd::render {

class GlProgram {
 public:
  static std::expected<GlProgram, std::string> build(const std::string& vertex_src, const std::string& fragment_src);
  GlProgram(GlProgram&& o) noexcept : id_(o.id_) { o.id_ = 0; }
  GlProgram& operator=(GlProgram&& o) noexcept;
  ~GlProgram();
  GLuint id() const { return id_; }
  GLint uniform(const char* name) const { return glGetUniformLocation(id_, name); }

 private:
  explicit GlProgram(GLuint id) : id_(id) {}
  GLuint id_ = 0;
};

// Fails naming the GL error and where it was checked.
std::expected<void, std::string> check_gl(const char* where);

}  // namespace pd::render
