#include "render/plot/overlay.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "render/frame/spacetime.hpp"
#include "render/plot/plot.hpp"
#include "render/plot/plot_draw.hpp"

namespace gpf::render {

OverlayPainter::OverlayPainter(OverlayOptions options, const std::filesystem::path& font)
    : font_(font), options_(std::move(options)) {}

OverlayPainter::~OverlayPainter() = default;

namespace {

// "bin 1 (wall)", "bin 9 (centre)", "bin 4".
std::string bin_name(int bin, int bins) {
  if (bin == 1 || bin == bins) return fmt::format("bin {} (wall)", bin);
  if (bin == (bins + 1) / 2 || bin == bins / 2 + 1) return fmt::format("bin {} (centre)", bin);
  return fmt::format("bin {}", bin);
}

// Lines and markers of a panel in a frame H pixels tall.
double line_width(int H) {
  return std::max(1.5, H / 400.0);
}
double reference_width(int H) {
  return std::max(1.0, H / 600.0);
}
double dash_length(int H) {
  return std::max(4.0, H / 100.0);
}

PlotSpec pdf_spec(const Panel& p, const WindowStats& w, int height) {
  PlotSpec s;
  const int c = p.kind == PanelKind::pdf_ux ? 0 : 1;
  s.title = fmt::format("P(u_{}/\u03c3), last {} frames", c == 0 ? "x" : "y", w.frames());
  s.x.label = fmt::format("u_{}/\u03c3", c == 0 ? "x" : "y");
  s.x.lo = -5, s.x.hi = 5;
  s.y.label = std::string(1, 'P');
  s.y.scale = AxisScale::log10;
  // Up to 10 P(0): a rough wall's bin 1 peaks at about 4 P(0) off centre (docs/reproduction.md).
  s.y.lo = 1e-3, s.y.hi = 10;
  s.style = PlotStyle::overlay(height);
  s.legend = LegendPosition::automatic;
  for (std::size_t k = 0; k < p.bins.size(); ++k) {
    const Pdf pdf = w.pdf(p.bins[k], c);
    Series curve;
    curve.label = bin_name(p.bins[k], w.options().bins);
    curve.x = pdf.edges;
    curve.y = pdf.p;
    for (double& v : curve.y)
      if (!(v > 0)) v = std::nan("");  // an empty bin breaks the line on the log axis
    curve.steps = true;
    curve.colour = series_colour(static_cast<int>(k));
    curve.line_px = line_width(height);
    s.series.push_back(std::move(curve));
  }
  // The Gaussian with P(0) = 1, for reference.
  Series g;
  g.label = "Gaussian";
  for (int i = 0; i <= 200; ++i) {
    const double x = -5 + 10.0 * i / 200;
    g.x.push_back(x);
    g.y.push_back(std::exp(-0.5 * x * x));
  }
  g.colour = {235, 235, 235, 255};
  g.line = LineStyle::dashed;
  g.line_px = reference_width(height);
  g.dash_px = dash_length(height);
  s.series.push_back(std::move(g));
  return s;
}

PlotSpec profile_spec(const Panel& p, const WindowStats& w, const OverlayOptions& o, int height) {
  PlotSpec s;
  s.style = PlotStyle::overlay(height);
  s.legend = LegendPosition::none;
  s.x.label = "y/W";
  s.x.lo = 0, s.x.hi = 1;
  Series line;
  std::vector<double> v;
  if (p.kind == PanelKind::Ux) {
    v = w.Ux();
    s.y.label = "U_x  [" + o.velocity_unit + "]";
    s.title = "streamwise velocity U_x";
  } else if (p.kind == PanelKind::T) {
    v = w.T();
    s.y.label = "T  [" + o.temperature_unit + "]";
    s.title = "granular temperature T";
    s.y.lo = 0;
  } else {
    v = w.nu(o.length, o.width);
    s.y.label = "\u03bd";
    s.title = "area fraction \u03bd";
    s.y.lo = 0;
  }
  s.title += fmt::format(", last {} frames", w.frames());
  for (double y : w.y_centres(o.width)) line.x.push_back(y / o.width);
  line.y = v;
  line.colour = series_colour(0);
  line.line_px = line_width(height);
  line.marker = Marker::circle;
  line.marker_px = std::max(4.0, height / 110.0);
  s.series.push_back(std::move(line));
  return s;
}

}  // namespace

PlotSpec nu_x_spec(const FrameState& st, double offset, bool comoving, int height) {
  PlotSpec s;
  s.style = PlotStyle::overlay(height);
  s.legend = LegendPosition::none;
  const double L = st.length;
  const int columns = std::clamp(static_cast<int>(std::lround(L)), 2, 4096);
  // The top bin includes y = W, as the statistics' bins do.
  const std::vector<double> nu =
      band_area_fraction(st, 0, std::nextafter(st.width, 2 * st.width + 1), columns, offset);
  const double dx = L / columns;
  Series line;
  double sum = 0;
  for (int m = 0; m < columns; ++m) {
    line.x.push_back((m + 0.5) * dx);
    line.y.push_back(nu[static_cast<std::size_t>(m)]);
    sum += nu[static_cast<std::size_t>(m)];
  }
  // Column centres leave half a column at each end: the periodic wrap closes the line there.
  line.x.insert(line.x.begin(), 0.0);
  line.y.insert(line.y.begin(), 0.5 * (nu.front() + nu.back()));
  line.x.push_back(L);
  line.y.push_back(0.5 * (nu.front() + nu.back()));
  line.colour = series_colour(5);
  line.line_px = std::max(1.5, height / 500.0);
  const double mean = sum / columns;
  Series m;
  m.x = {0, L};
  m.y = {mean, mean};
  m.colour = {235, 235, 235, 255};
  m.line = LineStyle::dashed;
  m.line_px = std::max(1.0, height / 750.0);
  m.dash_px = dash_length(height);
  s.series = {std::move(m), std::move(line)};
  s.x.label = comoving ? "x \u2212 X(t)  [d]" : "x  [d]";
  s.x.lo = 0, s.x.hi = L;
  s.y.label = "\u03bd";
  s.y.lo = 0, s.y.hi = kClosePacking;  // fixed, so that a movie's axis does not jump
  s.title = fmt::format("area fraction \u03bd(x), mean {:.3f}", mean);
  return s;
}

namespace {

// Lays out a panel with as much text as it has room for: the full title, then without its
// ", last N frames", then without the x axis's label (the title names the quantity), then
// without the title too; a layout is taken when its title is neither shrunk nor cut and its
// box is at least three lines of tick labels tall. Its legend goes where it hides no data, or
// is left out.
PlotLayout layout_fitting(PlotSpec& s, const Viewport& panel, PlotFont& font) {
  const std::string full = s.title, x_label = s.x.label;
  const std::string short_title = full.substr(0, full.find(", last"));
  for (int attempt = 0;; ++attempt) {
    s.title = attempt == 0 ? full : attempt < 3 ? short_title : "";
    s.x.label = attempt < 2 ? x_label : "";
    PlotLayout l = layout_plot(s, panel, font);
    const bool title_whole = l.title == s.title && l.title_px == s.style.title_px;
    if ((title_whole && l.frame.height >= 3 * s.style.tick_px) || attempt == 3) {
      // A panel too small to keep its legend off the data shows none: the curves matter more.
      if (l.legend.width > 0 && !l.legend_outside &&
          data_footprint(s, l.x, l.y, l.frame)
                  .overlaps(l.legend.x, l.legend.y, l.legend.width, l.legend.height) > 0) {
        s.legend = LegendPosition::none;
        l = layout_plot(s, panel, font);
      }
      return l;
    }
  }
}

}  // namespace

void OverlayPainter::draw(Image& image, const FrameLayout& layout) {
  viewports_ = place_panels(options_.panels, layout.width, layout.height, layout.side);
  if (!stats_ || stats_->frames() == 0) return;
  for (std::size_t i = 0; i < options_.panels.size(); ++i) {
    const Panel& p = options_.panels[i];
    // Type and lines sized from the frame, not the panel: four stacked panels would otherwise
    // get captions too small to read in a talk.
    const int H = layout.height;
    PlotSpec spec;
    if (p.kind == PanelKind::nu_x) {
      if (!frame_) continue;
      spec = nu_x_spec(*frame_, offset_, comoving_, H);
    } else if (p.kind == PanelKind::pdf_ux || p.kind == PanelKind::pdf_uy) {
      spec = pdf_spec(p, *stats_, H);
    } else {
      spec = profile_spec(p, *stats_, options_, H);
    }
    const PlotLayout l = layout_fitting(spec, viewports_[i], font_);
    draw_over_image(image, viewports_[i], [&](cairo_t* cr) { draw_plot(cr, spec, l, font_); });
  }
}

}  // namespace gpf::render
