#include "render/shader_program.h"

#include <fstream>
#include <sstream>

#include "core/base/error.h"
#include "core/base/resources.h"
#include "render/gl_common.h"

namespace cw {

static std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot read shader source");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

static std::string expand_includes(const std::string& name, int depth) {
  if (depth > 8) throw Error(name, "shader #include nesting too deep");
  const std::string path = resource_path("shaders/" + name);
  std::istringstream in(read_text(path));
  std::string out, line;
  while (std::getline(in, line)) {
    const auto pos = line.find("#include");
    if (pos != std::string::npos && line.find_first_not_of(" \t") == pos) {
      const auto a = line.find('"'), b = line.rfind('"');
      if (a == std::string::npos || b <= a) throw Error(path, "malformed #include line: " + line);
      out += expand_includes(line.substr(a + 1, b - a - 1), depth + 1);
    } else {
      out += line;
      out += '\n';
    }
  }
  return out;
}

std::string load_shader_source(const std::string& name) { return expand_includes(name, 0); }

// `#define NAME 1` lines after the #version line (GLSL wants #version first); `#line 2` keeps the
// GL log's line numbers those of the file.
static std::string with_defines(const std::string& name, const std::string& source,
                                const std::vector<std::string>& defines) {
  if (defines.empty()) return source;
  const auto end_of_version = source.find('\n');
  if (source.compare(0, 8, "#version") != 0 || end_of_version == std::string::npos)
    throw Error(resource_path("shaders/" + name), "shader variants need #version on the first line");
  std::string out = source.substr(0, end_of_version + 1);
  for (const auto& d : defines) out += "#define " + d + " 1\n";
  out += "#line 2\n";
  out += source.substr(end_of_version + 1);
  return out;
}

// The info log of a shader or program (getiv / getlog: glGetShaderiv + glGetShaderInfoLog or the
// program pair), without trailing NULs and newlines.
template <class GetIv, class GetLog>
static std::string info_log(GLuint object, GetIv getiv, GetLog getlog) {
  GLint length = 0;
  getiv(object, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<size_t>(length > 1 ? length : 1), '\0');
  getlog(object, length, nullptr, log.data());
  while (!log.empty() && (log.back() == '\0' || log.back() == '\n')) log.pop_back();
  return log;
}

static GLuint compile(GLenum stage, const std::string& name, const std::vector<std::string>& defines) {
  const std::string source = with_defines(name, load_shader_source(name), defines);
  GLuint shader = glCreateShader(stage);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    const std::string log = info_log(shader, glGetShaderiv, glGetShaderInfoLog);
    glDeleteShader(shader);
    throw Error(resource_path("shaders/" + name), "shader compilation failed:\n" + log);
  }
  return shader;
}

ShaderProgram::ShaderProgram(const std::string& vertex_file, const std::string& fragment_file,
                             const std::vector<std::string>& feedback_varyings,
                             const std::vector<std::string>& defines) {
  GLuint vs = compile(GL_VERTEX_SHADER, vertex_file, defines);
  GLuint fs = 0;
  try {
    if (!fragment_file.empty()) fs = compile(GL_FRAGMENT_SHADER, fragment_file, defines);
  } catch (...) {
    glDeleteShader(vs);
    throw;
  }
  program_ = glCreateProgram();
  glAttachShader(program_, vs);
  if (fs) glAttachShader(program_, fs);
  if (!feedback_varyings.empty()) {
    std::vector<const char*> names;
    for (const auto& v : feedback_varyings) names.push_back(v.c_str());
    glTransformFeedbackVaryings(program_, static_cast<GLsizei>(names.size()), names.data(), GL_SEPARATE_ATTRIBS);
  }
  glLinkProgram(program_);
  glDeleteShader(vs);
  if (fs) glDeleteShader(fs);
  GLint ok = GL_FALSE;
  glGetProgramiv(program_, GL_LINK_STATUS, &ok);
  if (!ok) {
    const std::string log = info_log(program_, glGetProgramiv, glGetProgramInfoLog);
    glDeleteProgram(program_);
    program_ = 0;
    throw Error(vertex_file + (fragment_file.empty() ? "" : " + " + fragment_file), "shader link failed:\n" + log);
  }
}

ShaderProgram::~ShaderProgram() {
  if (program_) glDeleteProgram(program_);
}

void ShaderProgram::use() const { glUseProgram(program_); }
int ShaderProgram::uniform(const char* name) const { return glGetUniformLocation(program_, name); }

}  // namespace cw
