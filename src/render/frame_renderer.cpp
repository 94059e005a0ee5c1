#include "render/frame_renderer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace gpf::render {

namespace {
constexpr Rgba8 kText{235, 235, 235, 255};
constexpr Rgba8 kWall{150, 150, 155, 255};
constexpr Rgba8 kChannelBackground{84, 84, 92, 255};
// Room kept around the channel for the wall bands, in d: walls are drawn outside y in [0, W].
constexpr double kWallMargin = 0.3;
constexpr double kClosePacking = 0.9069;  // pi / (2 sqrt 3), hexagonal close packing of disks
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
  if (options_.colormap == "auto")
    map_ = field_is_signed(options_.field) ? &Colormap::coolwarm() : &Colormap::viridis();
  else
    map_ = &Colormap::by_name(options_.colormap);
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

const Image& FrameRenderer::render(const FrameState& s, std::string_view caption) {
  compute_field(options_.field, s, options_.bins, values_);
  if (!range_fixed_) {
    double lo = 0, hi = kClosePacking;
    // The area fraction has a natural scale, from empty to close packing; percentiles of the
    // first frame (often the uniform starting lattice) would saturate a plug that forms later.
    if (options_.field != Field::density)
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
  L.caption_px = std::clamp(H * 30 / 1000, 8, 160);
  L.caption = {margin, margin, W - 2 * margin, L.caption_px * 14 / 10};
  ColorbarStyle bar_style{std::max(7, L.caption_px * 9 / 10), L.caption_px, kText};
  const int bar_h = std::max(6, H / 45);
  const int bar_band = bar_h + colorbar_extra_height(bar_style, bar_h);
  const int top = L.caption.y + L.caption.height + margin;
  const Viewport area{margin, top, std::max(1, W - 2 * margin),
                      std::max(1, H - top - bar_band - 2 * margin)};
  const double y0 = s.walls ? -kWallMargin : 0, y1 = s.walls ? s.width + kWallMargin : s.width;
  // The whole channel, cut into k strips of length L/k stacked top to bottom when that shows
  // the disks larger: a long dilute channel (L/W ~ 50) would otherwise be a line of dots.
  const int gap = margin;
  int k = 1;
  double scale = 0;
  for (int n = 1; n <= 64; ++n) {
    const double sc = std::min(area.width / (s.length / n),
                               double(area.height - (n - 1) * gap) / (n * (y1 - y0)));
    if (sc > scale * 1.0001) {
      scale = sc;
      k = n;
    } else if (n > k + 1) {
      break;  // the scale only falls once the strips no longer fit in height
    }
  }
  // Strips exactly as large as the channel: a wider viewport would fill its sides with periodic
  // images, and the frame would seem to show more disks than there are.
  const int strip_w = std::max(1, static_cast<int>(std::ceil(s.length / k * scale)));
  const int strip_h = std::max(1, static_cast<int>(std::ceil((y1 - y0) * scale)));
  const int stack_h = k * strip_h + (k - 1) * gap;
  L.strips.clear();
  L.strip_mappings.clear();
  std::vector<Camera> cameras;
  for (int i = 0; i < k; ++i) {
    cameras.push_back({s.length * i / k, s.length * (i + 1) / k, y0, y1});
    L.strips.push_back({area.x + (area.width - strip_w) / 2,
                        area.y + (area.height - stack_h) / 2 + i * (strip_h + gap), strip_w,
                        strip_h});
    L.strip_mappings.push_back(make_mapping(cameras.back(), L.strips.back()));
  }
  L.channel = {L.strips.front().x, L.strips.front().y, strip_w, stack_h};
  L.mapping = L.strip_mappings.front();
  const int bar_w = std::clamp(strip_w, W * 2 / 5, W * 7 / 10);
  L.bar = {(W - bar_w) / 2, L.channel.y + L.channel.height + margin, bar_w, bar_h};

  const Channel channel{s.length, s.width, s.walls};
  const Disks disks{s.x, s.y, colours_, 0.5, {}};
  DiskStyle style{kWall, std::max(2.0, 0.2 * scale)};
  context_->clear(kFrameBackground);
  const GlFunctions& gl = context_->gl();
  for (int i = 0; i < k; ++i) {
    // The channel's inside a shade lighter than the frame, so its ends show where no wall does.
    const Viewport& c = L.strips[i];
    const Mapping& m = L.strip_mappings[i];
    const int inner_top = static_cast<int>(std::lround(m.py(s.width)));
    const int inner_bottom = static_cast<int>(std::lround(m.py(0)));
    gl.Enable(GL_SCISSOR_TEST);
    gl.Scissor(c.x, H - inner_bottom, c.width, std::max(0, inner_bottom - inner_top));
    gl.ClearColor(kChannelBackground.r / 255.0f, kChannelBackground.g / 255.0f,
                  kChannelBackground.b / 255.0f, 1.0f);
    gl.Clear(GL_COLOR_BUFFER_BIT);
    gl.Disable(GL_SCISSOR_TEST);
    pass_->draw(channel, disks, cameras[i], c, style);
  }
  context_->read_pixels(image_);

  const TextExtent ce = font_.measure(caption, L.caption_px);
  font_.draw(image_, L.caption.x + (L.caption.width - ce.width) / 2,
             L.caption.y + (L.caption.height + ce.ascent - ce.descent) / 2, caption, L.caption_px,
             kText);
  L.bar_title = draw_colorbar(image_, font_, *map_, lo_, hi_, L.bar, bar_title(), bar_style);
  return image_;
}

}  // namespace gpf::render
