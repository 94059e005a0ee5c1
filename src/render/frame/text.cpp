#include "render/frame/text.hpp"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <functional>
#include <string>
#include <vector>

namespace gpf::render {

namespace {

// Code points of a UTF-8 string; malformed sequences are dropped rather than thrown on, since a
// caption with one odd byte should still be drawn.
std::vector<char32_t> decode_utf8(std::string_view s) {
  std::vector<char32_t> out;
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    int len = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    if (len == 0 || i + len > s.size()) {
      ++i;
      continue;
    }
    char32_t cp = len == 1 ? c : c & (0x7F >> len);
    bool ok = true;
    for (int k = 1; k < len; ++k) {
      const auto cc = static_cast<unsigned char>(s[i + k]);
      if ((cc >> 6) != 0x2) ok = false;
      cp = (cp << 6) | (cc & 0x3F);
    }
    if (ok) out.push_back(cp);
    i += ok ? len : 1;
  }
  return out;
}

// A glyph and whether it is a subscript. Markup: '_' makes the following letters and digits (up
// to the first other character) a subscript, so "u_x", "beta_w" and "<c_x>_bin" read as in print;
// "_{...}" makes everything up to '}' one.
struct Styled {
  char32_t cp;
  bool sub;
};

std::vector<Styled> parse_markup(std::string_view s) {
  const std::vector<char32_t> cps = decode_utf8(s);
  std::vector<Styled> out;
  const auto word = [](char32_t c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
  };
  for (std::size_t i = 0; i < cps.size(); ++i) {
    if (cps[i] == '_' && i + 1 < cps.size() && cps[i + 1] == '{') {
      std::size_t j = i + 2;
      for (; j < cps.size() && cps[j] != '}'; ++j) out.push_back({cps[j], true});
      i = j;
    } else if (cps[i] == '_' && i + 1 < cps.size() && word(cps[i + 1])) {
      std::size_t j = i + 1;
      for (; j < cps.size() && word(cps[j]); ++j) out.push_back({cps[j], true});
      i = j - 1;
    } else {
      out.push_back({cps[i], false});
    }
  }
  return out;
}

// kSubscriptScale and kSubscriptDrop in whole pixels.
int sub_size(int px) {
  return std::max(1, px * 7 / 10);
}
int sub_drop(int px) {
  return px * 22 / 100;
}

void append_utf8(std::string& out, char32_t c) {
  if (c < 0x80) {
    out += static_cast<char>(c);
  } else if (c < 0x800) {
    out += static_cast<char>(0xC0 | (c >> 6));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else if (c < 0x10000) {
    out += static_cast<char>(0xE0 | (c >> 12));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (c >> 18));
    out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  }
}

}  // namespace

std::vector<MarkupRun> markup_runs(std::string_view utf8) {
  std::vector<MarkupRun> runs;
  for (const Styled& g : parse_markup(utf8)) {
    if (runs.empty() || runs.back().sub != g.sub) runs.push_back({{}, g.sub});
    append_utf8(runs.back().utf8, g.cp);
  }
  return runs;
}

struct Font::Impl {
  FT_Library library = nullptr;
  FT_Face face = nullptr;
  int size = 0;
  ~Impl() {
    if (face) FT_Done_Face(face);
    if (library) FT_Done_FreeType(library);
  }
  void set_size(int px) {
    if (px == size) return;
    FT_Set_Pixel_Sizes(face, 0, static_cast<FT_UInt>(std::max(px, 1)));
    size = px;
  }
};

Font::Font(const std::filesystem::path& path) : impl_(std::make_unique<Impl>()), path_(path) {
  if (!std::filesystem::is_regular_file(path))
    throw FontError("font not found: " + path.string() +
                    " (on Debian: apt-get install fonts-dejavu-core)");
  if (FT_Init_FreeType(&impl_->library) != 0) throw FontError("cannot initialise FreeType");
  if (FT_New_Face(impl_->library, path.c_str(), 0, &impl_->face) != 0)
    throw FontError("cannot read the font " + path.string() + ": not a font FreeType can open");
}

Font::~Font() = default;

namespace {

// Walks the glyphs of a styled string: for each, sets the face's size, loads the glyph with
// load_flags and calls visit(pen_x_26_6, baseline_offset_px, slot). Kerning applies between
// glyphs of the same size only.
template <class Visit>
long walk(FT_Face face, const std::vector<Styled>& text, int px, FT_Int32 load_flags,
          const std::function<void(int)>& set_size, Visit visit) {
  FT_UInt previous = 0;
  bool previous_sub = false;
  long pen = 0;
  for (const Styled& g : text) {
    set_size(g.sub ? sub_size(px) : px);
    const FT_UInt index = FT_Get_Char_Index(face, g.cp);
    if (previous && index && previous_sub == g.sub && FT_HAS_KERNING(face)) {
      FT_Vector k;
      FT_Get_Kerning(face, previous, index, FT_KERNING_DEFAULT, &k);
      pen += k.x;
    }
    previous = index;
    previous_sub = g.sub;
    if (FT_Load_Glyph(face, index, load_flags) != 0) continue;
    visit(pen, g.sub ? sub_drop(px) : 0, face->glyph);
    pen += face->glyph->advance.x;
  }
  return pen;
}

}  // namespace

TextExtent Font::measure(std::string_view utf8, int pixel_size) {
  impl_->set_size(pixel_size);
  FT_Face face = impl_->face;
  TextExtent e;
  e.ascent = static_cast<int>(face->size->metrics.ascender >> 6);
  e.descent = static_cast<int>(-(face->size->metrics.descender >> 6));
  const long pen = walk(
      face, parse_markup(utf8), pixel_size, FT_LOAD_DEFAULT, [&](int px) { impl_->set_size(px); },
      [](long, int, FT_GlyphSlot) {});
  e.width = static_cast<int>((pen + 63) >> 6);
  return e;
}

void Font::draw(Image& image, int x, int baseline, std::string_view utf8, int pixel_size,
                Rgba8 colour) {
  walk(
      impl_->face, parse_markup(utf8), pixel_size, FT_LOAD_RENDER,
      [&](int px) { impl_->set_size(px); },
      [&](long pen, int drop, FT_GlyphSlot g) {
        const FT_Bitmap& bm = g->bitmap;
        // Glyphs start at whole pixels: sub-pixel positioning would need FT_Outline_Translate,
        // and at caption sizes the rounding is invisible.
        const int left = x + static_cast<int>(pen >> 6) + g->bitmap_left;
        const int top = baseline + drop - g->bitmap_top;
        for (unsigned row = 0; row < bm.rows; ++row) {
          const int py = top + static_cast<int>(row);
          if (py < 0 || py >= image.height) continue;
          for (unsigned col = 0; col < bm.width; ++col) {
            const int px = left + static_cast<int>(col);
            if (px < 0 || px >= image.width) continue;
            const unsigned coverage = bm.buffer[row * bm.pitch + col];
            if (coverage == 0) continue;
            const unsigned a = coverage * colour.a / 255;
            std::uint8_t* p = &image.rgba[(static_cast<std::size_t>(py) * image.width + px) * 4];
            p[0] = static_cast<std::uint8_t>((colour.r * a + p[0] * (255 - a) + 127) / 255);
            p[1] = static_cast<std::uint8_t>((colour.g * a + p[1] * (255 - a) + 127) / 255);
            p[2] = static_cast<std::uint8_t>((colour.b * a + p[2] * (255 - a) + 127) / 255);
            p[3] = static_cast<std::uint8_t>(std::min(255u, a + p[3] * (255 - a) / 255));
          }
        }
      });
}

}  // namespace gpf::render
