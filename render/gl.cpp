#include "gl.h"

#include <stdexcept>

namespace osao {

namespace gl_delete {
void buffer(GLuint n) {
  glDeleteBuffers(1, &n);
}
void texture(GLuint n) {
  glDeleteTextures(1, &n);
}
void framebuffer(GLuint n) {
  glDeleteFramebuffers(1, &n);
}
void vertex_array(GLuint n) {
  glDeleteVertexArrays(1, &n);
}
void program(GLuint n) {
  glDeleteProgram(n);
}
}  // namespace gl_delete

GlBuffer make_buffer() {
  GLuint n = 0;
  glCreateBuffers(1, &n);
  return GlBuffer(n);
}

GlTexture make_texture(GLenum target) {
  GLuint n = 0;
  glCreateTextures(target, 1, &n);
  return GlTexture(n);
}

GlFramebuffer make_framebuffer() {
  GLuint n = 0;
  glCreateFramebuffers(1, &n);
  return GlFramebuffer(n);
}

GlVertexArray make_vertex_array() {
  GLuint n = 0;
  glCreateVertexArrays(1, &n);
  return GlVertexArray(n);
}

void check_gl(const char* where) {
  GLenum e = glGetError();
  if (e == GL_NO_ERROR) return;
  const char* name = e == GL_OUT_OF_MEMORY                   ? "GL_OUT_OF_MEMORY"
                     : e == GL_INVALID_VALUE                 ? "GL_INVALID_VALUE"
                     : e == GL_INVALID_OPERATION             ? "GL_INVALID_OPERATION"
                     : e == GL_INVALID_ENUM                  ? "GL_INVALID_ENUM"
                     : e == GL_INVALID_FRAMEBUFFER_OPERATION ? "GL_INVALID_FRAMEBUFFER_OPERATION"
                                                             : "GL error";
  while (glGetError() != GL_NO_ERROR) {
  }
  throw std::runtime_error(std::string("OpenGL error ") + name + " in " + where);
}

namespace {

GLuint compile(const ShaderStage& stage, const std::vector<std::string>& defines) {
  std::string text = "#version 450 core\n";
  for (const auto& d : defines) text += "#define " + d + "\n";
  std::string file;
  for (const auto& f : stage.files) {
    text += "#line 1\n";
    text += shader_source(f);
    file += (file.empty() ? "" : "+") + f;
  }
  GLuint shader = glCreateShader(stage.type);
  const char* src = text.c_str();
  glShaderSource(shader, 1, &src, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    GLint n = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &n);
    std::string log(n > 0 ? n : 1, '\0');
    glGetShaderInfoLog(shader, n, nullptr, log.data());
    glDeleteShader(shader);
    throw std::runtime_error("shader " + file + " does not compile:\n" + log);
  }
  return shader;
}

}  // namespace

Program::Program(const std::vector<ShaderStage>& stages, const std::vector<std::string>& defines)
    : program_(glCreateProgram()) {
  std::vector<GLuint> shaders;
  try {
    for (const auto& stage : stages) shaders.push_back(compile(stage, defines));
  } catch (...) {
    for (GLuint s : shaders) glDeleteShader(s);
    throw;
  }
  for (GLuint s : shaders) glAttachShader(program_.get(), s);
  glLinkProgram(program_.get());
  for (GLuint s : shaders) glDeleteShader(s);
  GLint ok = 0;
  glGetProgramiv(program_.get(), GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint n = 0;
    glGetProgramiv(program_.get(), GL_INFO_LOG_LENGTH, &n);
    std::string log(n > 0 ? n : 1, '\0');
    glGetProgramInfoLog(program_.get(), n, nullptr, log.data());
    throw std::runtime_error("shader program does not link:\n" + log);
  }
}

GLint Program::uniform(const char* name) const {
  return glGetUniformLocation(program_.get(), name);
}

}  // namespace osao
