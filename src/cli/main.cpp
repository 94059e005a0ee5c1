// gpf: event-driven simulation of gravity-driven granular channel flow of inelastic hard disks.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include "cli/bench_command.hpp"
#include "cli/cli_error.hpp"
#include "cli/export_command.hpp"
#include "cli/figures_command.hpp"
#include "cli/plot_command.hpp"
#include "cli/render_command.hpp"
#include "cli/run_command.hpp"
#include "cli/sweep_command.hpp"
#include "cli/theory_command.hpp"
#include "cli/waves_command.hpp"
#include "common/build_info.hpp"
#include "render/render_benchmark.hpp"
#include "run/stop_signal.hpp"

namespace {

// Edit distance (insertions, deletions, substitutions, and swaps of neighbours count 1).
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min(
          {d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

// "unknown command 'runn'; did you mean 'run'?", or the list of commands when none is close.
std::string unknown_command(const std::string& word, const std::vector<std::string>& names) {
  std::string best;
  std::size_t best_distance = std::string::npos;
  for (const std::string& n : names) {
    const std::size_t d = n.starts_with(word) ? 1 : edit_distance(word, n);
    if (d < best_distance) best_distance = d, best = n;
  }
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  if (best_distance <= std::max<std::size_t>(2, word.size() / 3))
    return "unknown command '" + word + "'; did you mean '" + best + "'?";
  return "unknown command '" + word + "'; commands: " + list;
}

// For a command line CLI11 refused: the first option word the command does not know and the
// closest one it does, as "; did you mean '--set'?" (empty if nothing is close).
std::string option_hint(const CLI::App& app, int argc, char** argv) {
  if (argc < 2) return {};
  const CLI::App* command = nullptr;
  for (const CLI::App* sub : app.get_subcommands({}))
    if (sub->get_name() == argv[1]) command = sub;
  if (!command) return {};
  std::vector<std::string> names;
  for (const CLI::Option* o : command->get_options())
    for (const std::string& n : o->get_lnames()) names.push_back("--" + n);
  for (int i = 2; i < argc; ++i) {
    std::string word = argv[i];
    if (!word.starts_with("--")) continue;
    word = word.substr(0, word.find('='));
    if (std::find(names.begin(), names.end(), word) != names.end()) continue;
    std::string best;
    std::size_t best_distance = std::string::npos;
    for (const std::string& n : names)
      if (const std::size_t d = edit_distance(word, n); d < best_distance)
        best_distance = d, best = n;
    if (best_distance <= std::max<std::size_t>(2, word.size() / 3))
      return "; did you mean '" + best + "' (for " + word + ")?";
    return {};
  }
  return {};
}

// One function per command: its options and help.
CLI::App* add_run(CLI::App& app, gpf::RunOptions& run) {
  CLI::App* run_cmd =
      app.add_subcommand("run", "Simulate a scene and write DIR/run.h5 and DIR/summary.json");
  run_cmd->add_option("scene", run.scene, "Scene file (TOML), see docs/scenes.md");
  run_cmd->add_option("--resume", run.resume,
                      "Continue the killed run whose checkpoint is in this directory");
  run_cmd->add_option("--out", run.out, "Output directory (default: renders/<name>/)");
  // One value per --set, so that `--set a=1 scene.toml` does not swallow the scene.
  run_cmd
      ->add_option("--set", run.overrides,
                   "Override a scene key: section.key=value (a TOML value), repeatable")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  run_cmd->add_flag("--force", run.force,
                    "Replace the run the output directory holds (removes the files its "
                    "gpf-manifest.json lists, and only those)");
  run_cmd->add_flag("--quiet,-q", run.quiet,
                    "No progress (live line or log lines) and no closing message");
  run_cmd->add_option("--gl", run.gl, "OpenGL backend for [render] frames (overrides render.gl)")
      ->check(CLI::IsMember({"auto", "osmesa", "egl"}));
  run_cmd->footer(
      "SIGTERM, SIGINT or SIGUSR1 write a checkpoint and end the run with exit status 3; "
      "gpf run --resume DIR continues it. Exit status: 0 done, 1 failure, 2 bad command line "
      "or scene, 3 stopped.");
  return run_cmd;
}

CLI::App* add_render(CLI::App& app, gpf::RenderOptions& render) {
  CLI::App* render_cmd = app.add_subcommand(
      "render", "Draw the frames of a stored trajectory (DIR/run.h5) again, without simulating");
  render_cmd->add_option("run", render.run, "The run: DIR/run.h5 or DIR, with a trajectory")
      ->required();
  render_cmd->add_option("--color", render.color,
                         "Colour disks by ux, uy, speed, cx or density (render.color_by)");
  render_cmd->add_option("--camera", render.camera,
                         "channel, window or wall (render.camera; window and wall need "
                         "--x-range)");
  render_cmd
      ->add_option("--x-range", render.x_range,
                   "The x range in d a window or wall camera shows (render.x_range)")
      ->type_name("X0,X1");
  render_cmd
      ->add_option("--wall-depth", render.wall_depth,
                   "The band of y in d next to the wall a wall camera shows (render.wall_depth)")
      ->type_name("D");
  render_cmd
      ->add_option("--comoving-velocity", render.comoving_velocity,
                   "Camera moving at V (render.comoving_velocity, with render.comoving), or "
                   "'waves': at the phase speed run.h5 measured")
      ->type_name("V|waves");
  render_cmd->add_option("--out", render.out, "Output directory (default: DIR/render/)");
  render_cmd->add_option("--gl", render.gl, "OpenGL backend: auto, osmesa or egl (render.gl)");
  render_cmd
      ->add_option("--set", render.overrides,
                   "Override a [render] or [movie] key: render.key=value, repeatable")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  render_cmd->add_flag("--movie", render.movie, "Also encode OUT/movie.mp4 from the frames");
  render_cmd->add_flag("--force", render.force,
                       "Replace what an earlier gpf render wrote to OUT (the files its "
                       "gpf-manifest.json lists, and only those)");
  render_cmd->add_flag("--quiet,-q", render.quiet, "No closing message");
  return render_cmd;
}

CLI::App* add_sweep(CLI::App& app, gpf::SweepOptions& sweep) {
  CLI::App* sweep_cmd = app.add_subcommand(
      "sweep", "Run every point of a scene's [sweep] into DIR/<point>/ and write DIR/index.json");
  sweep_cmd->add_option("scene", sweep.scene, "Scene file (TOML) with a [sweep] section")
      ->required();
  sweep_cmd->add_option("-j,--jobs", sweep.jobs, "Points run at the same time (default: cores)")
      ->check(CLI::Validator(gpf::check_at_least_one, "POSITIVE"));
  sweep_cmd->add_option("--out", sweep.out, "Output directory (default: renders/<name>/)");
  sweep_cmd
      ->add_option("--set", sweep.overrides,
                   "Override a scene key for every point: section.key=value, repeatable")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  sweep_cmd->add_flag("--quiet,-q", sweep.quiet, "Only failures on stderr");
  sweep_cmd->add_flag("--slurm", sweep.slurm,
                      "Submit the unfinished points as a Slurm job array (DIR/slurm/array.sh) "
                      "instead of running them here");
  sweep_cmd
      ->add_option("--sbatch", sweep.sbatch,
                   "With --slurm: more sbatch options for every task, e.g. "
                   "\"--time=2:00:00 --partition=short\"")
      ->type_name("ARGS");
  sweep_cmd->add_option("--throttle", sweep.throttle, "With --slurm: at most K tasks at a time")
      ->type_name("K")
      ->check(CLI::Validator(gpf::check_at_least_one, "POSITIVE"));
  sweep_cmd->add_flag("--dry-run", sweep.dry_run,
                      "With --slurm: write DIR/slurm/array.sh and print the sbatch commands, "
                      "submit nothing");
  sweep_cmd->add_flag("--status", sweep.status,
                      "Print done / running / pending / failed per point (from the folders and "
                      "Slurm); exit 0 only when all are done, 4 while Slurm still runs or queues "
                      "some");
  sweep_cmd->add_flag("--list", sweep.list,
                      "Print the points, one a line: its number and its folder");
  sweep_cmd
      ->add_option("--point", sweep.point,
                   "Run point I (0-based, as --list numbers them) here and now: skipped "
                   "when finished, resumed from its checkpoint, or started")
      ->type_name("I");
  sweep_cmd->footer("Slurm, --status, --list and --point: see docs/cluster.md.");
  return sweep_cmd;
}

CLI::App* add_bench(CLI::App& app, gpf::BenchOptions& bench, bool& bench_render) {
  CLI::App* bench_cmd = app.add_subcommand("bench", "Measure engine speed on standard cases");
  bench_cmd->add_option(
      "--only", bench.only,
      "Run only this case: a, b, c, d, scaling, memory, sc, sw or sampling (sc and sw)");
  bench_cmd->add_option("--seconds", bench.seconds, "Seconds per case")->check(CLI::PositiveNumber);
  bench_cmd
      ->add_option("--repeat", bench.repeat,
                   "Measure all cases this many times, round by round, and print the fastest of "
                   "each, with the spread")
      ->check(CLI::Range(1, 100));
  bench_cmd->add_flag("--quiet,-q", bench.quiet, "Print only the results");
  bench_cmd->add_flag("--render", bench_render,
                      "Measure the renderer instead: frames/s at 1920x1080 for N = 900 and 1e5, "
                      "PNG and H.264 separately");
  return bench_cmd;
}

CLI::App* add_plot(CLI::App& app, gpf::PlotOptions& plot) {
  CLI::App* plot_cmd = app.add_subcommand(
      "plot", "Draw one run's distributions, profiles, correlations or tails as a PNG, SVG or PDF");
  plot_cmd->add_option("file", plot.file, "The run: DIR/run.h5 or DIR")->required();
  plot_cmd
      ->add_option("--what", plot.what,
                   "vdf, profiles, gx, cxx, tails; density waves: spacetime, structure, spectrum")
      ->required();
  plot_cmd->add_option("--bins", plot.bins,
                       "Bins to draw, 1..N across the channel, 1 and N at the walls (default "
                       "1,5,9)");
  plot_cmd->add_option("--band", plot.band,
                       "Density waves: the band of [waves], 0 (the whole width, default) first");
  plot_cmd->add_option("--frame", plot.frame,
                       "spacetime: lab, mean_flow (default), wave (the phase speed's) or "
                       "measured (following the band's own mean flow)");
  plot_cmd->add_option("--out", plot.out,
                       "FILE.png, FILE.svg or FILE.pdf, its data beside it as FILE.csv (default: "
                       "DIR/plot-<what>.png)");
  plot_cmd->add_option("--size", plot.size,
                       "Image size WIDTHxHEIGHT, pixels (SVG, PDF: 0.75 pt each; default "
                       "1600x1200)");
  plot_cmd->footer(
      "In the paper's scalings: P(u/sigma)/P(0), U_x/sqrt(gW), T/(gW), nu against y/W. "
      "See docs/plots.md.");
  return plot_cmd;
}

CLI::App* add_waves(CLI::App& app, gpf::WavesOptions& waves) {
  CLI::App* waves_cmd = app.add_subcommand(
      "waves",
      "Analyse a run's density-wave field: structure factor, phase speed, kinematic waves");
  waves_cmd->add_option("file", waves.file, "The run: DIR/run.h5 or DIR (run with [waves])")
      ->required();
  waves_cmd->add_flag("--json", waves.json, "Print {\"bands\": [...]} as JSON");
  waves_cmd->add_option("--band", waves.band, "Only the stored band with bins LO,HI");
  waves_cmd->add_option("--blocks", waves.blocks, "Independent time blocks for errors (default 8)");
  waves_cmd->add_option("--lambda-min", waves.lambda_min,
                        "Shortest wavelength considered, in d (default 5)");
  waves_cmd->footer("Wavelengths in d, speeds in sqrt(g d). See docs/density-waves.md.");
  return waves_cmd;
}

CLI::App* add_figures(CLI::App& app, gpf::FiguresOptions& figures) {
  CLI::App* figures_cmd = app.add_subcommand(
      "figures", "Draw the paper's figure panels from a gpf sweep directory (DIR/index.json)");
  figures_cmd->add_option("dir", figures.dir, "Sweep output directory")->required();
  figures_cmd->add_option("--out", figures.out, "Output directory (default: DIR/figures)");
  figures_cmd->add_option("--size", figures.size, "Panel size WIDTHxHEIGHT (default 1600x1200)");
  figures_cmd->add_option("--format", figures.format,
                          "png, svg or pdf: the panels' files, each with its .csv (default png)");
  figures_cmd->add_flag("--quiet,-q", figures.quiet, "Print nothing but errors");
  figures_cmd->footer(
      "The figure (1, 2-3, 4) is told from the swept key and the walls; only finished "
      "points are drawn; DIR/figures/figures.json lists the panels. See "
      "docs/plots.md.");
  return figures_cmd;
}

CLI::App* add_export(CLI::App& app, gpf::ExportOptions& export_options) {
  CLI::App* export_cmd = app.add_subcommand(
      "export", "Write a run's stored trajectory as GSD (HOOMD, OVITO, freud) or extended XYZ");
  export_cmd->add_option("file", export_options.file, "The run: DIR/run.h5 or DIR")->required();
  export_cmd->add_option("--format", export_options.format,
                         "gsd or xyz (default: from the extension of --out)");
  export_cmd->add_option("--out", export_options.out,
                         "Output file (default: run.gsd or run.xyz beside run.h5)");
  export_cmd
      ->add_option("--frames", export_options.frames,
                   "Stored frames A:B (from A to B - 1, counted from 0), A:, :B or K (default all)")
      ->type_name("A:B");
  export_cmd->add_flag("--quiet,-q", export_options.quiet, "No closing message");
  export_cmd->add_flag("--force", export_options.force,
                       "Replace the file at --out if there is one (a regular file only)");
  export_cmd->footer(
      "GSD: the HOOMD schema, a 2-D box L x W centred on the origin, walls at y = -W/2 and W/2. "
      "XYZ: lab coordinates, Lattice and pbc=\"T F F\". See docs/export.md.");
  return export_cmd;
}

CLI::App* add_theory(CLI::App& app, gpf::TheoryOptions& theory) {
  CLI::App* theory_cmd = app.add_subcommand(
      "theory", "Solve kinetic theory's steady channel flow for a scene into DIR/theory.h5");
  theory_cmd->add_option("scene", theory.scene, "Scene file (TOML), see docs/scenes.md")
      ->required();
  theory_cmd->add_option("--out", theory.out, "Output directory (default: renders/<name>-theory/)");
  theory_cmd
      ->add_option("--set", theory.overrides,
                   "Override a scene key: section.key=value (a TOML value), repeatable")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  theory_cmd->add_flag("--json", theory.json, "Print the solution as JSON on stdout");
  theory_cmd->add_option("--points", theory.points, "Chebyshev intervals across the channel")
      ->check(CLI::Range(8, 400));
  theory_cmd->add_option("--g0", theory.contact,
                         "Pair correlation at contact: torquato (default) or henderson");
  theory_cmd->add_flag("--stability", theory.stability,
                       "Also the linear stability of the steady flow: growth rate, phase speed "
                       "and leading mode per wavenumber");
  theory_cmd
      ->add_option("--k", theory.k_range,
                   "With --stability: N wavenumbers from K1 to K2 in 1/d (default: the "
                   "channel's own, 2 pi j / L for j = 1..16)")
      ->type_name("K1:K2:N");
  theory_cmd->add_option("--compare", theory.compare,
                         "A run of the same channel (its folder or run.h5): nu, Ux and T bin by "
                         "bin against the theory, in units of the run's errors");
  theory_cmd->footer("Model, equations, wall conditions and limits: docs/theory.md.");
  return theory_cmd;
}

// Every command with its options, which parsing fills.
struct Commands {
  gpf::RunOptions run;
  gpf::RenderOptions render;
  gpf::SweepOptions sweep;
  gpf::BenchOptions bench;
  bool bench_render = false;
  gpf::PlotOptions plot;
  gpf::WavesOptions waves;
  gpf::FiguresOptions figures;
  gpf::ExportOptions export_options;
  gpf::TheoryOptions theory;
  CLI::App *run_cmd, *render_cmd, *sweep_cmd, *bench_cmd, *plot_cmd, *waves_cmd, *figures_cmd,
      *export_cmd, *theory_cmd;

  explicit Commands(CLI::App& app)
      : run_cmd(add_run(app, run)),
        render_cmd(add_render(app, render)),
        sweep_cmd(add_sweep(app, sweep)),
        bench_cmd(add_bench(app, bench, bench_render)),
        plot_cmd(add_plot(app, plot)),
        waves_cmd(add_waves(app, waves)),
        figures_cmd(add_figures(app, figures)),
        export_cmd(add_export(app, export_options)),
        theory_cmd(add_theory(app, theory)) {}

  // The parsed command's exit status.
  int dispatch() {
    if (run_cmd->parsed()) {
      gpf::install_stop_handlers();  // SIGTERM, SIGINT, SIGUSR1: checkpoint and exit 3
      return gpf::run_command(run);
    }
    if (sweep_cmd->parsed()) return gpf::sweep_command(sweep);
    if (render_cmd->parsed()) return gpf::render_command(render);
    if (bench_cmd->parsed())
      return bench_render ? gpf::render::run_render_benchmark({}) : gpf::run_bench(bench);
    if (plot_cmd->parsed()) return gpf::plot_command(plot);
    if (figures_cmd->parsed()) return gpf::figures_command(figures);
    if (waves_cmd->parsed()) return gpf::waves_command(waves);
    if (export_cmd->parsed()) return gpf::export_command(export_options);
    if (theory_cmd->parsed()) {
      theory.command_line = run.command_line;
      return gpf::theory_command(theory);
    }
    return gpf::kExitUsage;
  }
};

// An unknown command is named, with the nearest known one, before CLI11 would call it an
// unexpected argument. False once the error is printed.
bool command_word_known(CLI::App& app, int argc, char** argv) {
  std::vector<std::string> command_names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
    command_names.push_back(sub->get_name());
  if (argc < 2) {
    std::string list;
    for (const std::string& n : command_names) list += (list.empty() ? "" : ", ") + n;
    gpf::print_error("a command is needed: " + list + "; see gpf --help");
    return false;
  }
  if (const std::string first = argv[1];
      !first.starts_with("-") &&
      std::find(command_names.begin(), command_names.end(), first) == command_names.end()) {
    gpf::print_error(unknown_command(first, command_names) + "; see gpf --help");
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gpf: gravity-driven granular channel flow of inelastic hard disks"};
  app.name("gpf");
  app.set_version_flag("--version",
                       fmt::format("gpf {} (commit {})", gpf::gpf_version(), gpf::gpf_commit()),
                       "Print the version and exit");
  app.require_subcommand(1);
  Commands commands(app);
  if (!command_word_known(app, argc, argv)) return gpf::kExitUsage;

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line in gpf's own format instead of CLI11's, with the usual status for usage errors.
    gpf::print_error(std::string(e.what()) + option_hint(app, argc, argv) + "; see gpf --help");
    return gpf::kExitUsage;
  }

  gpf::RunOptions& run = commands.run;
  for (int i = 0; i < argc; ++i) run.command_line += (i ? " " : "") + std::string(argv[i]);
  if (commands.run_cmd->parsed() && run.scene.empty() == run.resume.empty()) {
    gpf::print_error("run needs a scene file or --resume DIR (not both); see gpf run --help");
    return gpf::kExitUsage;
  }
  try {
    return commands.dispatch();
  } catch (const std::exception& e) {  // the commands report their own errors; this is a backstop
    gpf::print_error(e.what());
    return gpf::kExitFailure;
  }
}
