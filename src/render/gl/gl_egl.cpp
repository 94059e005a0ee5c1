// EGL backend without any surface: EGL_PLATFORM_SURFACELESS_MESA display, a 3.3 core context
// made current with EGL_NO_SURFACE, drawing into the framebuffer object. libEGL is glvnd's
// dispatcher (no GL symbols of its own), so linking it does not disturb OSMesa.
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstring>
#include <string>

#include "render/gl/gl_context.hpp"

namespace gpf::render {

namespace {

std::string egl_error_name(EGLint e) {
  switch (e) {
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    default:
      return "EGL error " + std::to_string(e);
  }
}

[[noreturn]] void fail(const std::string& what) {
  throw GlError("egl: " + what + " (" + egl_error_name(eglGetError()) + ")");
}

void (*egl_loader(const char* name))() {
  return eglGetProcAddress(name);
}

class EglContext final : public GlContext {
 public:
  EglContext(int width, int height) : GlContext(GlBackend::egl, width, height) {
    const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!client_ext || !std::strstr(client_ext, "EGL_MESA_platform_surfaceless")) {
      throw GlError("egl: EGL_MESA_platform_surfaceless is not supported");
    }
    auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_platform_display) fail("eglGetPlatformDisplayEXT is missing");
    display_ = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display_ == EGL_NO_DISPLAY) fail("no surfaceless display");
    if (!eglInitialize(display_, nullptr, nullptr)) fail("eglInitialize failed");
    try {
      if (!eglBindAPI(EGL_OPENGL_API)) fail("eglBindAPI(EGL_OPENGL_API) failed");
      // No surface is ever made, so the config only has to allow a desktop GL context.
      const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                                       EGL_OPENGL_BIT, EGL_NONE};
      EGLConfig config = nullptr;
      EGLint count = 0;
      if (!eglChooseConfig(display_, config_attribs, &config, 1, &count) || count < 1) {
        // Some drivers list no pbuffer configs on the surfaceless platform; none is needed.
        const EGLint any[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
        if (!eglChooseConfig(display_, any, &config, 1, &count) || count < 1) {
          config = nullptr;  // EGL_KHR_no_config_context
        }
      }
      const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                        3,
                                        EGL_CONTEXT_MINOR_VERSION,
                                        3,
                                        EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                        EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                        EGL_NONE};
      context_ = eglCreateContext(display_, config ? config : EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT,
                                  context_attribs);
      if (context_ == EGL_NO_CONTEXT) fail("eglCreateContext failed for 3.3 core");
      init(&egl_loader);
    } catch (...) {
      destroy();
      throw;
    }
  }
  ~EglContext() override {
    release();
    destroy();
  }

 protected:
  void make_native_current() override {
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) {
      fail("eglMakeCurrent without a surface failed");
    }
  }
  void release_native_current() override {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }

 private:
  void destroy() {
    // release() or init() already made sure this context is not current.
    if (context_ != EGL_NO_CONTEXT) {
      eglDestroyContext(display_, context_);
      context_ = EGL_NO_CONTEXT;
    }
    // The surfaceless display is shared by every context in the process (EGL returns the same
    // handle), so it is not terminated here: that would destroy the other contexts too.
  }

  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};

}  // namespace

std::unique_ptr<GlContext> create_egl_context(int width, int height) {
  return std::make_unique<EglContext>(width, height);
}

}  // namespace gpf::render
