#include "render/gl/gl_context.hpp"

#include <cstring>
#include <string>

namespace gpf::render {

namespace {
// The context last made current on this thread by make_current, so that repeated calls cost
// nothing; a context clears it when destroyed.
thread_local GlContext* current_context = nullptr;
}  // namespace

void load_gl_functions(GlFunctions& gl, GlProcLoader load, const char* backend) {
#define GPF_GL_LOAD(ret, name, params)                                                  \
  gl.name = reinterpret_cast<ret(APIENTRY*) params>(load("gl" #name));                  \
  if (!gl.name) {                                                                       \
    throw GlError(std::string(backend) + ": GL function gl" #name " is not available"); \
  }
  GPF_GL_FUNCTIONS(GPF_GL_LOAD)
#undef GPF_GL_LOAD
}

std::unique_ptr<GlContext> GlContext::create(GlBackend backend, int width, int height) {
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384) {
    throw GlError(std::string(name_of(backend)) + ": framebuffer size " + std::to_string(width) +
                  "x" + std::to_string(height) + " is outside 1..16384");
  }
  switch (backend) {
    case GlBackend::osmesa:
      return create_osmesa_context(width, height);
    case GlBackend::egl:
      return create_egl_context(width, height);
    case GlBackend::automatic:
      break;
  }
  std::string egl_error;
  try {
    return create_egl_context(width, height);
  } catch (const GlError& e) {
    egl_error = e.what();
  }
  try {
    return create_osmesa_context(width, height);
  } catch (const GlError& e) {
    throw GlError("no GL backend works: " + egl_error + "; " + e.what());
  }
}

GlContext::GlContext(GlBackend backend, int width, int height)
    : backend_(backend), width_(width), height_(height) {}

GlContext::~GlContext() = default;

std::string GlContext::description() const {
  auto str = [&](GLenum name) {
    const GLubyte* s = gl_.GetString(name);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
  };
  return str(GL_RENDERER) + ", " + str(GL_VERSION);
}

void GlContext::make_current() {
  if (current_context == this) return;
  if (current_context) current_context->release_native_current();
  current_context = nullptr;
  make_native_current();
  current_context = this;
}

void GlContext::init(GlProcLoader load) {
  try {
    make_current();
    load_gl_functions(gl_, load, std::string(name_of(backend_)).c_str());
    gl_.GenFramebuffers(1, &fbo_);
    gl_.GenRenderbuffers(1, &colour_rb_);
    gl_.BindRenderbuffer(GL_RENDERBUFFER, colour_rb_);
    gl_.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width_, height_);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_);
    gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour_rb_);
    const GLenum status = gl_.CheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
      throw GlError(std::string(name_of(backend_)) + ": framebuffer of " + std::to_string(width_) +
                    "x" + std::to_string(height_) + " is incomplete (status " +
                    std::to_string(status) + ")");
    }
    gl_.Viewport(0, 0, width_, height_);
    check("creating the framebuffer");
  } catch (...) {
    // The backend destroys its native context next; it must not stay current.
    if (current_context == this) {
      release_native_current();
      current_context = nullptr;
    }
    throw;
  }
  initialised_ = true;
}

void GlContext::release() {
  if (initialised_) {
    try {
      make_current();
      gl_.BindFramebuffer(GL_FRAMEBUFFER, 0);
      gl_.DeleteFramebuffers(1, &fbo_);
      gl_.DeleteRenderbuffers(1, &colour_rb_);
    } catch (const GlError&) {
      // Called from destructors: the context goes away regardless, and its objects with it.
    }
    initialised_ = false;
  }
  if (current_context == this) {
    release_native_current();
    current_context = nullptr;
  }
}

void GlContext::clear(Rgba8 c) {
  make_current();
  gl_.Disable(GL_SCISSOR_TEST);
  gl_.ClearColor(c.r / 255.0f, c.g / 255.0f, c.b / 255.0f, c.a / 255.0f);
  gl_.Clear(GL_COLOR_BUFFER_BIT);
}

void GlContext::read_pixels(Image& image) {
  make_current();
  if (image.width != width_ || image.height != height_) image = Image(width_, height_);
  gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
  gl_.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl_.ReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, image.rgba.data());
  check("reading pixels");
  // GL's row 0 is the bottom one; flip in place so that row 0 is the top.
  const std::size_t stride = static_cast<std::size_t>(width_) * 4;
  std::string tmp(stride, '\0');
  for (int y = 0; y < height_ / 2; ++y) {
    std::uint8_t* a = image.rgba.data() + y * stride;
    std::uint8_t* b = image.rgba.data() + (height_ - 1 - y) * stride;
    std::memcpy(tmp.data(), a, stride);
    std::memcpy(a, b, stride);
    std::memcpy(b, tmp.data(), stride);
  }
}

Image GlContext::read_pixels() {
  Image image;
  read_pixels(image);
  return image;
}

void GlContext::check(const char* what) {
  const GLenum err = gl_.GetError();
  if (err != GL_NO_ERROR) {
    throw GlError(std::string(name_of(backend_)) + ": GL error " + std::to_string(err) + " while " +
                  what);
  }
}

}  // namespace gpf::render
