#pragma once
// gpf render: draws the frames of a stored trajectory (run.h5 with /particles/all) again,
// without simulating, with the run's own [render] settings unless overridden.
#include <filesystem>
#include <string>
#include <vector>

namespace gpf {

struct RenderOptions {
  std::filesystem::path run;           // DIR/run.h5
  std::filesystem::path out;           // empty: DIR/render/
  std::string color;                   // --color FIELD: render.color_by
  std::string camera;                  // --camera NAME: render.camera
  std::string x_range;                 // --x-range X0,X1: render.x_range
  std::string wall_depth;              // --wall-depth D: render.wall_depth
  std::string comoving_velocity;       // --comoving-velocity V|waves: render.comoving_velocity
  std::string gl;                      // --gl: render.gl
  std::vector<std::string> overrides;  // --set render.key=value / movie.key=value
  bool movie = false;                  // --movie: also OUT/movie.mp4
  bool force = false;                  // --force: replace what an earlier gpf render wrote to OUT
  bool quiet = false;
};

int render_command(const RenderOptions& options);

// Splits the text stored in /parameters/scene into the scene file's text and the overrides the
// run was given (gpf run appends one line "# --set KEY=VALUE" per --set).
void split_stored_scene(const std::string& stored, std::string& text,
                        std::vector<std::string>& overrides);

}  // namespace gpf
