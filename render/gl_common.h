#pragma once
// Internal to render/*.cpp: the GL headers (GLVND's libOpenGL, prototypes via GL_GLEXT_PROTOTYPES)
// and small helpers. Not included by any public render header, so the editor can use ImGui's own
// OpenGL loader without conflicts.
#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/gl.h>
#include <GL/glext.h>

#include <string>

namespace cw::gl {

// Throws cw::Error("OpenGL", "<what>: <error name>") when glGetError reports an error.
void check_error(const char* what);

}  // namespace cw::gl
