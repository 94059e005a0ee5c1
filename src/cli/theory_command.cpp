#include "cli/theory_command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <sstream>

#include "cli/cli_error.hpp"
#include "cli/render_command.hpp"
#include "cli/run_command.hpp"
#include "common/build_info.hpp"
#include "common/units.hpp"
#include "h5md/h5md_file.hpp"
#include "h5md/h5md_reader.hpp"
#include "run/run_file.hpp"
#include "scene/scene.hpp"
#include "theory/channel_flow.hpp"
#include "theory/stability.hpp"

namespace gpf {
namespace {

using theory::ChannelFlowSolution;

std::vector<double> to_vector(const Eigen::VectorXd& v) {
  return {v.data(), v.data() + v.size()};
}

// Bin means of a profile over the scene's strips [k W / bins, (k + 1) W / bins), to set beside
// run.h5's profiles.
std::vector<double> bin_means(const ChannelFlowSolution& s, const Eigen::VectorXd& f, int bins) {
  std::vector<double> out(bins);
  const double w = s.params.width;
  for (int k = 0; k < bins; ++k) out[k] = s.grid.mean_over(f, k * w / bins, (k + 1) * w / bins);
  return out;
}

struct Profile {
  const char* name;
  const Eigen::VectorXd* values;
  const char* unit;
  const char* description;
};

std::vector<Profile> profiles(const ChannelFlowSolution& s, const Eigen::VectorXd& y) {
  return {
      {"y", &y, unit::length, "Chebyshev-Lobatto points across the channel, 0 and W the walls"},
      {"nu", &s.nu, unit::dimensionless, "area fraction"},
      {"Ux", &s.velocity, unit::velocity, "mean velocity along gravity"},
      {"T", &s.temperature, unit::temperature, "granular temperature per degree of freedom"},
      {"pressure", &s.pressure, unit::stress, "p = rho T (1 + (1 + e_n) nu g0), uniform"},
      {"shear_stress", &s.shear_stress, unit::stress, "sigma_xy = mu dUx/dy"},
      {"viscosity", &s.viscosity, "m tau-1", "shear viscosity mu"},
      {"conductivity", &s.conductivity, unit::rate, "thermal conductivity lambda (T as an energy)"},
      {"dissipation", &s.dissipation, "m tau-3", "collisional loss of fluctuation energy per area"},
      {"heat_flux", &s.heat_flux, "m d tau-3", "q_y = -lambda dT/dy"},
      {"g0", &s.g0, unit::dimensionless, "pair correlation at contact used by the theory"},
      {"Kn", &s.knudsen, unit::dimensionless,
       "pi / (8 sqrt 2 nu g0) / W with Henderson's g0, as profiles/Kn_enskog of run.h5"},
  };
}

struct Scalar {
  const char* name;
  double value;
  const char* unit;
  const char* description;
};

std::vector<Scalar> scalars(const ChannelFlowSolution& s) {
  return {
      {"normal_stress", s.normal_stress, unit::stress, "the uniform p_yy"},
      {"slip_velocity", s.slip_velocity[0], unit::velocity, "Ux at the walls"},
      {"wall_shear_stress", s.wall_shear[0], unit::stress, "x-momentum each wall takes"},
      {"wall_dissipation", s.wall_dissipation[0], "m d tau-3", "energy lost at each wall"},
      {"bulk_dissipation", s.bulk_dissipation, "m d tau-3", "collisional loss over the width"},
      {"gravity_work", s.gravity_work, "m d tau-3", "integral of rho g Ux over the width"},
      {"weight", s.weight, "m tau-2", "integral of rho g over the width"},
      {"mass_flux", s.mass_flux, "m tau-1", "integral of rho Ux over the width"},
      {"mean_area_fraction", s.mean_area_fraction, unit::dimensionless, "mean of nu over [0, W]"},
      {"residual", s.residual, unit::dimensionless, "largest scaled residual of the equations"},
  };
}

// "K1:K2:N": N wavenumbers evenly from K1 to K2 (N = 1: K1 alone). Empty: the channel's own.
std::vector<double> wavenumbers(const std::string& range, double length) {
  std::vector<double> ks;
  if (range.empty()) {
    for (int j = 1; j <= 16; ++j) ks.push_back(2 * std::numbers::pi * j / length);
    return ks;
  }
  double k1 = 0, k2 = 0;
  int n = 0;
  char c1 = 0, c2 = 0;
  std::istringstream in(range);
  if (!(in >> k1 >> c1 >> k2 >> c2 >> n) || c1 != ':' || c2 != ':' || !in.eof() || n < 1 ||
      n > 1000 || !(k1 >= 0) || !(k2 >= k1))
    throw std::invalid_argument(fmt::format(
        "--k {}: expected K1:K2:N with 0 <= K1 <= K2 and 1 <= N <= 1000, e.g. 0.05:1:20", range));
  for (int j = 0; j < n; ++j) ks.push_back(n == 1 ? k1 : k1 + (k2 - k1) * j / (n - 1));
  return ks;
}

struct StabilityScan {
  std::vector<double> k, growth, speed, unresolved;
  theory::StabilityResult most_unstable;
};

StabilityScan scan(const ChannelFlowSolution& s, const std::vector<double>& ks) {
  StabilityScan out;
  const theory::BaseState base = theory::base_of(s);
  bool first = true;
  for (double k : ks) {
    theory::StabilityResult r = theory::linear_stability(base, k);
    out.k.push_back(k), out.growth.push_back(r.growth_rate), out.speed.push_back(r.phase_speed);
    out.unresolved.push_back(r.unresolved_growth_rate);
    if (first || r.growth_rate > out.most_unstable.growth_rate) out.most_unstable = std::move(r);
    first = false;
  }
  return out;
}

std::vector<double> parts(const Eigen::VectorXcd& v, bool imaginary) {
  std::vector<double> out(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) out[i] = imaginary ? v[i].imag() : v[i].real();
  return out;
}

void write_theory_file(const std::filesystem::path& path, const Scene& scene,
                       const ChannelFlowSolution& s, const StabilityScan* stab,
                       const std::string& command_line) {
  H5mdHeader header;
  header.author = run_author();
  header.author_email = run_author_email();
  header.creator_version = std::string(gpf_version());
  const EngineConfig& e = scene.engine;
  header.scales = {e.width, std::sqrt(e.gravity * e.width), e.gravity * e.width, true};
  header.length = e.length;
  header.width = e.width;
  header.boundary_y = e.boundary_y;
  H5mdWriter w(path, header);
  std::vector<Observable> out;
  const std::size_t m = std::size_t(s.grid.n + 1);
  const Eigen::VectorXd y = s.grid.y;
  for (const Profile& p : profiles(s, y))
    out.push_back({std::string("theory/profiles/") + p.name,
                   {m},
                   to_vector(*p.values),
                   p.unit,
                   p.description});
  const int bins = scene.stats.bins;
  std::vector<double> centres(bins);
  for (int k = 0; k < bins; ++k) centres[k] = (k + 0.5) * e.width / bins;
  out.push_back({"theory/bins/y", {std::size_t(bins)}, centres, unit::length, "bin centres"});
  out.push_back({"theory/bins/nu",
                 {std::size_t(bins)},
                 bin_means(s, s.nu, bins),
                 unit::dimensionless,
                 "nu averaged over each of the scene's bins"});
  out.push_back({"theory/bins/Ux",
                 {std::size_t(bins)},
                 bin_means(s, s.velocity, bins),
                 unit::velocity,
                 "Ux averaged over each bin"});
  out.push_back({"theory/bins/T",
                 {std::size_t(bins)},
                 bin_means(s, s.temperature, bins),
                 unit::temperature,
                 "T averaged over each bin"});
  for (const Scalar& c : scalars(s))
    out.push_back({std::string("theory/") + c.name, {}, {c.value}, c.unit, c.description});
  if (stab) {
    const std::size_t nk = stab->k.size();
    out.push_back({"theory/stability/k",
                   {nk},
                   stab->k,
                   unit::inverse_length,
                   "wavenumbers along x; perturbations ~ exp(i k x + s t)"});
    out.push_back({"theory/stability/growth_rate",
                   {nk},
                   stab->growth,
                   unit::rate,
                   "Re s of the leading mode"});
    out.push_back({"theory/stability/phase_speed",
                   {nk},
                   stab->speed,
                   unit::velocity,
                   "-Im s / k of the leading mode"});
    out.push_back({"theory/stability/unresolved_growth_rate",
                   {nk},
                   stab->unresolved,
                   unit::rate,
                   "largest Re s of the modes left out as unresolved (-inf: none)"});
    const theory::StabilityMode& mode = stab->most_unstable.leading;
    const std::string lead = "theory/stability/leading_mode/";
    out.push_back({lead + "k",
                   {},
                   {stab->most_unstable.k},
                   unit::inverse_length,
                   "the wavenumber of largest growth rate"});
    out.push_back({lead + "s_real", {}, {mode.s.real()}, unit::rate, "Re s"});
    out.push_back({lead + "s_imag", {}, {mode.s.imag()}, unit::rate, "Im s"});
    const std::pair<const char*, const Eigen::VectorXcd*> fields[] = {
        {"nu", &mode.nu}, {"Ux", &mode.ux}, {"Uy", &mode.uy}, {"T", &mode.t}};
    for (const auto& [name, v] : fields)
      for (bool im : {false, true})
        out.push_back({lead + name + (im ? "_imag" : "_real"),
                       {m},
                       parts(*v, im),
                       "1",
                       "eigenvector on theory/profiles/y, largest component 1"});
  }
  w.write(out);
  w.write_attributes(
      "theory",
      {{"model", std::string("Navier-Stokes-order kinetic theory of smooth inelastic disks, "
                             "docs/theory.md")},
       {"contact",
        std::string(s.params.contact == theory::ContactModel::torquato ? "torquato" : "henderson")},
       {"points", s.grid.n},
       {"iterations", s.iterations},
       {"continuation", s.continuation.empty() ? std::string("none") : s.continuation},
       {"continuation_steps", s.continuation_steps}});
  std::string scene_text = scene.text;
  for (const auto& o : scene.overrides) scene_text += "\n# --set " + o;
  w.write_parameters(scene_text, command_line, e.seed, std::string(gpf_version()),
                     std::string(gpf_commit()));
  w.close();
}

nlohmann::json to_json(const Scene& scene, const ChannelFlowSolution& s,
                       const StabilityScan* stab) {
  nlohmann::json j;
  j["scene"] = scene.path.string();
  j["parameters"] = {{"width", s.params.width},   {"area_fraction", s.params.area_fraction},
                     {"e_n", s.params.e_n},       {"e_w", s.params.e_w},
                     {"beta_w", s.params.beta_w}, {"gravity", s.params.gravity}};
  j["solver"] = {{"points", s.grid.n},
                 {"iterations", s.iterations},
                 {"continuation", s.continuation.empty() ? "none" : s.continuation},
                 {"continuation_steps", s.continuation_steps},
                 {"residual", s.residual}};
  for (const Scalar& c : scalars(s)) j[c.name] = c.value;
  const Eigen::VectorXd y = s.grid.y;
  for (const Profile& p : profiles(s, y)) j["profiles"][p.name] = to_vector(*p.values);
  const int bins = scene.stats.bins;
  j["bins"]["nu"] = bin_means(s, s.nu, bins);
  j["bins"]["Ux"] = bin_means(s, s.velocity, bins);
  j["bins"]["T"] = bin_means(s, s.temperature, bins);
  if (stab) {
    for (std::size_t i = 0; i < stab->k.size(); ++i)
      j["stability"]["modes"].push_back(
          {{"k", stab->k[i]},
           {"growth_rate", stab->growth[i]},
           {"phase_speed", stab->speed[i]},
           {"unresolved_growth_rate", std::isfinite(stab->unresolved[i])
                                          ? nlohmann::json(stab->unresolved[i])
                                          : nlohmann::json(nullptr)}});
    const theory::StabilityMode& mode = stab->most_unstable.leading;
    j["stability"]["leading_mode"] = {{"k", stab->most_unstable.k},
                                      {"s", {mode.s.real(), mode.s.imag()}},
                                      {"nu_abs", to_vector(mode.nu.cwiseAbs())},
                                      {"Ux_abs", to_vector(mode.ux.cwiseAbs())},
                                      {"Uy_abs", to_vector(mode.uy.cwiseAbs())},
                                      {"T_abs", to_vector(mode.t.cwiseAbs())}};
  }
  return j;
}

std::string set_key(const std::string& argument) {
  std::string key = argument.substr(0, argument.find('='));
  std::erase_if(key, [](unsigned char c) { return std::isspace(c); });
  return key;
}

}  // namespace

namespace {

// The run's bin profiles against the theory's bin means, in units of the run's errors: printed a
// line per bin, and returned as JSON. The run must be of the same channel (W, nu, bins).
nlohmann::ordered_json compare_with_run(const std::filesystem::path& run_path, const Scene& scene,
                                        const ChannelFlowSolution& s) {
  std::filesystem::path file = run_path;
  if (std::filesystem::is_directory(file)) file /= "run.h5";
  const H5mdReader run(file);
  const int bins = scene.stats.bins;
  const auto read = [&](const std::string& name) {
    const std::vector<double> v = run.read("profiles/" + name).values;
    if (v.size() != std::size_t(bins))
      throw std::runtime_error(fmt::format(
          "{}: profiles/{} has {} bins, the scene {} (stats.bins): not the same channel",
          file.string(), name, v.size(), bins));
    return v;
  };
  const std::optional<H5mdParameters> params = run.parameters();
  if (params) {
    std::string text;
    std::vector<std::string> overrides;
    split_stored_scene(params->scene, text, overrides);
    const Scene other = parse_scene(text, file.string() + ":/parameters/scene", overrides);
    if (other.engine.width != scene.engine.width || other.area_fraction != scene.area_fraction ||
        other.engine.e_n != scene.engine.e_n || other.engine.beta_w != scene.engine.beta_w ||
        other.engine.e_w != scene.engine.e_w)
      throw std::runtime_error(fmt::format(
          "{} is a run of another channel (W {}, nu {}, e_n {}, beta_w {}) than {} (W {}, nu {}, "
          "e_n {}, beta_w {})",
          file.string(), other.engine.width, other.area_fraction, other.engine.e_n,
          other.engine.beta_w, scene.path.string(), scene.engine.width, scene.area_fraction,
          scene.engine.e_n, scene.engine.beta_w));
  }
  nlohmann::ordered_json out;
  out["run"] = file.string();
  const std::pair<const char*, const Eigen::VectorXd*> fields[] = {
      {"nu", &s.nu}, {"Ux", &s.velocity}, {"T", &s.temperature}};
  for (const auto& [name, profile] : fields) {
    const std::vector<double> sim = read(name), err = read(std::string(name) + "_err");
    const std::vector<double> th = bin_means(s, *profile, bins);
    std::vector<double> z(bins);
    int beyond = 0;
    double worst = 0;
    for (int k = 0; k < bins; ++k) {
      z[k] = err[k] > 0 ? (th[k] - sim[k]) / err[k] : NAN;
      if (std::isfinite(z[k]))
        beyond += std::fabs(z[k]) > 3, worst = std::max(worst, std::fabs(z[k]));
    }
    out[name] = {{"run", sim},
                 {"run_err", err},
                 {"theory", th},
                 {"z", z},
                 {"bins_beyond_3_errors", beyond},
                 {"largest_abs_z", worst}};
  }
  return out;
}

void print_comparison(const nlohmann::ordered_json& c) {
  fmt::print("against {}: z = (theory - run) / run's error, per bin\n",
             c["run"].get<std::string>());
  for (const char* name : {"nu", "Ux", "T"}) {
    const auto& f = c[name];
    const std::size_t bins = f["z"].size();
    fmt::print("  {}: {} of {} bins beyond 3 errors (largest |z| {:.3g})\n", name,
               f["bins_beyond_3_errors"].get<int>(), bins, f["largest_abs_z"].get<double>());
    for (std::size_t k = 0; k < bins; ++k) {
      const auto num = [&](const char* key) {
        return f[key][k].is_number() ? f[key][k].get<double>() : NAN;
      };
      fmt::print("    bin {:2d}: run {:.5g} +- {:.2g}, theory {:.5g}, z {:+.3g}\n", k + 1,
                 num("run"), num("run_err"), num("theory"), num("z"));
    }
  }
}

}  // namespace

int theory_command(const TheoryOptions& options) {
  Scene scene;
  try {
    scene = load_scene(options.scene, options.overrides);
  } catch (const SceneError& e) {
    print_error(e.what());
    return kExitUsage;
  }
  for (const auto& key : scene.swept_keys)
    if (std::none_of(options.overrides.begin(), options.overrides.end(),
                     [&](const std::string& o) { return set_key(o) == key; })) {
      print_error(
          fmt::format("{}: is a sweep (its [sweep] lists {}); give each swept key with "
                      "--set to choose one point",
                      scene.path.string(), key));
      return kExitUsage;
    }
  const EngineConfig& e = scene.engine;
  if (e.boundary_y != BoundaryY::walls) {
    print_error(
        fmt::format("{}: system.boundary_y: the theory needs walls across y", scene.path.string()));
    return kExitUsage;
  }
  theory::ChannelFlowParams p;
  p.width = e.width, p.area_fraction = scene.area_fraction, p.e_n = e.e_n, p.e_w = e.e_w;
  p.beta_w = e.beta_w, p.gravity = e.gravity, p.points = options.points;
  if (options.contact == "torquato")
    p.contact = theory::ContactModel::torquato;
  else if (options.contact == "henderson")
    p.contact = theory::ContactModel::henderson;
  else {
    print_error(fmt::format("--g0 {}: allowed: torquato, henderson", options.contact));
    return kExitUsage;
  }
  try {
    theory::validate(p);
  } catch (const theory::TheoryError& err) {
    print_error(fmt::format("{}: {}", scene.path.string(), err.what()));
    return kExitUsage;
  }
  ChannelFlowSolution s;
  try {
    s = theory::solve_channel_flow(p);
  } catch (const theory::TheoryError& err) {
    print_error(fmt::format("{}: {}", scene.path.string(), err.what()));
    return kExitFailure;
  }
  std::optional<StabilityScan> stab;
  if (options.stability) {
    std::vector<double> ks;
    try {
      ks = wavenumbers(options.k_range, e.length);
    } catch (const std::invalid_argument& err) {
      print_error(err.what());
      return kExitUsage;
    }
    try {
      stab = scan(s, ks);
    } catch (const theory::TheoryError& err) {
      print_error(fmt::format("{}: {}", scene.path.string(), err.what()));
      return kExitFailure;
    }
  } else if (!options.k_range.empty()) {
    print_error("--k needs --stability");
    return kExitUsage;
  }
  const StabilityScan* stab_ptr = stab ? &*stab : nullptr;
  const std::filesystem::path dir =
      options.out.empty() ? std::filesystem::path("renders") / (scene.name + "-theory")
                          : options.out;
  try {
    std::filesystem::create_directories(dir);
    write_theory_file(dir / "theory.h5", scene, s, stab_ptr, options.command_line);
  } catch (const std::exception& err) {
    print_error(fmt::format("{}: {}", (dir / "theory.h5").string(), err.what()));
    return kExitFailure;
  }
  std::optional<nlohmann::ordered_json> compared;
  if (!options.compare.empty()) try {
      compared = compare_with_run(options.compare, scene, s);
    } catch (const std::exception& err) {
      print_error(err.what());
      return kExitFailure;
    }
  if (options.json) {
    auto j = to_json(scene, s, stab_ptr);
    if (compared) j["compare"] = *compared;
    std::cout << j.dump(2) << "\n";
  } else {
    fmt::print(
        "{}: nu = {}, e_n = {}, beta_w = {}: Ux centre {:.4g}, wall {:.4g} sqrt(g d); "
        "T centre {:.4g}, wall {:.4g} g d; nu centre {:.4g}, wall {:.4g}; {}\n",
        scene.name, p.area_fraction, p.e_n, p.beta_w, s.grid.value_at(s.velocity, p.width / 2),
        s.slip_velocity[0], s.grid.value_at(s.temperature, p.width / 2), s.temperature[0],
        s.grid.value_at(s.nu, p.width / 2), s.nu[0], (dir / "theory.h5").string());
    if (stab)
      for (std::size_t i = 0; i < stab->k.size(); ++i)
        fmt::print(
            "  k = {:.5g} 1/d: growth rate {:+.4e} 1/tau, phase speed {:.5g} sqrt(g d){}\n",
            stab->k[i], stab->growth[i], stab->speed[i],
            stab->unresolved[i] > stab->growth[i]
                ? fmt::format(" (an unresolved mode decays slower: {:+.4e}; try more --points)",
                              stab->unresolved[i])
                : "");
  }
  if (compared && !options.json) print_comparison(*compared);
  return kExitOk;
}

}  // namespace gpf
