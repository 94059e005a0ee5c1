#include "render/frame/window_stats.hpp"
#include "common/channel_bins.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace gpf::render {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

WindowStats::WindowStats(WindowOptions options) : options_(std::move(options)) {
  options_.bins = std::max(options_.bins, 1);
  options_.frames = std::max(options_.frames, 1);
}

void WindowStats::add(const FrameState& s) {
  const int B = options_.bins;
  const std::size_t n = s.x.size();
  Frame f;
  f.n.assign(B, 0.0);
  f.cx.assign(B, 0.0);
  f.ux2.assign(B, 0.0);
  f.uy2.assign(B, 0.0);
  std::vector<double> my(B, 0.0);
  std::vector<int> bin(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int b = bin_index(s.y[i], s.width, B);
    bin[i] = b;
    f.n[b] += 1;
    f.cx[b] += s.vx[i];
    my[b] += s.vy[i];
  }
  f.ux.resize(options_.pdf_bins.size());
  f.uy.resize(options_.pdf_bins.size());
  for (std::size_t i = 0; i < n; ++i) {
    const int b = bin[i];
    const double ux = s.vx[i] - f.cx[b] / f.n[b], uy = s.vy[i] - my[b] / f.n[b];
    f.ux2[b] += ux * ux;
    f.uy2[b] += uy * uy;
    for (std::size_t k = 0; k < options_.pdf_bins.size(); ++k)
      if (options_.pdf_bins[k] == b + 1) {
        f.ux[k].push_back(ux);
        f.uy[k].push_back(uy);
      }
  }
  window_.push_back(std::move(f));
  while (window_.size() > static_cast<std::size_t>(options_.frames)) window_.pop_front();
}

std::vector<double> WindowStats::y_centres(double width) const {
  std::vector<double> y(options_.bins);
  for (int b = 0; b < options_.bins; ++b) y[b] = (b + 0.5) * width / options_.bins;
  return y;
}

std::vector<double> WindowStats::Ux() const {
  std::vector<double> n(options_.bins, 0.0), c(options_.bins, 0.0);
  for (const Frame& f : window_)
    for (int b = 0; b < options_.bins; ++b) n[b] += f.n[b], c[b] += f.cx[b];
  for (int b = 0; b < options_.bins; ++b) c[b] = n[b] > 0 ? c[b] / n[b] : kNaN;
  return c;
}

std::vector<double> WindowStats::T() const {
  std::vector<double> n(options_.bins, 0.0), t(options_.bins, 0.0);
  for (const Frame& f : window_)
    for (int b = 0; b < options_.bins; ++b) n[b] += f.n[b], t[b] += f.ux2[b] + f.uy2[b];
  for (int b = 0; b < options_.bins; ++b) t[b] = n[b] > 0 ? 0.5 * t[b] / n[b] : kNaN;
  return t;
}

std::vector<double> WindowStats::nu(double length, double width) const {
  std::vector<double> v(options_.bins, 0.0);
  if (window_.empty()) return std::vector<double>(options_.bins, kNaN);
  const double cell = length * width / options_.bins;
  for (const Frame& f : window_)
    for (int b = 0; b < options_.bins; ++b) v[b] += f.n[b];
  for (double& x : v) x = x / double(window_.size()) * (std::numbers::pi / 4) / cell;
  return v;
}

Pdf WindowStats::pdf(int bin, int component, int hist_bins, double max) const {
  Pdf out;
  const auto it = std::find(options_.pdf_bins.begin(), options_.pdf_bins.end(), bin);
  if (it == options_.pdf_bins.end() || hist_bins < 1 || !(max > 0)) return out;
  const std::size_t k = static_cast<std::size_t>(it - options_.pdf_bins.begin());
  double sum2 = 0;
  std::size_t count = 0;
  for (const Frame& f : window_)
    for (double u : component == 0 ? f.ux[k] : f.uy[k]) sum2 += u * u, ++count;
  out.edges.resize(hist_bins + 1);
  for (int i = 0; i <= hist_bins; ++i) out.edges[i] = -max + 2 * max * i / hist_bins;
  out.p.assign(hist_bins, 0.0);
  out.samples = count;
  if (count == 0 || !(sum2 > 0)) return out;
  out.sigma = std::sqrt(sum2 / double(count));
  for (const Frame& f : window_)
    for (double u : component == 0 ? f.ux[k] : f.uy[k]) {
      const double z = u / out.sigma;
      const int i = static_cast<int>(std::floor((z + max) / (2 * max) * hist_bins));
      if (i >= 0 && i < hist_bins) out.p[i] += 1;
    }
  // P(0) = 1: the bin that holds u = 0 (the centre one for an odd count), else the mean of the
  // two next to it.
  const double centre =
      hist_bins % 2 == 1
          ? out.p[hist_bins / 2]
          : 0.5 * (out.p[hist_bins / 2 - 1] + out.p[std::min(hist_bins / 2, hist_bins - 1)]);
  if (centre > 0)
    for (double& p : out.p) p /= centre;
  else
    std::fill(out.p.begin(), out.p.end(), 0.0);
  return out;
}

std::vector<double> WindowStats::save() const {
  // [bins, pdf bins, frames in window, then per frame: 4 B numbers, then per pdf bin: count,
  // u_x values, u_y values]
  std::vector<double> d{double(options_.bins), double(options_.pdf_bins.size()),
                        double(window_.size())};
  for (const Frame& f : window_) {
    for (const auto* v : {&f.n, &f.cx, &f.ux2, &f.uy2}) d.insert(d.end(), v->begin(), v->end());
    for (std::size_t k = 0; k < f.ux.size(); ++k) {
      d.push_back(double(f.ux[k].size()));
      d.insert(d.end(), f.ux[k].begin(), f.ux[k].end());
      d.insert(d.end(), f.uy[k].begin(), f.uy[k].end());
    }
  }
  return d;
}

void WindowStats::restore(const std::vector<double>& d) {
  const auto bad = [] { throw std::invalid_argument("overlay window: stored data do not match"); };
  const int B = options_.bins;
  const std::size_t P = options_.pdf_bins.size();
  if (d.size() < 3 || d[0] != B || d[1] != double(P)) bad();
  std::size_t pos = 3;
  const auto take = [&](std::size_t n) {
    if (pos + n > d.size()) bad();
    std::vector<double> v(d.begin() + std::ptrdiff_t(pos), d.begin() + std::ptrdiff_t(pos + n));
    pos += n;
    return v;
  };
  std::deque<Frame> w;
  const auto frames = static_cast<std::size_t>(d[2]);
  for (std::size_t j = 0; j < frames; ++j) {
    Frame f;
    f.n = take(B), f.cx = take(B), f.ux2 = take(B), f.uy2 = take(B);
    for (std::size_t k = 0; k < P; ++k) {
      const auto n = static_cast<std::size_t>(take(1)[0]);
      f.ux.push_back(take(n));
      f.uy.push_back(take(n));
    }
    w.push_back(std::move(f));
  }
  if (pos != d.size()) bad();
  window_ = std::move(w);
}

}  // namespace gpf::render
