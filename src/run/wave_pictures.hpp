#pragma once
// The density-wave pictures of a run (docs/plots.md#density-waves): the space-time diagram of a
// band's stored field nu(x, t) in the lab, mean-flow or waves' frame with the measured phase
// speed, and the figures of its analysis, S(k)/S_noise and P(k, omega). Used by `gpf plot
// --what spacetime|structure|spectrum` and, for DIR/spacetime.png, at the end of a run with
// [waves]. The drawing itself is render/plot/wave_plots.* on plain arrays.
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>

#include "common/vocabulary.hpp"
#include "h5md/h5md_reader.hpp"
#include "render/plot/plot.hpp"
#include "run/wave_output.hpp"
#include "scene/scene.hpp"
#include "stats/wave_analysis.hpp"

namespace gpf {

// The frame a space-time diagram is drawn in: the lab, the band's measured mean flow, or the
// waves' measured phase speed (in which a travelling wave is an upright stripe).
// measured: the frame that follows the band's own mean flow row by row, X(t) = integral of
// U_b(t) = sum j / sum nu of each row, so that a flow that still accelerates shows its waves
// as they are.
enum class SpacetimeFrame { lab, mean_flow, wave, measured };
// "lab", "mean_flow" or "wave"; throws std::invalid_argument naming the allowed ones.
SpacetimeFrame parse_spacetime_frame(const std::string& name);

// The analysis that a run stored under /observables/waves/band_<band>/analysis, as far as the
// pictures use it (k, S, S_noise, S_over_noise, omega, power, the speeds, the dominant mode);
// nullopt if the band was not analysed (too short). Throws std::runtime_error for a group that
// is there but incomplete.
std::optional<WaveAnalysis> read_wave_analysis(const H5mdReader& reader, std::size_t band);

// The band's mean flow: the analysis' if there is one, else sum j / sum nu over the field.
double band_mean_flow(const WaveBandRecord& band, const WaveAnalysis* analysis);

// "bins 1–18"
std::string band_name(const WaveBandRecord& band);

// The plots for an image height; title_prefix (e.g. the run's name) starts each title. analysis
// may be null for the lab and mean-flow diagrams (then without the phase-speed line); the waves'
// frame needs a finite phase speed (else std::invalid_argument).
render::PlotSpec wave_spacetime_spec(const WaveBandRecord& band, const WaveAnalysis* analysis,
                                     SpacetimeFrame frame, const std::string& title_prefix,
                                     int height);
render::PlotSpec wave_structure_spec(const WaveBandRecord& band, const WaveAnalysis& analysis,
                                     const std::string& title_prefix, int height);
render::PlotSpec wave_spectrum_spec(const WaveBandRecord& band, const WaveAnalysis& analysis,
                                    const std::string& title_prefix, int height);

// The colour range of nu that [render] spacetime_range asks for; nullopt for "auto" (the
// percentiles of the values).
std::optional<std::pair<double, double>> spacetime_colour_range(const Scene& scene);

// DIR/spacetime.png of a run with [waves]: band's nu(x, t) in its mean-flow frame with the
// phase-speed line, width x height pixels, coloured over `range` (nullopt: the percentiles),
// written atomically. Throws render::FontError, std::runtime_error (the PNG).
void write_wave_spacetime(const WaveBandRecord& band, const WaveAnalysis& analysis,
                          const std::filesystem::path& png, int width, int height,
                          std::optional<std::pair<double, double>> range = std::nullopt);
// The same with the range of the scene's render.spacetime_range.
void write_wave_spacetime(const WaveBandRecord& band, const WaveAnalysis& analysis,
                          const std::filesystem::path& png, const Scene& scene);

}  // namespace gpf
