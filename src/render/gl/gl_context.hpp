#pragma once
// One off-screen OpenGL 3.3+ core context behind a small interface, with two backends: OSMesa
// (Mesa's software off-screen API; removed from Mesa 25.1) and EGL without a surface
// (EGL_PLATFORM_SURFACELESS_MESA; also runs headless on GPU machines). Both render into a
// framebuffer object of the requested size, so everything above this layer is identical.
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

#include "common/vocabulary.hpp"
#include "render/frame/image.hpp"
#include "render/gl/gl_functions.hpp"

namespace gpf::render {

// Thrown when a context cannot be created or a GL call fails; the message names the backend.
class GlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class GlContext {
 public:
  // A context with an RGBA8 framebuffer of width x height pixels, made current. automatic tries
  // EGL first (it works on GPU machines and on Mesa without OSMesa), then OSMesa. Throws
  // GlError naming the backend (both, for automatic) if no context can be made.
  static std::unique_ptr<GlContext> create(GlBackend backend, int width, int height);

  virtual ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  GlBackend backend() const { return backend_; }
  int width() const { return width_; }
  int height() const { return height_; }
  const GlFunctions& gl() const { return gl_; }
  // GL_RENDERER and GL_VERSION, e.g. "llvmpipe (LLVM 15.0.6, 256 bits), 4.5 (Core Profile) ...".
  std::string description() const;

  // Makes this context current on the calling thread (cheap when it already is). Every user of
  // gl() calls this first, so that two contexts can be used alternately in one thread.
  void make_current();
  // Fills the whole framebuffer with one colour.
  void clear(Rgba8 colour);
  // Waits for drawing to finish and copies the framebuffer into image (resized as needed), top
  // row first.
  void read_pixels(Image& image);
  Image read_pixels();
  // Throws GlError naming the backend and what if glGetError reports an error.
  void check(const char* what);

 protected:
  GlContext(GlBackend backend, int width, int height);
  // GlBackend hooks: make the native context current; called by make_current.
  virtual void make_native_current() = 0;
  // Releases the native context from the thread. Called on the previous context when another
  // one is made current: OSMesa and EGL (through glvnd) keep separate notions of "current", and
  // a stale one could route calls to the wrong context.
  virtual void release_native_current() = 0;
  // Called by a backend's constructor once its native context exists: makes it current, loads
  // the function table and builds the framebuffer object.
  void init(GlProcLoader load);
  // Deletes the framebuffer object and leaves no context current; a backend's destructor calls
  // it while its native context is still alive. Never throws.
  void release();

 private:
  GlBackend backend_;
  int width_, height_;
  GlFunctions gl_;
  unsigned fbo_ = 0, colour_rb_ = 0;
  bool initialised_ = false;
};

// GlBackend factories (gl_osmesa.cpp, gl_egl.cpp); throw GlError naming the backend.
std::unique_ptr<GlContext> create_osmesa_context(int width, int height);
std::unique_ptr<GlContext> create_egl_context(int width, int height);

}  // namespace gpf::render
