// OpenGL 4.5 core through glvnd (libOpenGL exports every core entry point, so no loader is
// needed), RAII owners for GL names, and shader programs built from the embedded sources.
#pragma once

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <string>
#include <utility>
#include <vector>

namespace osao {

// Text of an embedded shader file (generated from shaders/ at build time).
const char* shader_source(const std::string& name);

// Owns one GL name; `destroy` is the matching glDelete* call.
template <void (*destroy)(GLuint)>
class GlName {
 public:
  GlName() = default;
  explicit GlName(GLuint name) : name_(name) {}
  GlName(GlName&& o) noexcept : name_(std::exchange(o.name_, 0)) {}
  GlName& operator=(GlName&& o) noexcept {
    if (this != &o) {
      reset();
      name_ = std::exchange(o.name_, 0);
    }
    return *this;
  }
  GlName(const GlName&) = delete;
  GlName& operator=(const GlName&) = delete;
  ~GlName() { reset(); }
  void reset() {
    if (name_) destroy(name_);
    name_ = 0;
  }
  GLuint get() const { return name_; }
  explicit operator bool() const { return name_ != 0; }

 private:
  GLuint name_ = 0;
};

namespace gl_delete {
void buffer(GLuint n);
void texture(GLuint n);
void framebuffer(GLuint n);
void vertex_array(GLuint n);
void program(GLuint n);
}  // namespace gl_delete

using GlBuffer = GlName<gl_delete::buffer>;
using GlTexture = GlName<gl_delete::texture>;
using GlFramebuffer = GlName<gl_delete::framebuffer>;
using GlVertexArray = GlName<gl_delete::vertex_array>;

GlBuffer make_buffer();
GlTexture make_texture(GLenum target);
GlFramebuffer make_framebuffer();
GlVertexArray make_vertex_array();

// Throws std::runtime_error naming `where` if the GL error flag is set.
void check_gl(const char* where);

// One stage of a program: its type and the shaders/ files whose texts are joined, in order
// (e.g. {"impostor.glsl", "sphere.frag"}).
struct ShaderStage {
  GLenum type;
  std::vector<std::string> files;
};

// A linked program. Sources are files of shaders/ without a #version line; the program prepends
// "#version 450 core", then `defines` (e.g. "AO_FRAGMENT"), then the files.
class Program {
 public:
  Program() = default;
  Program(const std::vector<ShaderStage>& stages, const std::vector<std::string>& defines = {});
  GLuint get() const { return program_.get(); }
  // The uniform's location, -1 if the program does not use it: a query of the driver, which
  // the program classes (gl_programs.h) make once, when built.
  GLint uniform(const char* name) const;
  void use() const { glUseProgram(program_.get()); }

 private:
  GlName<gl_delete::program> program_;
};

}  // namespace osao
