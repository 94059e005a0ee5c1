#pragma once
// GLSL programs built from the files in shaders/. Sources are looked up in $GPF_SHADER_DIR (if
// set), then beside an installed binary (PREFIX/share/gpf/shaders for PREFIX/bin/gpf, from
// cmake --install), then in the source tree the binary was built from (GPF_SHADER_DIR at compile
// time), and finally in the copies embedded at build time.
#include <string>
#include <string_view>

#include "render/gl/gl_context.hpp"

namespace gpf::render {

struct ShaderSource {
  std::string name;    // file name, e.g. "disk.frag"; names the shader in error messages
  std::string origin;  // path it was read from, or "embedded"
  std::string text;
};

// Throws GlError naming the shader if it is neither on disk nor embedded.
ShaderSource load_shader(std::string_view name);
// The copy of shaders/<name> embedded at build time, or nullptr if there is none.
const char* embedded_shader(std::string_view name);

// A linked vertex + fragment program, owned by one context (destroy it before the context).
class ShaderProgram {
 public:
  // Compiles and links; a failure throws GlError with the shader's name, its origin and the
  // driver's log.
  ShaderProgram(GlContext& context, const ShaderSource& vertex, const ShaderSource& fragment);
  ~ShaderProgram();
  ShaderProgram(const ShaderProgram&) = delete;
  ShaderProgram& operator=(const ShaderProgram&) = delete;

  unsigned id() const { return program_; }
  // Location of a uniform; throws GlError naming the program if the shader has none by that
  // name (a typo would otherwise silently draw nothing).
  int uniform(const char* name) const;

 private:
  GlContext& context_;
  unsigned program_ = 0;
  std::string name_;  // "disk.vert + disk.frag"
};

}  // namespace gpf::render
