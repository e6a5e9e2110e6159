#include "render/context.h"

#include <cstdio>

#include "core/base/error.h"
#include "render/gl_common.h"

namespace cw {

std::string current_gl_description() {
  auto str = [](GLenum name) {
    const GLubyte* s = glGetString(name);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
  };
  return "OpenGL " + str(GL_VERSION) + " - " + str(GL_RENDERER);
}

void check_current_gl_version(const GLVersion& required, const std::string& where) {
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  if (glGetError() != GL_NO_ERROR || major == 0) {
    // GL_MAJOR_VERSION only exists from 3.0 on; older contexts fail the query.
    const GLubyte* v = glGetString(GL_VERSION);
    throw Error(where, "OpenGL context is too old (" + std::string(v ? reinterpret_cast<const char*>(v) : "unknown") +
                           "); cagewarp needs OpenGL " + std::to_string(required.major) + "." +
                           std::to_string(required.minor) + " core");
  }
  if (major < required.major || (major == required.major && minor < required.minor))
    throw Error(where, "OpenGL " + std::to_string(major) + "." + std::to_string(minor) +
                           " context is too old; cagewarp needs OpenGL " + std::to_string(required.major) +
                           "." + std::to_string(required.minor) + " core (" + current_gl_description() + ")");
}

namespace gl {

void check_error(const char* what) {
  GLenum e = glGetError();
  if (e == GL_NO_ERROR) return;
  const char* name = "unknown error";
  switch (e) {
    case GL_INVALID_ENUM: name = "GL_INVALID_ENUM"; break;
    case GL_INVALID_VALUE: name = "GL_INVALID_VALUE"; break;
    case GL_INVALID_OPERATION: name = "GL_INVALID_OPERATION"; break;
    case GL_INVALID_FRAMEBUFFER_OPERATION: name = "GL_INVALID_FRAMEBUFFER_OPERATION"; break;
    case GL_OUT_OF_MEMORY: name = "GL_OUT_OF_MEMORY (the mesh or weight matrix is too large for the GPU)"; break;
    default: break;
  }
  while (glGetError() != GL_NO_ERROR) {
  }
  throw Error("OpenGL", std::string(what) + ": " + name);
}

}  // namespace gl
}  // namespace cw
