// OSMesa backend. libOSMesa is opened with dlopen rather than linked, so that the binary still
// starts (and EGL still works) on systems whose Mesa no longer ships OSMesa (25.1 and later).
#include <GL/osmesa.h>
#include <dlfcn.h>

#include <string>
#include <vector>

#include "render/gl/gl_context.hpp"

namespace gpf::render {

namespace {

struct OsMesaApi {
  void* handle = nullptr;
  decltype(&OSMesaCreateContextAttribs) create_context_attribs = nullptr;
  decltype(&OSMesaMakeCurrent) make_current = nullptr;
  decltype(&OSMesaDestroyContext) destroy_context = nullptr;
  decltype(&OSMesaGetProcAddress) get_proc_address = nullptr;
};

// Loaded once per process and never closed: GL function pointers handed out stay valid.
const OsMesaApi& osmesa_api() {
  static const OsMesaApi api = [] {
    OsMesaApi a;
    for (const char* name : {"libOSMesa.so.8", "libOSMesa.so"}) {
      a.handle = dlopen(name, RTLD_NOW | RTLD_LOCAL);
      if (a.handle) break;
    }
    if (!a.handle) return a;
    a.create_context_attribs = reinterpret_cast<decltype(a.create_context_attribs)>(
        dlsym(a.handle, "OSMesaCreateContextAttribs"));
    a.make_current =
        reinterpret_cast<decltype(a.make_current)>(dlsym(a.handle, "OSMesaMakeCurrent"));
    a.destroy_context =
        reinterpret_cast<decltype(a.destroy_context)>(dlsym(a.handle, "OSMesaDestroyContext"));
    a.get_proc_address =
        reinterpret_cast<decltype(a.get_proc_address)>(dlsym(a.handle, "OSMesaGetProcAddress"));
    return a;
  }();
  return api;
}

void (*osmesa_loader(const char* name))() {
  return osmesa_api().get_proc_address(name);
}

class OsMesaContext final : public GlContext {
 public:
  OsMesaContext(int width, int height) : GlContext(GlBackend::osmesa, width, height) {
    const OsMesaApi& api = osmesa_api();
    if (!api.handle) {
      throw GlError(std::string("osmesa: cannot load libOSMesa.so.8: ") + dlerror());
    }
    if (!api.create_context_attribs || !api.make_current || !api.destroy_context ||
        !api.get_proc_address) {
      throw GlError("osmesa: libOSMesa lacks OSMesaCreateContextAttribs (Mesa too old)");
    }
    // Core profile 3.3 is what the shaders need; Mesa 22.3's llvmpipe answers with 4.5 core.
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_ACCUM_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           3,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           3,
                           0};
    ctx_ = api.create_context_attribs(attribs, nullptr);
    if (!ctx_) {
      throw GlError("osmesa: OSMesaCreateContextAttribs failed for a 3.3 core-profile context");
    }
    try {
      init(&osmesa_loader);
    } catch (...) {
      api.destroy_context(ctx_);
      throw;
    }
  }
  ~OsMesaContext() override {
    release();
    osmesa_api().destroy_context(ctx_);
  }

 protected:
  // OSMesa needs a client buffer to make a context current; drawing goes to the framebuffer
  // object, so one pixel suffices.
  void make_native_current() override {
    if (!osmesa_api().make_current(ctx_, dummy_, GL_UNSIGNED_BYTE, 1, 1)) {
      throw GlError("osmesa: OSMesaMakeCurrent failed");
    }
  }
  void release_native_current() override { osmesa_api().make_current(nullptr, nullptr, 0, 0, 0); }

 private:
  OSMesaContext ctx_ = nullptr;
  unsigned char dummy_[4] = {};
};

}  // namespace

std::unique_ptr<GlContext> create_osmesa_context(int width, int height) {
  return std::make_unique<OsMesaContext>(width, height);
}

}  // namespace gpf::render
