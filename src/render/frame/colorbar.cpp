#include "render/frame/colorbar.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace gpf::render {

std::vector<double> nice_ticks(double lo, double hi, int target, double* step_out) {
  std::vector<double> ticks;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return ticks;
  const double raw = (hi - lo) / std::max(target, 1);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double f : {1.0, 2.0, 5.0, 10.0})
    if (f * magnitude >= raw) {
      step = f * magnitude;
      break;
    }
  // A hair of tolerance so that an end that is itself a round value gets its tick.
  const double eps = 1e-9 * step;
  for (double k = std::ceil((lo - eps) / step); k * step <= hi + eps; k += 1)
    ticks.push_back(k * step);
  if (step_out) *step_out = step;
  return ticks;
}

std::string tick_label(double value, double step) {
  const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(step) + 1e-9)));
  if (std::fabs(value) < 0.5 * step) value = 0;  // no "-0.0" from round-off
  std::string s = fmt::format("{:.{}f}", std::fabs(value), decimals);
  return value < 0 ? "\u2212" + s : s;
}

std::string decade_label(int exponent) {
  static constexpr const char* kSuper[] = {"\u2070", "\u00b9", "\u00b2", "\u00b3", "\u2074",
                                           "\u2075", "\u2076", "\u2077", "\u2078", "\u2079"};
  std::string s = "10";
  if (exponent < 0) s += "\u207b";
  for (char c : std::to_string(std::abs(exponent))) s += kSuper[c - '0'];
  return s;
}

void fill_rect(Image& image, const Viewport& r, Rgba8 c) {
  const int x0 = std::max(r.x, 0), x1 = std::min(r.x + r.width, image.width);
  const int y0 = std::max(r.y, 0), y1 = std::min(r.y + r.height, image.height);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      std::uint8_t* p = &image.rgba[(static_cast<std::size_t>(y) * image.width + x) * 4];
      p[0] = c.r, p[1] = c.g, p[2] = c.b, p[3] = 255;
    }
}

int colorbar_extra_height(const ColorbarStyle& style, int bar_height) {
  // Tick marks, a line of tick labels, a gap, a line of title: line heights of DejaVu Sans are
  // about 1.17 em, rounded up generously so descenders never touch what follows.
  return colorbar_tick_length(bar_height) + style.tick_px * 13 / 10 + style.title_px / 3 +
         style.title_px * 13 / 10;
}

BarTicks colorbar_ticks(double lo, double hi, bool decades) {
  BarTicks t;
  double step = 1;
  t.at = nice_ticks(lo, hi, 5, &step);
  for (double v : t.at) t.labels.push_back(tick_label(v, step));
  if (!decades) return t;
  // Whole decades, "10⁻³", where the bar spans several (every one if nice_ticks' step is under
  // one decade); else 1, 2 and 5 times the decades as plain numbers; else round values.
  if (step < 1) {
    t.at.clear();
    for (double e = std::ceil(lo - 1e-9); e <= hi + 1e-9; e += 1) t.at.push_back(e);
  }
  t.labels.clear();
  for (double v : t.at) t.labels.push_back(decade_label(static_cast<int>(std::lround(v))));
  if (t.at.size() < 2) {
    t = {};
    for (int e = static_cast<int>(std::floor(lo)); e <= static_cast<int>(std::ceil(hi)); ++e)
      for (int m : {1, 2, 5}) {
        const double v = m * std::pow(10.0, e);
        if (std::log10(v) < lo - 1e-9 || std::log10(v) > hi + 1e-9) continue;
        t.at.push_back(std::log10(v));
        t.labels.push_back(tick_label(v, std::pow(10.0, e)));
      }
  }
  if (t.at.size() < 2) {  // under a factor of 2.5: round values, placed on the log scale
    t = {};
    double linear_step = 1;
    for (double v : nice_ticks(std::pow(10.0, lo), std::pow(10.0, hi), 4, &linear_step)) {
      t.at.push_back(std::log10(v));
      t.labels.push_back(tick_label(v, linear_step));
    }
  }
  return t;
}

int colorbar_tick_length(int bar_height) {
  return std::max(3, bar_height / 3);
}

Viewport draw_colorbar(Image& image, Font& font, const Colormap& map, double lo, double hi,
                       const Viewport& bar, std::string_view title, const ColorbarStyle& style) {
  for (int i = 0; i < bar.width; ++i) {
    const Rgba8 c = to_rgba8(map.at((i + 0.5) / bar.width));
    fill_rect(image, {bar.x + i, bar.y, 1, bar.height}, c);
  }
  // Ticks hang below the bar, so they never hide a colour.
  const BarTicks bt = colorbar_ticks(lo, hi, style.decades);
  const std::vector<double>& ticks = bt.at;
  const std::vector<std::string>& labels = bt.labels;
  const int tl = colorbar_tick_length(bar.height);
  const int label_baseline = bar.y + bar.height + tl + font.measure("0", style.tick_px).ascent;
  for (std::size_t i = 0; i < ticks.size(); ++i) {
    const double v = ticks[i];
    const int x = bar.x + static_cast<int>(std::lround((v - lo) / (hi - lo) * (bar.width - 1)));
    fill_rect(
        image,
        {x - std::max(1, bar.height / 24), bar.y + bar.height, std::max(2, bar.height / 12), tl},
        style.text);
    const std::string& label = labels[i];
    const TextExtent e = font.measure(label, style.tick_px);
    font.draw(image, x - e.width / 2, label_baseline, label, style.tick_px, style.text);
  }
  const TextExtent te = font.measure(title, style.title_px);
  const int title_top = bar.y + bar.height + tl + style.tick_px * 13 / 10 + style.title_px / 3;
  const int title_x = bar.x + (bar.width - te.width) / 2;
  font.draw(image, title_x, title_top + te.ascent, title, style.title_px, style.text);
  return {title_x, title_top, te.width, te.ascent + te.descent};
}

}  // namespace gpf::render
