#include "cli/render_command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

#include "cli/cli_error.hpp"
#include "cli/run_command.hpp"
#include "h5md/h5md_reader.hpp"
#include "io/run_folder.hpp"
#include "render/frame/fields.hpp"
#include "render/output/movie_writer.hpp"
#include "render/output/png_writer.hpp"
#include "run/frame_session.hpp"
#include "run/wave_pictures.hpp"
#include "scene/scene.hpp"

namespace gpf {

namespace {

constexpr char kSetPrefix[] = "\n# --set ";
// The name of a render in its folder's manifest, before the run it draws.
const std::string kRenderName = "gpf render ";

// Collisions per particle at time t for the caption: (2 pair + wall collisions) / N, which the
// trajectory's step (all collisions) cannot give, so it is interpolated linearly in time from
// the run's time series; 2 step / N (every collision a pair one) if there is none. A series
// that is there but cannot be read is an error (a damaged file), never a reason to fall back.
class CollisionsPerParticle {
 public:
  explicit CollisionsPerParticle(const H5mdReader& r) {
    const std::vector<std::string> names = r.series();
    if (std::find(names.begin(), names.end(), "collisions_per_particle") != names.end())
      series_ = r.read_series("collisions_per_particle");
  }
  double at(double t, std::int64_t step, double n) const {
    const auto& ts = series_.time;
    if (ts.size() < 2 || ts.size() != series_.value.size()) return 2.0 * double(step) / n;
    const auto it = std::upper_bound(ts.begin(), ts.end(), t);
    const std::size_t k = std::clamp<std::size_t>(std::size_t(it - ts.begin()), 1, ts.size() - 1);
    const double t0 = ts[k - 1], t1 = ts[k];
    const double v0 = series_.value[k - 1], v1 = series_.value[k];
    if (!(t1 > t0)) return v0;
    return v0 + (v1 - v0) * (t - t0) / (t1 - t0);
  }

 private:
  StoredSeries series_;
};

// A whole string as one number (strtod, nothing left over), or nothing. Range checks are the
// scene's: the flags become --set overrides and are validated like the scene file's keys.
std::optional<double> parse_number(const std::string& s) {
  if (s.empty() || std::isspace(static_cast<unsigned char>(s.front()))) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || errno == ERANGE) return std::nullopt;
  return v;
}

// --x-range X0,X1 and --wall-depth D as render.* overrides; false (after one error line) when
// the flag's text is not numbers, so that the TOML override never sees the raw text.
bool flag_overrides(const RenderOptions& o, std::vector<std::string>& out) {
  if (!o.x_range.empty()) {
    const auto comma = o.x_range.find(',');
    const auto x0 =
        comma == std::string::npos ? std::nullopt : parse_number(o.x_range.substr(0, comma));
    const auto x1 =
        comma == std::string::npos ? std::nullopt : parse_number(o.x_range.substr(comma + 1));
    if (!x0 || !x1) {
      print_error(fmt::format(
          "--x-range {} is not two numbers; allowed: X0,X1 in d, finite, X0 < X1, X1 - X0 <= "
          "the channel's length (render.x_range)",
          o.x_range));
      return false;
    }
    out.push_back(fmt::format("render.x_range=[{},{}]", *x0, *x1));
  }
  if (!o.wall_depth.empty()) {
    const auto d = parse_number(o.wall_depth);
    if (!d) {
      print_error(
          fmt::format("--wall-depth {} is not a number; allowed: D in d, 0 < D <= system.width "
                      "(render.wall_depth)",
                      o.wall_depth));
      return false;
    }
    out.push_back(fmt::format("render.wall_depth={}", *d));
  }
  // "waves" is resolved once the file is open (comoving_velocity_override).
  if (!o.comoving_velocity.empty() && o.comoving_velocity != "waves") {
    const auto v = parse_number(o.comoving_velocity);
    if (!v) {
      print_error(fmt::format(
          "--comoving-velocity {} is not a number or \"waves\"; allowed: V in sqrt(g d), finite "
          "(render.comoving_velocity), or waves (the phase speed of band 0 in run.h5)",
          o.comoving_velocity));
      return false;
    }
    out.push_back("render.comoving=true");
    out.push_back(fmt::format("render.comoving_velocity={}", *v));
  }
  // --movie asks for the movie whatever the stored scene said (movie.enabled).
  if (o.movie) out.push_back("movie.enabled=true");
  return true;
}

// --comoving-velocity waves: the phase speed that run.h5's [waves] analysis measured for band 0
// (the whole width), as render.* overrides; false after one error line if there is none.
bool comoving_velocity_override(const H5mdReader& reader, std::vector<std::string>& out) {
  std::optional<WaveAnalysis> a;
  try {
    a = read_wave_analysis(reader, 0);
  } catch (const std::exception& e) {
    print_error(e.what());
    return false;
  }
  if (!a || !std::isfinite(a->phase_speed)) {
    print_error(fmt::format(
        "--comoving-velocity waves: {} holds no measured phase speed (run the scene with [waves] "
        "enabled = true, long enough for its analysis); give a number instead",
        reader.path().string()));
    return false;
  }
  if (a->wave_class != WaveClass::travelling) {
    print_error(fmt::format(
        "--comoving-velocity waves: the whole width of {} is classed \"{}\", not travelling "
        "waves, so it has no phase speed to move with (gpf waves says why); give a number "
        "instead",
        reader.path().string(), wave_class_name(a->wave_class)));
    return false;
  }
  out.push_back("render.comoving=true");
  out.push_back(fmt::format("render.comoving_velocity={}", a->phase_speed));
  return true;
}

}  // namespace

void split_stored_scene(const std::string& stored, std::string& text,
                        std::vector<std::string>& overrides) {
  // gpf run wrote the scene's text and then "\n# --set X" per override, in order: peel them off
  // the end, so a "# --set" comment inside the file itself stays part of its text.
  text = stored;
  std::vector<std::string> found;
  for (;;) {
    const auto pos = text.rfind(kSetPrefix);
    if (pos == std::string::npos || text.find('\n', pos + 1) != std::string::npos) break;
    found.push_back(text.substr(pos + sizeof kSetPrefix - 1));
    text.erase(pos);
  }
  overrides.assign(found.rbegin(), found.rend());
}

int render_command(const RenderOptions& options) {
  // A run's folder stands for its run.h5, as for gpf plot and gpf export.
  RenderOptions o = options;
  if (std::filesystem::is_directory(o.run)) o.run /= "run.h5";
  // Flags first: a wrong field or backend is a usage error, whatever the file holds.
  if (!o.color.empty() && !from_name<ColorBy>(o.color)) {
    print_error(
        fmt::format("--color {} is not a field; allowed: {}", o.color, allowed_names<ColorBy>()));
    return kExitUsage;
  }
  if (!o.gl.empty() && !from_name<GlBackend>(o.gl)) {
    print_error(
        fmt::format("--gl {} is not a GL backend; allowed: {}", o.gl, allowed_names<GlBackend>()));
    return kExitUsage;
  }
  std::vector<std::string> flag_sets;
  if (!flag_overrides(o, flag_sets)) return kExitUsage;
  for (const std::string& s : o.overrides)
    if (!s.starts_with("render.") && !s.starts_with("movie.")) {
      print_error(fmt::format(
          "--set {}: gpf render changes only how frames are drawn; allowed: render.KEY=VALUE "
          "or movie.KEY=VALUE",
          s));
      return kExitUsage;
    }

  std::error_code ec;
  if (!std::filesystem::is_regular_file(o.run, ec)) {
    print_error(fmt::format("{}: no such file (gpf render takes a run's folder or its run.h5)",
                            o.run.string()));
    return kExitFailure;
  }
  std::optional<H5mdReader> reader;
  std::optional<H5mdParameters> parameters;
  try {
    reader.emplace(o.run);
    parameters = reader->parameters();
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  if (reader->frames() == 0) {
    print_error(fmt::format(
        "{}: holds no trajectory (/particles/all); gpf render needs one: run the scene with "
        "output.trajectory_every > 0",
        o.run.string()));
    return kExitFailure;
  }
  if (!parameters) {
    print_error(fmt::format("{}: holds no /parameters/scene to take the render settings from",
                            o.run.string()));
    return kExitFailure;
  }
  if (o.comoving_velocity == "waves" && !comoving_velocity_override(*reader, flag_sets))
    return kExitFailure;

  std::string text;
  std::vector<std::string> overrides;
  split_stored_scene(parameters->scene, text, overrides);
  const std::filesystem::path where = o.run.string() + ":/parameters/scene";
  Scene scene;
  try {
    // render.every only decides when gpf run draws; here the frames are the trajectory's, but
    // rules such as "spacetime needs frames" read it, so it is set to their spacing.
    const Scene stored = parse_scene(text, where, overrides);
    overrides.push_back(fmt::format("render.every={}", stored.output.trajectory_every));
    if (!o.color.empty()) overrides.push_back("render.color_by=" + o.color);
    if (!o.camera.empty()) overrides.push_back("render.camera=" + o.camera);
    overrides.insert(overrides.end(), flag_sets.begin(), flag_sets.end());
    if (!o.gl.empty()) overrides.push_back("render.gl=" + o.gl);
    overrides.insert(overrides.end(), o.overrides.begin(), o.overrides.end());
    scene = parse_scene(text, where, overrides);
  } catch (const SceneError& e) {
    print_error(e.what());
    return kExitUsage;
  }
  if (static_cast<std::size_t>(scene.engine.particles) != reader->particles()) {
    print_error(fmt::format("{}: the trajectory holds {} disks, its scene {}", o.run.string(),
                            reader->particles(), scene.engine.particles));
    return kExitFailure;
  }

  // Read before anything is written: a damaged series stops the render with nothing written.
  std::optional<CollisionsPerParticle> cpp;
  try {
    cpp.emplace(*reader);
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }

  const std::filesystem::path out = o.out.empty() ? o.run.parent_path() / "render" : o.out;
  const std::filesystem::path frames = out / "frames";
  // The output folder is kept as a run's is (io/run_folder.hpp): locked, its files listed in a
  // manifest before they are written, only those removed by --force, no link followed.
  RunOutputs outputs;
  outputs.results = false;
  outputs.frames = true;
  outputs.movie = o.movie;
  outputs.spacetime = scene.render.spacetime;
  std::optional<RunFolder> folder;
  bool created = false;
  try {
    if (std::filesystem::is_symlink(out))
      throw RunFolderError(RunFolderError::Kind::refused,
                           out.string() +
                               " is a symbolic link; gpf does not write through links: "
                               "use another --out");
    // A run's folder (the trajectory's own, or another run's) is never a render's: --force
    // there would replace the run.
    if (const auto manifest = out / RunFolder::kManifestName; std::filesystem::exists(manifest)) {
      std::ifstream in(manifest);
      const auto j = nlohmann::json::parse(in, nullptr, false);
      const bool render = j.is_object() && j.value("name", "").starts_with(kRenderName);
      if (!render)
        throw RunFolderError(RunFolderError::Kind::refused,
                             out.string() + " holds a gpf run (" + manifest.string() +
                                 "); gpf render writes only into a folder of its own: use "
                                 "another --out");
    }
    created = std::filesystem::create_directories(out);
    folder.emplace(out);
    folder->begin_new_run(outputs, o.force, kRenderName + o.run.string());
  } catch (const std::filesystem::filesystem_error& e) {
    print_error(
        fmt::format("cannot write the output directory {}: {}", out.string(), e.code().message()));
    return kExitFailure;
  } catch (const RunFolderError& e) {
    folder.reset();  // the lock file goes with it
    std::error_code ec;
    if (created) std::filesystem::remove(out, ec);  // a refusal leaves no folder it made
    print_error(e.what());
    return e.kind() == RunFolderError::Kind::refused ? kExitUsage : kExitFailure;
  }

  try {
    std::filesystem::create_directories(frames);
    FrameSession session(scene);
    std::optional<render::MovieWriter> movie;
    Snapshot snap;
    const double n = double(reader->particles());
    for (std::size_t k = 0; k < reader->frames(); ++k) {
      const std::int64_t step = reader->read_frame(k, snap);
      const render::Image& image = session.draw(snap, cpp->at(snap.time, step, n));
      folder->cover_frames(k + 1);  // listed before the file is written
      render::write_png(frames / fmt::format("frame_{:06d}.png", k), image);
      if (o.movie) {
        if (!movie) {
          render::MovieOptions mo;
          mo.crf = scene.movie.crf;
          mo.preset = scene.movie.preset;
          movie.emplace(out / "movie.mp4", image.width, image.height, scene.movie.fps, mo);
        }
        movie->add(image);
      }
    }
    if (movie) movie->close();
    session.write_spacetime(out / "spacetime.png");
    folder->finish(reader->frames());
    if (!o.quiet) {
      fmt::print("gpf: wrote {} frames to {}\n", reader->frames(), frames.string());
      if (session.has_spacetime()) fmt::print("gpf: wrote {}\n", (out / "spacetime.png").string());
      if (movie) fmt::print("gpf: wrote {}\n", (out / "movie.mp4").string());
    }
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace gpf
