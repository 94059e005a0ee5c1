#include "render/plot/figure_file.hpp"

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "render/output/png_writer.hpp"
#include "render/plot/plot_draw.hpp"

namespace gpf::render {

std::optional<FigureFormat> figure_format(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".png") return FigureFormat::png;
  if (ext == ".svg") return FigureFormat::svg;
  if (ext == ".pdf") return FigureFormat::pdf;
  return std::nullopt;
}

const char* extension_of(FigureFormat f) {
  return f == FigureFormat::png ? "png" : f == FigureFormat::svg ? "svg" : "pdf";
}

std::filesystem::path data_path(const std::filesystem::path& figure) {
  std::filesystem::path p = figure;
  p.replace_extension(".csv");
  return p;
}

namespace {

// "t  [√(d/g)]" -> {"t", "√(d/g)"}; no bracketed end: the label and unit 1.
std::pair<std::string, std::string> name_and_unit(const std::string& label) {
  const auto open = label.rfind('[');
  if (label.empty() || label.back() != ']' || open == std::string::npos) return {label, "1"};
  std::string name = label.substr(0, open);
  while (!name.empty() && name.back() == ' ') name.pop_back();
  return {name, label.substr(open + 1, label.size() - open - 2)};
}

// A CSV field: quoted when it holds a comma, a quote or a line break.
std::string field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string number(double v) {
  return std::isfinite(v) ? fmt::format("{:.10g}", v) : std::string();
}

std::string comment(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s;
}

}  // namespace

std::string plot_csv(const Figure& f) {
  bool images = false;
  for (const PlotSpec& s : f.specs) images = images || s.image.has_value();
  std::string out = "# " + comment(f.source) + "\n";
  out +=
      "# One row per plotted point: panel (1 = the first), series (its legend text), x and y in "
      "the units below, y_err (the error drawn; empty: none stored)" +
      std::string(images ? "; value: an image cell's value at its centre (x, y)" : "") + ".\n";
  // Every panel on the third line: three comment lines whatever the figure, so that a reader
  // skips a fixed number of lines to the header (numpy.genfromtxt's skip_header = 3).
  out += "#";
  for (std::size_t p = 0; p < f.specs.size(); ++p) {
    const PlotSpec& s = f.specs[p];
    const auto [xn, xu] = name_and_unit(s.x.label);
    const auto [yn, yu] = name_and_unit(s.y.label);
    out += fmt::format("{} panel {}{}: x = {} [{}], y = {} [{}]", p == 0 ? "" : ";", p + 1,
                       s.title.empty() ? "" : " \"" + comment(s.title) + "\"", xn, xu, yn, yu);
    if (s.image) {
      const auto [vn, vu] = name_and_unit(s.image->colorbar);
      out += fmt::format(", value = {} [{}]", vn.empty() ? "image" : vn, vu);
    }
  }
  out += "\n";
  out += images ? "panel,series,x,y,y_err,value\n" : "panel,series,x,y,y_err\n";
  const std::string tail = images ? ",\n" : "\n";
  for (std::size_t p = 0; p < f.specs.size(); ++p) {
    const PlotSpec& s = f.specs[p];
    for (const Series& ser : s.series) {
      const std::string name = ser.label.empty() ? ser.name : ser.label;
      if (name.empty()) continue;
      const std::string head = fmt::format("{},{},", p + 1, field(name));
      for (std::size_t i = 0; i < ser.y.size(); ++i) {
        double x = i < ser.x.size() ? ser.x[i] : std::nan("");
        if (ser.steps) x = i + 1 < ser.x.size() ? 0.5 * (ser.x[i] + ser.x[i + 1]) : std::nan("");
        const double e = i < ser.y_err.size() ? ser.y_err[i] : std::nan("");
        out += head + number(x) + "," + number(ser.y[i]) + "," + number(e) + tail;
      }
    }
    if (s.image) {
      const Heatmap& h = *s.image;
      const std::string head =
          fmt::format("{},{},", p + 1, field(h.colorbar.empty() ? "image" : h.colorbar));
      const double dx = (h.x1 - h.x0) / std::max(h.columns, 1);
      const double dy = (h.y1 - h.y0) / std::max(h.rows, 1);
      for (int r = 0; r < h.rows; ++r)
        for (int c = 0; c < h.columns; ++c) {
          const double v = h.values[static_cast<std::size_t>(r) * h.columns + c];
          if (!std::isfinite(v)) continue;
          out += head + number(h.x0 + (c + 0.5) * dx) + "," + number(h.y0 + (r + 0.5) * dy) + ",," +
                 number(v) + "\n";
        }
    }
  }
  return out;
}

std::string vector_figure(const Figure& f, FigureFormat format,
                          const std::filesystem::path& font_path) {
  if (format == FigureFormat::png)
    throw std::invalid_argument("vector_figure: PNG is not a vector format");
  PlotFont font(font_path);
  std::string bytes;
  const auto append = [](void* closure, const unsigned char* data, unsigned int length) {
    static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
    return CAIRO_STATUS_SUCCESS;
  };
  const double w = f.width * kPointsPerPixel, h = f.height * kPointsPerPixel;
  cairo_surface_t* surface = format == FigureFormat::svg
                                 ? cairo_svg_surface_create_for_stream(append, &bytes, w, h)
                                 : cairo_pdf_surface_create_for_stream(append, &bytes, w, h);
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> owner(surface,
                                                                           cairo_surface_destroy);
  if (format == FigureFormat::pdf) {
    cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_CREATOR, "gpf");
    if (!f.specs.empty() && !f.specs.front().title.empty())
      cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_TITLE,
                                     f.specs.front().title.c_str());
  }
  cairo_status_t status = CAIRO_STATUS_SUCCESS;
  {
    std::unique_ptr<cairo_t, decltype(&cairo_destroy)> cr(cairo_create(surface), cairo_destroy);
    cairo_scale(cr.get(), kPointsPerPixel, kPointsPerPixel);
    draw_figure(cr.get(), f.specs, f.panels, f.width, f.height, font);
    cairo_show_page(cr.get());
    status = cairo_status(cr.get());
  }
  cairo_surface_finish(surface);
  if (status == CAIRO_STATUS_SUCCESS) status = cairo_surface_status(surface);
  if (status != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error(std::string("cairo: ") + cairo_status_to_string(status));
  return bytes;
}

void write_figure(const std::filesystem::path& path, const Figure& f,
                  const std::filesystem::path& font) {
  const std::optional<FigureFormat> format = figure_format(path);
  if (!format)
    throw std::invalid_argument(
        fmt::format("{}: the extension must be one of {}", path.string(), kFigureExtensions));
  if (*format == FigureFormat::png) {
    write_png(path, render_plots(f.specs, f.panels, f.width, f.height, font));
  } else {
    std::string bytes;
    try {
      bytes = vector_figure(f, *format, font);
    } catch (const FontError&) {
      throw;
    } catch (const std::runtime_error& e) {
      throw std::runtime_error("cannot write " + path.string() + ": " + e.what());
    }
    write_file_atomically(path, bytes);
  }
  write_file_atomically(data_path(path), plot_csv(f));
}

}  // namespace gpf::render
