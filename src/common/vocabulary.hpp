#pragma once
// The named choices that scenes, the command line and the renderer share, each with one table
// of names: a string is turned into its enum once, where it is read, and every message that
// lists the allowed names comes from the same table.
#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gpf {

// Walls at y = 0 and y = W, or periodic across the width. x is always periodic.
enum class BoundaryY { walls, periodic };
// What a disk's colour shows.
enum class ColorBy { ux, uy, speed, cx, density };
// The colour map of the disks; automatic: cool-warm for signed fields, viridis otherwise.
enum class ColormapChoice { automatic, viridis, coolwarm };
// What a frame shows: the whole channel, a window along x, or a close-up of one wall.
enum class CameraKind { channel, window, wall };
// bottom: y = 0 (bin 1); top: y = W (the last bin).
enum class WallSide { bottom, top };
// An overlay panel: velocity distributions of some bins, a profile across the channel, or the
// area fraction along it (nu_x).
enum class PanelKind { pdf_ux, pdf_uy, Ux, T, nu, nu_x };
// The OpenGL context; automatic tries EGL, then OSMesa.
enum class GlBackend { osmesa, egl, automatic };
// The mean velocity that fluctuations are taken from (docs/model.md#fluctuations).
enum class FluctuationMean { bin_instantaneous, bin_time_averaged, channel_instantaneous };
// The frame in which the density-wave field's columns stand still.
enum class WaveFrame { mean_flow, lab };

// One overlay panel of a frame.
struct Panel {
  PanelKind kind = PanelKind::pdf_ux;
  std::vector<int> bins;        // pdf panels: one curve per bin (1-based)
  bool at_auto = true;          // stacked in the side column
  double at[4] = {0, 0, 0, 0};  // else x, y, w, h as fractions of the frame, top-left origin
};

// A band of the statistics' bins across the channel, 1-based and inclusive.
struct BinBand {
  int lo = 1, hi = 0;  // hi = 0: up to the last bin
  bool operator==(const BinBand&) const = default;
};

template <class E>
struct NameTable;  // specialised below: `what` names the kind of thing, `entries` its names

// The names of E's values, and what an E is called in messages ("is not a camera").
#define GPF_NAME_TABLE(E, what_text, ...)                                                         \
  template <>                                                                                     \
  struct NameTable<E> {                                                                           \
    static constexpr std::string_view what = what_text;                                           \
    static constexpr auto entries = std::to_array<std::pair<E, std::string_view>>({__VA_ARGS__}); \
  };

GPF_NAME_TABLE(BoundaryY, "a boundary", {BoundaryY::walls, "walls"},
               {BoundaryY::periodic, "periodic"})
GPF_NAME_TABLE(ColorBy, "a field", {ColorBy::ux, "ux"}, {ColorBy::uy, "uy"},
               {ColorBy::speed, "speed"}, {ColorBy::cx, "cx"}, {ColorBy::density, "density"})
GPF_NAME_TABLE(ColormapChoice, "a colour map", {ColormapChoice::automatic, "auto"},
               {ColormapChoice::viridis, "viridis"}, {ColormapChoice::coolwarm, "coolwarm"})
GPF_NAME_TABLE(CameraKind, "a camera", {CameraKind::channel, "channel"},
               {CameraKind::window, "window"}, {CameraKind::wall, "wall"})
GPF_NAME_TABLE(WallSide, "a wall", {WallSide::bottom, "bottom"}, {WallSide::top, "top"})
GPF_NAME_TABLE(PanelKind, "a panel kind", {PanelKind::pdf_ux, "pdf_ux"},
               {PanelKind::pdf_uy, "pdf_uy"}, {PanelKind::Ux, "Ux"}, {PanelKind::T, "T"},
               {PanelKind::nu, "nu"}, {PanelKind::nu_x, "nu_x"})
GPF_NAME_TABLE(GlBackend, "a GL backend", {GlBackend::automatic, "auto"},
               {GlBackend::osmesa, "osmesa"}, {GlBackend::egl, "egl"})
GPF_NAME_TABLE(FluctuationMean, "a fluctuation mean",
               {FluctuationMean::bin_instantaneous, "bin_instantaneous"},
               {FluctuationMean::bin_time_averaged, "bin_time_averaged"},
               {FluctuationMean::channel_instantaneous, "channel_instantaneous"})
GPF_NAME_TABLE(WaveFrame, "a frame", {WaveFrame::mean_flow, "mean_flow"}, {WaveFrame::lab, "lab"})

#undef GPF_NAME_TABLE

template <class E>
std::optional<E> from_name(std::string_view name) {
  for (const auto& [value, n] : NameTable<E>::entries)
    if (n == name) return value;
  return std::nullopt;
}

template <class E>
std::string_view name_of(E value) {
  for (const auto& [v, n] : NameTable<E>::entries)
    if (v == value) return n;
  return "?";
}

// "\"a\", \"b\" or \"c\"", the way error messages list the allowed names.
inline std::string quoted_alternatives(const std::string_view* names, std::size_t count) {
  std::string out;
  for (std::size_t i = 0; i < count; ++i) {
    if (i) out += i + 1 == count ? " or " : ", ";
    out += '"';
    out += names[i];
    out += '"';
  }
  return out;
}

template <class E>
std::string allowed_names() {
  constexpr auto& entries = NameTable<E>::entries;
  std::array<std::string_view, entries.size()> names;
  for (std::size_t i = 0; i < entries.size(); ++i) names[i] = entries[i].second;
  return quoted_alternatives(names.data(), names.size());
}

// For command-line flags: the value named, or std::invalid_argument "\"zoom\" is not a camera;
// allowed: ...".
template <class E>
E parse_choice(std::string_view name) {
  if (const auto value = from_name<E>(name)) return *value;
  // Appended piece by piece: GCC 12 warns (-Wrestrict, falsely) on chains of string operator+.
  std::string message = "\"";
  message += name;
  message += "\" is not ";
  message += NameTable<E>::what;
  message += "; allowed: ";
  message += allowed_names<E>();
  throw std::invalid_argument(message);
}

}  // namespace gpf
