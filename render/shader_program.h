#pragma once
// Internal to render/: GLSL programs loaded at run time from shaders/ (cw::resource_path), with a
// tiny `#include "file"` preprocessor for shared snippets. Compile/link errors become
// cw::Error("<shader file>", "<GL info log>").
#include <string>
#include <vector>

namespace cw {

class ShaderProgram {
 public:
  // vertex_file / fragment_file are names under shaders/ (fragment may be empty for
  // transform-feedback-only programs). feedback_varyings are captured with GL_SEPARATE_ATTRIBS.
  // defines (e.g. {"HEATMAP"}) become `#define NAME 1` after the #version line of both stages:
  // variants of one source, so a feature that is off costs nothing (software rasterisers execute
  // both sides of a branch).
  ShaderProgram(const std::string& vertex_file, const std::string& fragment_file,
                const std::vector<std::string>& feedback_varyings = {}, const std::vector<std::string>& defines = {});
  ~ShaderProgram();
  ShaderProgram(const ShaderProgram&) = delete;
  ShaderProgram& operator=(const ShaderProgram&) = delete;

  unsigned id() const { return program_; }
  void use() const;
  int uniform(const char* name) const;  // location, -1 if unused (optimised out)

 private:
  unsigned program_ = 0;
};

// Source of shaders/<name> with #include lines expanded (exposed for tests).
std::string load_shader_source(const std::string& name);

}  // namespace cw
