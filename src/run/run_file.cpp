#include "run/run_file.hpp"

#include <pwd.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "common/build_info.hpp"
#include "h5md/h5md_file.hpp"

namespace gpf {
namespace {

RunScales run_scales(const EngineConfig& e) {
  const bool g = e.gravity > 0;
  return {e.width, g ? std::sqrt(e.gravity * e.width) : std::sqrt(e.temperature),
          g ? e.gravity * e.width : e.temperature, g};
}

std::string environment(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? v : "";
}

}  // namespace

// H5MD asks for the author's real name: GPF_AUTHOR if set, else the full name of the account
// (the passwd entry's comment field, up to its first comma), else the login name (USER, LOGNAME,
// the passwd entry), else "uid N". Never empty, never "unknown".
std::string run_author() {
  if (std::string a = environment("GPF_AUTHOR"); !a.empty()) return a;
  const passwd* pw = ::getpwuid(::getuid());
  if (pw && pw->pw_gecos && *pw->pw_gecos) {
    std::string gecos = pw->pw_gecos;
    gecos = gecos.substr(0, gecos.find(','));
    if (!gecos.empty()) return gecos;
  }
  for (const char* name : {"USER", "LOGNAME"})
    if (std::string a = environment(name); !a.empty()) return a;
  if (pw && pw->pw_name && *pw->pw_name) return pw->pw_name;
  return "uid " + std::to_string(::getuid());
}

std::string run_author_email() {
  return environment("GPF_AUTHOR_EMAIL");
}

void write_run_file(const std::filesystem::path& path, const RunFileContents& c) {
  const Scene& scene = c.scene;
  H5mdHeader header;
  header.author = run_author();
  header.author_email = run_author_email();
  header.creator_version = std::string(gpf_version());
  header.scales = run_scales(scene.engine);
  header.length = scene.engine.length;
  header.width = scene.engine.width;
  header.boundary_y = scene.engine.boundary_y;
  H5mdWriter w(path, header);
  // A failure on the way (a full disk, a quota) leaves no half-written file to take space: the
  // .partial is this writer's own, and the run can be resumed from its checkpoint.
  struct RemoveUnlessClosed {
    H5mdWriter& w;
    bool closed = false;
    ~RemoveUnlessClosed() {
      if (closed) return;
      std::error_code ignored;
      std::filesystem::remove(w.partial_path(), ignored);
    }
  } guard{w};
  if (c.trajectory)
    c.trajectory->read(
        c.trajectory_frames, scene.engine.length, scene.engine.width,
        [&](std::int64_t step, const Snapshot& frame, std::span<const std::int32_t> image_x,
            std::span<const std::int32_t> image_y) {
          w.append_frame(step, frame.time, frame, image_x, image_y);
        });
  // Time series as H5MD observables /observables/<name>/{step,time,value}.
  const std::vector<double>& times = c.series.time();
  for (const Observable& o : c.series.results()) {
    const std::string name = o.path.substr(o.path.find('/') + 1);
    if (name == "time") continue;
    w.describe_observable(name, o.unit, o.description);
    for (std::size_t i = 0; i < o.values.size(); ++i)
      w.append_observable(name, std::int64_t(i), times[i], o.values[i]);
  }
  w.write(c.results);
  if (c.extra) c.extra(w);
  std::string scene_text = scene.text;
  for (const auto& o : scene.overrides) scene_text += "\n# --set " + o;
  w.write_parameters(scene_text, c.command_line, scene.engine.seed, std::string(gpf_version()),
                     std::string(gpf_commit()));
  w.close();
  guard.closed = true;
}

}  // namespace gpf
