#include "render/frame/frame_renderer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace gpf::render {

namespace {
constexpr Rgba8 kText{235, 235, 235, 255};
constexpr Rgba8 kWall{150, 150, 155, 255};
constexpr Rgba8 kChannelBackground{84, 84, 92, 255};
// Room kept around the channel for the wall bands, in d: walls are drawn outside y in [0, W].
constexpr double kWallMargin = 0.3;
}  // namespace

void robust_range(const std::vector<double>& values, bool symmetric, double& lo, double& hi) {
  if (symmetric) {
    std::vector<double> a(values.size());
    std::transform(values.begin(), values.end(), a.begin(), [](double v) { return std::fabs(v); });
    const double p = percentile(std::move(a), 0.98);
    lo = -p, hi = p;
  } else {
    lo = percentile(values, 0.02);
    hi = percentile(values, 0.98);
  }
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0, hi = 1;
  if (!(hi - lo > 1e-12 * std::max(1.0, std::fabs(lo)))) {
    // One value everywhere (a lattice at rest): a bar around it rather than an empty range.
    const double d = 0.05 * std::max(std::fabs(lo), 1.0);
    lo -= d, hi += d;
  }
}

std::string frame_caption(double time, std::string_view time_unit, double cpp, double e_n,
                          double nu, double beta_w) {
  std::string s = fmt::format(
      "t = {:.1f} {}      {:.4g} collisions per particle      e_n = {:g}      \u03bd = {:g}", time,
      time_unit, cpp, e_n, nu);
  // Without walls (a periodic box) the wall's roughness means nothing: NaN leaves it out.
  if (std::isfinite(beta_w)) s += fmt::format("      \u03b2_w = {:g}", beta_w);
  return s;
}

FrameRenderer::FrameRenderer(const FrameOptions& options) : options_(options), font_(options.font) {
  switch (options_.colormap) {
    case ColormapChoice::automatic:
      map_ = field_is_signed(options_.field) ? &Colormap::coolwarm() : &Colormap::viridis();
      break;
    case ColormapChoice::viridis:
      map_ = &Colormap::viridis();
      break;
    case ColormapChoice::coolwarm:
      map_ = &Colormap::coolwarm();
      break;
  }
  context_ = GlContext::create(options_.backend, options_.width, options_.height);
  pass_ = std::make_unique<DiskPass>(*context_);
  if (!options_.range_auto) fix_range(options_.range_lo, options_.range_hi);
}

FrameRenderer::~FrameRenderer() {
  pass_.reset();  // its GL objects go before the context
}

void FrameRenderer::fix_range(double lo, double hi) {
  lo_ = lo, hi_ = hi;
  range_fixed_ = true;
}

std::string FrameRenderer::bar_title() const {
  const std::string label(field_label(options_.field));
  if (field_is_velocity(options_.field)) return label + "   [" + options_.velocity_unit + "]";
  return label;
}

Image& FrameRenderer::render(const FrameState& s, std::string_view caption, double x_offset,
                             FrameOverlay* overlay) {
  compute_field(options_.field, s, options_.bins, values_);
  if (!range_fixed_) {
    double lo = 0, hi = kClosePacking;
    // The area fraction has a natural scale, from empty to close packing; percentiles of the
    // first frame (often the uniform starting lattice) would saturate a plug that forms later.
    if (options_.field != ColorBy::density)
      robust_range(values_, field_is_signed(options_.field), lo, hi);
    fix_range(lo, hi);
  }
  colours_.resize(values_.size());
  for (std::size_t i = 0; i < values_.size(); ++i) colours_[i] = map_->map8(values_[i], lo_, hi_);

  // Layout, in proportion to the frame's height so that a 960x540 still reads like a 1080p one.
  const int W = options_.width, H = options_.height;
  // From the smaller side, so a tall narrow frame keeps room for the channel.
  const int margin = std::max(2, std::min(W, H) / 60);
  FrameLayout& L = layout_;
  L.width = W, L.height = H;
  L.caption_px = std::clamp(H * 30 / 1000, 8, 160);
  L.caption = {margin, margin, W - 2 * margin, L.caption_px * 14 / 10};
  ColorbarStyle bar_style{std::max(7, L.caption_px * 9 / 10), L.caption_px, kText};
  const int bar_h = std::max(6, H / 45);
  const int bar_band = bar_h + colorbar_extra_height(bar_style, bar_h);
  const int top = L.caption.y + L.caption.height + margin;
  const int side_w =
      static_cast<int>(std::lround(std::clamp(options_.side_fraction, 0.0, 0.8) * W));
  L.side = {W - side_w, top, std::max(0, side_w - margin), std::max(0, H - top - margin)};
  const Viewport area{margin, top, std::max(1, W - side_w - 2 * margin),
                      std::max(1, H - top - bar_band - 2 * margin)};
  L.content = area;
  const WorldRect view =
      camera_rect(options_.camera, s.length, s.width, s.walls, kWallMargin, x_offset);
  L.view = view;
  const double vx0 = view.x0;
  const double vw = view.x1 - view.x0, y0 = view.y0, y1 = view.y1;
  // The view cut into k strips of length w/k stacked top to bottom when that shows the disks
  // larger: a long dilute channel (L/W ~ 50) would otherwise be a line of dots.
  const int gap = margin;
  int k = 1;
  double scale = 0;
  for (int n = 1; n <= 64; ++n) {
    const double sc =
        std::min(area.width / (vw / n), double(area.height - (n - 1) * gap) / (n * (y1 - y0)));
    if (sc > scale * 1.0001) {
      scale = sc;
      k = n;
    } else if (n > k + 1) {
      break;  // the scale only falls once the strips no longer fit in height
    }
  }
  // Strips exactly as large as the view: a wider viewport would fill its sides with periodic
  // images, and the frame would seem to show more disks than there are.
  const int strip_w = std::max(1, static_cast<int>(std::ceil(vw / k * scale)));
  const int strip_h = std::max(1, static_cast<int>(std::ceil((y1 - y0) * scale)));
  const int stack_h = k * strip_h + (k - 1) * gap;
  L.strips.clear();
  L.strip_mappings.clear();
  std::vector<Camera> cameras;
  for (int i = 0; i < k; ++i) {
    cameras.push_back({vx0 + vw * i / k, vx0 + vw * (i + 1) / k, y0, y1});
    L.strips.push_back({area.x + (area.width - strip_w) / 2,
                        area.y + (area.height - stack_h) / 2 + i * (strip_h + gap), strip_w,
                        strip_h});
    L.strip_mappings.push_back(make_mapping(cameras.back(), L.strips.back()));
  }
  L.channel = {L.strips.front().x, L.strips.front().y, strip_w, stack_h};
  L.mapping = L.strip_mappings.front();
  const int bar_w = std::clamp(strip_w, (W - side_w) * 2 / 5, (W - side_w) * 7 / 10);
  L.bar = {(W - side_w - bar_w) / 2, L.channel.y + L.channel.height + margin, bar_w, bar_h};

  const Channel channel{s.length, s.width, s.walls};
  const Disks disks{s.x, s.y, colours_, 0.5, {}};
  DiskStyle style{kWall, std::max(2.0, 0.2 * scale)};
  context_->clear(kFrameBackground);
  const GlFunctions& gl = context_->gl();
  for (int i = 0; i < k; ++i) {
    // The channel's inside a shade lighter than the frame, so its ends show where no wall does.
    const Viewport& c = L.strips[i];
    const Mapping& m = L.strip_mappings[i];
    const int inner_top = std::max(c.y, static_cast<int>(std::lround(m.py(std::min(s.width, y1)))));
    const int inner_bottom =
        std::min(c.y + c.height, static_cast<int>(std::lround(m.py(std::max(0.0, y0)))));
    gl.Enable(GL_SCISSOR_TEST);
    gl.Scissor(c.x, H - inner_bottom, c.width, std::max(0, inner_bottom - inner_top));
    gl.ClearColor(kChannelBackground.r / 255.0f, kChannelBackground.g / 255.0f,
                  kChannelBackground.b / 255.0f, 1.0f);
    gl.Clear(GL_COLOR_BUFFER_BIT);
    gl.Disable(GL_SCISSOR_TEST);
    pass_->draw(channel, disks, cameras[i], c, style);
  }
  context_->read_pixels(image_);
  draw_bins(s);
  if (overlay) overlay->draw(image_, L);

  const TextExtent ce = font_.measure(caption, L.caption_px);
  font_.draw(image_, L.caption.x + (L.caption.width - ce.width) / 2,
             L.caption.y + (L.caption.height + ce.ascent - ce.descent) / 2, caption, L.caption_px,
             kText);
  L.bar_title = draw_colorbar(image_, font_, *map_, lo_, hi_, L.bar, bar_title(), bar_style);
  return image_;
}

void FrameRenderer::draw_bins(const FrameState& s) {
  if (!options_.bin_lines && !options_.bin_numbers) return;
  const FrameLayout& L = layout_;
  const int bins = std::max(1, options_.bins);
  const double h = s.width / bins;
  for (std::size_t i = 0; i < L.strips.size(); ++i) {
    const Viewport& c = L.strips[i];
    const Mapping& m = L.strip_mappings[i];
    if (options_.bin_lines) {
      // Dashed and half transparent, over the disks: the boundaries are read against the
      // disks, and a solid line would hide the ones it crosses.
      for (int b = 1; b < bins; ++b) {
        const int py = static_cast<int>(std::floor(m.py(b * h)));
        if (py < c.y || py >= c.y + c.height) continue;
        const int dash = std::max(3, L.caption_px / 3);
        for (int px = c.x; px < c.x + c.width; ++px) {
          if (((px - c.x) / dash) % 2 == 1) continue;
          std::uint8_t* p = &image_.rgba[(static_cast<std::size_t>(py) * image_.width + px) * 4];
          for (int ch = 0; ch < 3; ++ch) p[ch] = static_cast<std::uint8_t>((p[ch] + 2 * 255) / 3);
        }
      }
    }
    if (options_.bin_numbers) {
      const int px_size = std::clamp(static_cast<int>(0.6 * h * m.scale), 6, L.caption_px);
      for (int b = 0; b < bins; ++b) {
        const double yc = (b + 0.5) * h;
        const int py = static_cast<int>(std::lround(m.py(yc)));
        if (py < c.y || py >= c.y + c.height) continue;
        const std::string label = std::to_string(b + 1);
        const TextExtent e = font_.measure(label, px_size);
        // Left of the strip where the margin holds it, else just inside its left end, with a
        // dark shadow so it reads over light disks.
        int x = c.x - e.width - px_size / 3;
        if (x < 0) x = c.x + px_size / 4;
        const int baseline = py + (e.ascent - e.descent) / 2;
        font_.draw(image_, x + 1, baseline + 1, label, px_size, {0, 0, 0, 255});
        font_.draw(image_, x, baseline, label, px_size, kText);
      }
    }
  }
}

}  // namespace gpf::render
