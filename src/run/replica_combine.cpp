#include "run/replica_combine.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <fmt/format.h>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "common/build_info.hpp"
#include "h5md/h5md_file.hpp"
#include "h5md/h5md_reader.hpp"
#include "io/atomic_file.hpp"
#include "scene/schema.hpp"

namespace gpf {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The first leaf where two scene JSONs differ: "system.area_fraction: 0.1 and 0.2".
std::string first_difference(const Json& a, const Json& b, const std::string& prefix = "") {
  if (a.is_object() && b.is_object()) {
    for (const auto& [k, v] : a.items()) {
      const std::string key = prefix.empty() ? k : prefix + "." + k;
      if (!b.contains(k)) return key + " is missing from the second";
      const std::string d = first_difference(v, b[k], key);
      if (!d.empty()) return d;
    }
    for (const auto& [k, v] : b.items())
      if (!a.contains(k))
        return (prefix.empty() ? k : prefix + "." + k) + " is missing from the first";
    return "";
  }
  if (a == b) return "";
  return fmt::format("{} = {} and {}", prefix, a.dump(), b.dump());
}

// A run folder's results, read and checked before anything is combined.
struct Replica {
  fs::path dir;
  H5mdReader reader;
  H5mdParameters parameters;
  Json summary;
  Json scene;  // the scene identity without system.seed
};

Replica read_replica(const fs::path& dir) {
  const fs::path h5 = dir / "run.h5", summary = dir / "summary.json";
  std::error_code ec;
  if (fs::exists(dir / "checkpoint.gpf", ec) || !fs::exists(h5, ec) || !fs::exists(summary, ec))
    throw ReplicaError(
        fmt::format("{} is not a finished run ({}); finish it first (gpf sweep "
                    "resumes it)",
                    dir.string(),
                    fs::exists(dir / "checkpoint.gpf", ec) ? "it has a checkpoint"
                    : !fs::exists(h5, ec)                  ? "no run.h5"
                                                           : "no summary.json"));
  try {
    H5mdReader reader(h5);
    const std::optional<H5mdParameters> parameters = reader.parameters();
    if (!parameters) throw ReplicaError(fmt::format("{}: no /parameters/scene", h5.string()));
    std::ifstream in(summary);
    Json s = Json::parse(in);
    const std::optional<std::string> identity = schema::stored_scene_identity(summary);
    if (!identity) throw ReplicaError(fmt::format("{}: no scene", summary.string()));
    Json scene = Json::parse(*identity);
    if (scene.contains("system") && scene["system"].is_object()) scene["system"].erase("seed");
    return {dir, std::move(reader), *parameters, std::move(s), std::move(scene)};
  } catch (const ReplicaError&) {
    throw;
  } catch (const std::exception& e) {
    throw ReplicaError(e.what());
  }
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() > tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

std::string join(const std::vector<std::string>& parts, const char* separator) {
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : separator) + p;
  return out;
}

// Holds flock on a directory for its lifetime.
class DirectoryLock {
 public:
  explicit DirectoryLock(const fs::path& dir) {
    fd_ = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd_ < 0 || ::flock(fd_, LOCK_EX) != 0)
      throw ReplicaError(fmt::format("cannot lock {}: {}", dir.string(), std::strerror(errno)));
  }
  ~DirectoryLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace

CombinedValues combine_values(const std::vector<std::vector<double>>& values,
                              const std::vector<std::vector<double>>& errors) {
  const std::size_t R = values.size();
  if (R < 2) throw std::invalid_argument("combining needs at least 2 replicas");
  const std::size_t n = values.front().size();
  for (const auto& v : values)
    if (v.size() != n) throw std::invalid_argument("replicas of different sizes");
  const bool with_errors = !errors.empty();
  if (with_errors && errors.size() != R)
    throw std::invalid_argument("errors for some replicas only");
  for (const auto& e : errors)
    if (e.size() != n) throw std::invalid_argument("errors of another size than the values");
  CombinedValues c;
  c.mean.assign(n, kNaN);
  c.err.assign(n, kNaN);
  if (with_errors) c.err_single.assign(n, kNaN);
  double chi2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    bool finite = true, errors_usable = with_errors;
    double sum = 0, sum_err = 0;
    for (std::size_t r = 0; r < R; ++r) {
      finite = finite && std::isfinite(values[r][i]);
      sum += values[r][i];
      if (with_errors) {
        const double e = errors[r][i];
        errors_usable = errors_usable && std::isfinite(e) && e > 0;
        sum_err += e;
      }
    }
    if (!finite) continue;
    const double mean = sum / double(R);
    double ss = 0;
    for (std::size_t r = 0; r < R; ++r) ss += (values[r][i] - mean) * (values[r][i] - mean);
    c.mean[i] = mean;
    c.err[i] = std::sqrt(ss / double(R - 1) / double(R));
    if (!with_errors) continue;
    if (std::isfinite(sum_err)) c.err_single[i] = sum_err / double(R);
    if (!errors_usable) continue;
    for (std::size_t r = 0; r < R; ++r) {
      const double z = (values[r][i] - mean) / errors[r][i];
      chi2 += z * z;
    }
    ++c.chi2_elements;
  }
  c.chi2 = c.chi2_elements ? chi2 / (double(R - 1) * double(c.chi2_elements)) : kNaN;
  // A chi-square that overflows says nothing more than a huge one; the reader refuses infinities.
  if (std::isinf(c.chi2)) c.chi2 = std::numeric_limits<double>::max();
  return c;
}

bool combined_outdated(const ReplicaSet& set) {
  std::error_code ec;
  fs::file_time_type oldest = fs::file_time_type::max();
  for (const char* name : {kCombinedH5, kCombinedJson}) {
    const auto t = fs::last_write_time(set.dir / name, ec);
    if (ec) return true;
    oldest = std::min(oldest, t);
  }
  for (const fs::path& r : set.replicas) {
    const auto t = fs::last_write_time(r / "run.h5", ec);
    if (ec || t > oldest) return true;
  }
  return false;
}

namespace {

// Refuses replicas that are not of one scene, of one build and of distinct seeds.
void check_replicas(const ReplicaSet& set, const std::vector<Replica>& replicas) {
  const Replica& first = replicas.front();
  std::set<std::uint64_t> seeds;
  for (const Replica& r : replicas) {
    if (const std::string d = first_difference(first.scene, r.scene); !d.empty())
      throw ReplicaError(fmt::format(
          "{} and {} are not replicas of one scene: they differ in {}; only system.seed may "
          "differ",
          first.dir.string(), r.dir.string(), d));
    if (r.parameters.version != first.parameters.version ||
        r.parameters.commit != first.parameters.commit)
      throw ReplicaError(fmt::format(
          "{} and {} were written by different gpf builds (version {}, commit {} and version {}, "
          "commit {}); run them with one build",
          first.dir.string(), r.dir.string(), first.parameters.version,
          first.parameters.commit.empty() ? "unrecorded" : first.parameters.commit,
          r.parameters.version, r.parameters.commit.empty() ? "unrecorded" : r.parameters.commit));
    if (!seeds.insert(r.parameters.seed).second)
      throw ReplicaError(
          fmt::format("{}: the seed {} is there twice, so the replicas are not "
                      "independent; allowed: distinct seeds",
                      set.dir.string(), r.parameters.seed));
  }
}

// Every result of the first replica combined: mean and replica error, with the mean single-run
// error and the replicas' chi-square where the runs give errors.
std::vector<Observable> combined_observables(const std::vector<Replica>& replicas) {
  const Replica& first = replicas.front();
  // The others must hold the same results. The density-wave field and its analysis stay per
  // replica: their shapes follow each run's own length, and a verdict is a replica's (gpf waves
  // reads each run.h5).
  const auto combined_names = [](const H5mdReader& reader) {
    std::vector<std::string> names = reader.observables();
    std::erase_if(names, [](const std::string& n) { return n.starts_with("waves/"); });
    return names;
  };
  const std::vector<std::string> names = combined_names(first.reader);
  const std::set<std::string> name_set(names.begin(), names.end());
  for (const Replica& r : replicas)
    if (combined_names(r.reader) != names)
      throw ReplicaError(fmt::format("{} and {} hold different datasets under /observables",
                                     first.dir.string(), r.dir.string()));
  const auto twin_of = [&](const std::string& name, const char* suffix) {
    return ends_with(name, suffix) &&
           name_set.count(name.substr(0, name.size() - std::strlen(suffix)));
  };
  const std::size_t R = replicas.size();
  const std::string R_text = std::to_string(R);
  std::vector<Observable> out;
  for (const std::string& name : names) {
    if (twin_of(name, "_err") || twin_of(name, "_err_lower_bound") ||
        twin_of(name, "_err_inefficiency"))
      continue;
    std::vector<std::vector<double>> values, errors;
    Observable base;
    for (const Replica& r : replicas) {
      Observable o = r.reader.read(name);
      if (values.empty()) base = o;
      if (o.shape != base.shape)
        throw ReplicaError(fmt::format("/observables/{} has another shape in {} than in {}", name,
                                       r.dir.string(), first.dir.string()));
      values.push_back(std::move(o.values));
      if (name_set.count(name + "_err")) errors.push_back(r.reader.read(name + "_err").values);
    }
    const CombinedValues c = combine_values(values, errors);
    out.push_back({name, base.shape, c.mean, base.unit,
                   fmt::format("mean of {} replicas: {}", R_text, base.description)});
    out.push_back({name + "_err", base.shape, c.err, base.unit,
                   fmt::format("standard error of the mean of {} replicas: their sample "
                               "standard deviation / sqrt({})",
                               R_text, R_text)});
    if (errors.empty()) continue;
    out.push_back({name + "_err_single", base.shape, c.err_single, base.unit,
                   "mean of the replicas' single-run errors (their " + name + "_err)"});
    out.push_back({name + "_replica_chi2",
                   {},
                   {c.chi2},
                   "1",
                   fmt::format("reduced chi-square of the replicas about their mean with their "
                               "single-run errors, over {} of {} elements: about 1 when the "
                               "single-run errors hold",
                               c.chi2_elements, c.mean.size())});
    if (name_set.count(name + "_err_lower_bound")) {
      std::vector<double> any(c.mean.size(), 0);
      for (const Replica& r : replicas) {
        const std::vector<double> lb = r.reader.read(name + "_err_lower_bound").values;
        for (std::size_t i = 0; i < any.size() && i < lb.size(); ++i)
          any[i] = std::max(any[i], lb[i]);
      }
      out.push_back({name + "_err_single_lower_bound", base.shape, std::move(any), "1",
                     "1 where the single-run error of at least one replica is a lower bound"});
    }
    if (name_set.count(name + "_err_inefficiency")) {
      std::vector<std::vector<double>> s;
      for (const Replica& r : replicas)
        s.push_back(r.reader.read(name + "_err_inefficiency").values);
      out.push_back({name + "_err_single_inefficiency", base.shape, combine_values(s, {}).mean, "1",
                     "mean of the replicas' statistical inefficiencies (their " + name +
                         "_err_inefficiency)"});
    }
  }
  return out;
}

// combined.json: every number at the top of the replicas' summary.json with its replica mean,
// replica error and mean single-run error.
Json combined_summary(const std::vector<Replica>& replicas,
                      const std::vector<std::string>& folders) {
  const Replica& first = replicas.front();
  const std::size_t R = replicas.size();
  Json j;
  j["schema_version"] = 1;
  j["name"] = first.summary.value("name", "");
  j["version"] = first.parameters.version;
  j["commit"] = first.parameters.commit;
  j["replicas"] = R;
  j["seeds"] = Json::array();
  for (const Replica& r : replicas) j["seeds"].push_back(r.parameters.seed);
  j["folders"] = folders;
  j["files"] = {{"combined", kCombinedH5}};
  Json units = Json::object();
  const Json& summary_units = first.summary.contains("units") && first.summary["units"].is_object()
                                  ? first.summary["units"]
                                  : Json::object();
  for (const auto& [key, v] : first.summary.items()) {
    if (!v.is_number() || key == "seed" || key == "schema_version" || ends_with(key, "_err") ||
        ends_with(key, "_err_lower_bound") || ends_with(key, "_err_inefficiency"))
      continue;
    std::vector<std::vector<double>> values(R), errors;
    bool all = true;
    const bool with_err = first.summary.contains(key + "_err");
    if (with_err) errors.resize(R);
    for (std::size_t r = 0; r < R; ++r) {
      const Json& s = replicas[r].summary;
      all = all && s.contains(key) && s[key].is_number();
      values[r] = {all ? s[key].get<double>() : kNaN};
      if (with_err)
        errors[r] = {s.contains(key + "_err") && s[key + "_err"].is_number()
                         ? s[key + "_err"].get<double>()
                         : kNaN};
    }
    const CombinedValues c = combine_values(values, errors);
    const auto number = [](double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); };
    Json entry = {{"mean", number(c.mean[0])}, {"err", number(c.err[0])}};
    entry["err_single"] = with_err ? number(c.err_single[0]) : Json(nullptr);
    entry["replica_chi2"] = with_err ? number(c.chi2) : Json(nullptr);
    entry["values"] = Json::array();
    for (const auto& x : values) entry["values"].push_back(number(x[0]));
    j[key] = std::move(entry);
    if (summary_units.contains(key)) units[key] = summary_units[key];
  }
  j["units"] = std::move(units);
  j["scene"] = first.summary.contains("scene") ? first.summary["scene"] : Json(nullptr);
  return j;
}

}  // namespace

void combine_replicas(const ReplicaSet& set, const std::string& command_line) {
  if (set.replicas.size() < 2)
    throw ReplicaError(fmt::format("{}: combining needs at least 2 replicas, got {}",
                                   set.dir.string(), set.replicas.size()));
  std::vector<Replica> replicas;
  for (const fs::path& dir : set.replicas) replicas.push_back(read_replica(dir));
  check_replicas(set, replicas);
  const std::vector<Observable> out = combined_observables(replicas);
  const Replica& first = replicas.front();
  const std::size_t R = replicas.size();
  std::vector<std::string> seed_texts, folders;
  for (const Replica& r : replicas) {
    seed_texts.push_back(std::to_string(r.parameters.seed));
    std::error_code ec;
    const fs::path rel = fs::relative(r.dir, set.dir, ec);
    folders.push_back(ec || rel.empty() ? r.dir.string() : rel.string());
  }

  DirectoryLock lock(set.dir);
  try {
    H5mdHeader header = first.reader.header();
    header.creator_version = std::string(gpf_version());
    H5mdWriter w(set.dir / kCombinedH5, header);
    w.write(out);
    w.write_attributes("replicas", {{"count", std::int64_t(R)},
                                    {"seeds", join(seed_texts, " ")},
                                    {"folders", join(folders, " ")},
                                    {"version", first.parameters.version},
                                    {"commit", first.parameters.commit}});
    w.write_parameters(first.parameters.scene, command_line, first.parameters.seed,
                       first.parameters.version, first.parameters.commit);
    w.close();
  } catch (const std::exception& e) {
    throw ReplicaError(e.what());
  }
  try {
    write_file_atomically(set.dir / kCombinedJson,
                          combined_summary(replicas, folders).dump(2) + "\n");
  } catch (const std::exception& e) {
    throw ReplicaError(e.what());
  }
}

}  // namespace gpf
