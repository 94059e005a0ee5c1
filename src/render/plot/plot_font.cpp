#include "render/plot/plot_font.hpp"

#include <cairo-ft.h>
#include <cairo.h>
#include <ft2build.h>
#include FT_FREETYPE_H

#include <cmath>
#include <map>
#include <mutex>

namespace gpf::render {

namespace {

// One FreeType library for the process: cairo may release a face after its PlotFont is gone
// (it caches font faces), and the face must not outlive its library. FT_New_Face on a shared
// library is not thread-safe, hence the lock.
std::mutex& library_mutex() {
  static std::mutex m;
  return m;
}
FT_Library library() {
  static FT_Library lib = [] {
    FT_Library l = nullptr;
    if (FT_Init_FreeType(&l) != 0) throw FontError("cannot initialise FreeType");
    return l;
  }();
  return lib;
}

const cairo_user_data_key_t kFaceKey{};

void done_face(void* face) {
  const std::lock_guard<std::mutex> lock(library_mutex());
  FT_Done_Face(static_cast<FT_Face>(face));
}

}  // namespace

struct PlotFont::Impl {
  cairo_font_face_t* face = nullptr;
  cairo_font_options_t* options = nullptr;
  std::map<double, cairo_scaled_font_t*> scaled;  // by size

  ~Impl() {
    for (auto& [size, f] : scaled) cairo_scaled_font_destroy(f);
    if (options) cairo_font_options_destroy(options);
    if (face) cairo_font_face_destroy(face);
  }

  cairo_scaled_font_t* at(double size) {
    auto it = scaled.find(size);
    if (it != scaled.end()) return it->second;
    cairo_matrix_t font, ctm;
    cairo_matrix_init_scale(&font, size, size);
    cairo_matrix_init_identity(&ctm);
    cairo_scaled_font_t* f = cairo_scaled_font_create(face, &font, &ctm, options);
    return scaled.emplace(size, f).first->second;
  }

  double advance(std::string_view utf8, double size) {
    cairo_text_extents_t e;
    const std::string s(utf8);
    cairo_scaled_font_text_extents(at(size), s.c_str(), &e);
    return e.x_advance;
  }
};

PlotFont::PlotFont(const std::filesystem::path& path) : impl_(std::make_unique<Impl>()) {
  if (!std::filesystem::is_regular_file(path))
    throw FontError("font not found: " + path.string() +
                    " (on Debian: apt-get install fonts-dejavu-core)");
  FT_Face ft = nullptr;
  {
    const std::lock_guard<std::mutex> lock(library_mutex());
    if (FT_New_Face(library(), path.c_str(), 0, &ft) != 0)
      throw FontError("cannot read the font " + path.string() + ": not a font FreeType can open");
  }
  impl_->face = cairo_ft_font_face_create_for_ft_face(ft, 0);
  if (cairo_font_face_set_user_data(impl_->face, &kFaceKey, ft, done_face) !=
      CAIRO_STATUS_SUCCESS) {
    cairo_font_face_destroy(impl_->face);
    impl_->face = nullptr;
    done_face(ft);
    throw FontError("cannot use the font " + path.string() + " with cairo");
  }
  // Unhinted outlines and metrics: widths proportional to the size on every surface.
  impl_->options = cairo_font_options_create();
  cairo_font_options_set_hint_style(impl_->options, CAIRO_HINT_STYLE_NONE);
  cairo_font_options_set_hint_metrics(impl_->options, CAIRO_HINT_METRICS_OFF);
  cairo_font_options_set_antialias(impl_->options, CAIRO_ANTIALIAS_GRAY);
}

PlotFont::~PlotFont() = default;

double PlotFont::width(std::string_view utf8, int px) {
  double w = 0;
  for (const MarkupRun& r : markup_runs(utf8))
    w += impl_->advance(r.utf8, r.sub ? px * kSubscriptScale : px);
  return w;
}

TextExtent PlotFont::measure(std::string_view utf8, int px) {
  cairo_font_extents_t fe;
  cairo_scaled_font_extents(impl_->at(px), &fe);
  TextExtent e;
  e.width = static_cast<int>(std::ceil(width(utf8, px) - 1e-9));
  e.ascent = static_cast<int>(std::lround(fe.ascent));
  e.descent = static_cast<int>(std::lround(fe.descent));
  return e;
}

void PlotFont::draw(cairo_t* cr, double x, double y, std::string_view utf8, int px, Rgba8 c,
                    double angle) {
  if (utf8.empty()) return;
  cairo_save(cr);
  cairo_translate(cr, x, y);
  if (angle != 0) cairo_rotate(cr, angle);
  cairo_set_source_rgba(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0, c.a / 255.0);
  cairo_set_font_face(cr, impl_->face);
  cairo_set_font_options(cr, impl_->options);
  double pen = 0;
  for (const MarkupRun& r : markup_runs(utf8)) {
    const double size = r.sub ? px * kSubscriptScale : px;
    cairo_set_font_size(cr, size);
    cairo_move_to(cr, pen, r.sub ? px * kSubscriptDrop : 0);
    cairo_show_text(cr, r.utf8.c_str());
    pen += impl_->advance(r.utf8, size);
  }
  cairo_restore(cr);
}

}  // namespace gpf::render
