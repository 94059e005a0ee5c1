// gpf sweep --list, --point, --status and --slurm without a cluster: the points any engine can
// run, their state read from the folders, and the job array script (with stand-ins for sbatch,
// scontrol and squeue on PATH). tests/cli/test_slurm.cpp runs the same against real Slurm.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "h5md/h5md_reader.hpp"

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using gpf_test::Outcome;
using gpf_test::read_json;
using gpf_test::read_text;
using gpf_test::same_bits;
using nlohmann::json;

const char* kScene = R"(name = "tiny"
[system]
particles = 60
width = 9
area_fraction = 0.3
[collisions]
e_n = 0.9
[run]
warmup = 50
sample = 300
[stats]
bins = 4
pair_range = 3
[sweep]
"system.area_fraction" = [0.2, 0.3]
"collisions.e_n" = [0.95, 0.9, 0.85]
)";
const std::vector<std::string> kFolders = {
    "area_fraction=0.2,e_n=0.95", "area_fraction=0.2,e_n=0.9", "area_fraction=0.2,e_n=0.85",
    "area_fraction=0.3,e_n=0.95", "area_fraction=0.3,e_n=0.9", "area_fraction=0.3,e_n=0.85"};

class SweepPoints : public gpf_test::ScratchTest {
 protected:
  SweepPoints() : ScratchTest("gpf-test-points") {}
  void SetUp() override {
    ScratchTest::SetUp();
    write_scene("s.toml", kScene);
  }

  // A stand-in for a Slurm command on PATH: a shell script.
  void fake(const std::string& name, const std::string& body) {
    fs::create_directories(dir_ / "bin");
    const fs::path p = dir_ / "bin" / name;
    std::ofstream(p) << "#!/bin/sh\n" << body << "\n";
    fs::permissions(p, fs::perms::owner_all);
  }
  // gpf with the stand-ins first on PATH.
  Outcome gpf_with_fakes(const std::string& args) {
    const std::string path = (dir_ / "bin").string() + ":" + std::getenv("PATH");
    ::setenv("PATH", path.c_str(), 1);
    Outcome o = gpf(args);
    const std::string plain = path.substr(path.find(':') + 1);
    ::setenv("PATH", plain.c_str(), 1);
    return o;
  }
};

void expect_identical_results(const fs::path& a, const fs::path& b) {
  const gpf::H5mdReader ra(a), rb(b);
  ASSERT_EQ(ra.observables(), rb.observables());
  ASSERT_FALSE(ra.observables().empty());
  for (const auto& path : ra.observables())
    EXPECT_TRUE(same_bits(ra.read(path).values, rb.read(path).values)) << a << ": " << path;
}

}  // namespace

TEST_F(SweepPoints, ListNumbersThePointsInSweepOrder) {
  const Outcome o = gpf("sweep s.toml --list");
  ASSERT_EQ(o.status, 0) << o.err;
  std::string want;
  for (std::size_t k = 0; k < kFolders.size(); ++k)
    want += std::to_string(k) + "\t" + kFolders[k] + "\n";
  EXPECT_EQ(o.out, want);
  EXPECT_FALSE(fs::exists(dir_ / "renders"));  // --list touches nothing
}

// Any engine can run the points one by one: --point I gives the result of a local sweep, skips a
// finished point, and --status tells what is left; its exit status is 0 only when all are done.
TEST_F(SweepPoints, PointsRunOneByOneMatchALocalSweepAndStatusFollowsThem) {
  ASSERT_EQ(gpf("sweep s.toml --out local -j 2 --quiet").status, 0);

  Outcome s = gpf("sweep s.toml --out by-point --status");
  EXPECT_EQ(s.status, 1) << s.out << s.err;  // nothing done, nothing queued anywhere
  EXPECT_NE(s.out.find("6 points: 0 done, 0 running, 6 pending, 0 failed"), std::string::npos)
      << s.out;
  for (std::size_t k = 0; k < kFolders.size(); ++k) {
    const Outcome p = gpf("sweep s.toml --out by-point --point " + std::to_string(k));
    ASSERT_EQ(p.status, 0) << p.out << p.err;
    EXPECT_NE(p.out.find("gpf: point " + std::to_string(k) + " tiny/" + kFolders[k] + ": started"),
              std::string::npos)
        << p.out;
    if (k == 2) {
      s = gpf("sweep s.toml --out by-point --status");
      EXPECT_EQ(s.status, 1);
      EXPECT_NE(s.out.find("3 done, 0 running, 3 pending"), std::string::npos) << s.out;
    }
  }
  for (const auto& f : kFolders)
    expect_identical_results(dir_ / "local" / f / "run.h5", dir_ / "by-point" / f / "run.h5");
  const Outcome again = gpf("sweep s.toml --out by-point --point 4");
  EXPECT_EQ(again.status, 0);
  EXPECT_NE(again.out.find("already finished, skipped"), std::string::npos) << again.out;

  s = gpf("sweep s.toml --out by-point --status");
  EXPECT_EQ(s.status, 0) << s.out;
  EXPECT_NE(s.out.find("6 points: 6 done"), std::string::npos) << s.out;
  // --status only looks: the points ran one by one, and nothing wrote an index.
  EXPECT_FALSE(fs::exists(dir_ / "by-point" / "index.json"));

  EXPECT_EQ(gpf("sweep s.toml --out by-point --point 6").status, 2);
  EXPECT_EQ(gpf("sweep s.toml --out by-point --point -1").status, 2);
}

TEST_F(SweepPoints, AFailedPointIsReportedByStatus) {
  fs::create_directories(dir_ / "out" / kFolders[1]);
  // A checkpoint that is not one: the point fails, and --status says why.
  std::ofstream(dir_ / "out" / kFolders[1] / "checkpoint.gpf") << "garbage";
  const Outcome p = gpf("sweep s.toml --out out --point 1");
  EXPECT_EQ(p.status, 1);
  const Outcome s = gpf("sweep s.toml --out out --status");
  EXPECT_EQ(s.status, 1);
  EXPECT_NE(s.out.find("1 failed"), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("failed   " + kFolders[1]), std::string::npos) << s.out;
  EXPECT_FALSE(fs::exists(dir_ / "out" / "index.json"));
}

// -j and --throttle take a whole number of at least 1; anything else is one short line that
// says so.
TEST_F(SweepPoints, JobsAndThrottleBelowOneAreOneClearError) {
  for (const char* args : {"-j 0", "-j -2", "-j 1.5", "--jobs=x", "--slurm --throttle 0"}) {
    const Outcome o = gpf(std::string("sweep s.toml --out out ") + args);
    EXPECT_EQ(o.status, 2) << args << ": " << o.err;
    EXPECT_EQ(o.err.rfind("gpf: error: ", 0), 0u) << o.err;
    EXPECT_NE(o.err.find("allowed: a whole number of at least 1"), std::string::npos) << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
    EXPECT_LT(o.err.size(), 120u) << o.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(SweepPoints, OptionsThatDoNotGoTogetherAreUsageErrors) {
  for (const char* args : {"--slurm --status", "--list --point 1", "--status -j 2",
                           "--sbatch --time=1", "--dry-run", "--throttle 2", "--slurm -j 2"}) {
    const Outcome o = gpf(std::string("sweep s.toml --out out ") + args);
    EXPECT_EQ(o.status, 2) << args << ": " << o.err;
    EXPECT_EQ(o.err.rfind("gpf: error: ", 0), 0u) << o.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

// Every file under dir with its contents and modification time, to tell that nothing was
// written.
std::map<std::string, std::pair<std::string, fs::file_time_type>> tree(const fs::path& dir) {
  std::map<std::string, std::pair<std::string, fs::file_time_type>> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file())
      files[fs::relative(e.path(), dir).string()] = {read_text(e.path()), e.last_write_time()};
  return files;
}

// Looking writes nothing: --status and --slurm --dry-run of a finished sweep leave its folder as
// it was, and given the scene without the --set it was run with (or another scene), they refuse
// with exit status 2 and name the difference instead of reporting or queueing other points.
TEST_F(SweepPoints, StatusAndDryRunWriteNothingAndRefuseAnotherSweep) {
  const std::string set = " --set stats.pair_range=2";
  ASSERT_EQ(gpf("sweep s.toml --out out -j 2 --quiet" + set).status, 0);
  const auto before = tree(dir_ / "out");
  ASSERT_EQ(before.count("index.json"), 1u);

  const Outcome status = gpf("sweep s.toml --out out --status" + set);
  EXPECT_EQ(status.status, 0) << status.out << status.err;
  EXPECT_NE(status.out.find("6 points: 6 done"), std::string::npos) << status.out;
  EXPECT_EQ(tree(dir_ / "out"), before);

  for (const char* mode : {" --status", " --slurm --dry-run"}) {
    const Outcome o = gpf(std::string("sweep s.toml --out out") + mode);
    EXPECT_EQ(o.status, 2) << mode << ": " << o.out << o.err;
    EXPECT_NE(o.err.find("was written with --set stats.pair_range=2, this command has no --set"),
              std::string::npos)
        << mode << ": " << o.err;
    EXPECT_EQ(tree(dir_ / "out"), before) << mode;
  }
  // Another scene of the same name and keys with the same --set: its results differ from what
  // the folder holds, and the refusal names the key.
  write_scene("other.toml", std::string(kScene).replace(std::string(kScene).find("e_n = 0.9\n"), 10,
                                                        "e_n = 0.9\ne_w = 0.5\n"));
  for (const char* mode : {" --status", " --slurm --dry-run"}) {
    const Outcome o = gpf(std::string("sweep other.toml --out out") + mode + set);
    EXPECT_EQ(o.status, 2) << mode << ": " << o.out << o.err;
    EXPECT_NE(o.err.find("collisions.e_w"), std::string::npos) << mode << ": " << o.err;
    EXPECT_EQ(tree(dir_ / "out"), before) << mode;
  }

  // With the --set it was run with, --dry-run adds its script and nothing else.
  const Outcome dry = gpf("sweep s.toml --out out --slurm --dry-run" + set);
  EXPECT_EQ(dry.status, 0) << dry.err;
  auto after = tree(dir_ / "out");
  EXPECT_EQ(after.erase("slurm/array.sh"), 1u);
  EXPECT_EQ(after, before);
}

// --dry-run writes the job array script and prints the sbatch commands: one task per
// unfinished point, the throttle, the signal ahead of the time limit, requeueing, the user's
// sbatch options; without scontrol, Slurm's default MaxArraySize.
TEST_F(SweepPoints, DryRunWritesTheArrayScript) {
  ASSERT_EQ(gpf("sweep s.toml --out out --point 1 --quiet").status, 0);
  const Outcome o =
      gpf("sweep s.toml --out out --slurm --dry-run --throttle 2 --sbatch '--time=10 --mem=1G'");
  ASSERT_EQ(o.status, 0) << o.err;
  const fs::path out = fs::canonical(dir_ / "out");
  const std::string script = read_text(out / "slurm" / "array.sh");
  for (const std::string& line :
       {std::string("#SBATCH --array=0,2-5%2\n"), std::string("#SBATCH --signal=B:USR1@120\n"),
        std::string("#SBATCH --requeue\n"), std::string("#SBATCH --time=10 --mem=1G\n"),
        std::string("#SBATCH --job-name=gpf-tiny\n"),
        "#SBATCH --output=" + (out / "slurm" / "slurm-%A_%a.out").string() + "\n",
        " sweep " + (dir_ / "s.toml").string() + " --out " + out.string() + " --point \"$point\""})
    EXPECT_NE(script.find(line), std::string::npos) << line << "\n" << script;
  EXPECT_NE(o.out.find("sbatch --parsable --array=0,2-5%2 " +
                       (out / "slurm" / "array.sh").string() + " 0"),
            std::string::npos)
      << o.out;
  // Nothing submitted, and nothing but the script written.
  EXPECT_FALSE(fs::exists(out / "slurm" / "jobs.json"));
  EXPECT_FALSE(fs::exists(out / "index.json"));
  // The script is valid shell.
  EXPECT_EQ(std::system(("bash -n '" + (out / "slurm" / "array.sh").string() + "'").c_str()), 0);
}

// With stand-ins for sbatch, scontrol and squeue: a sweep larger than MaxArraySize is split into
// several arrays (task ids below MaxArraySize, an offset for each), with a throttle one after the
// other; their job ids are printed and kept, and points still queued are not submitted twice.
TEST_F(SweepPoints, SubmissionSplitsAtMaxArraySizeAndSkipsQueuedPoints) {
  fake("scontrol", "echo 'MaxArraySize            = 4'");
  // Job ids 101, 102, ...; the arguments of each call in sbatch.txt.
  const std::string calls = (dir_ / "sbatch.txt").string(), ids = (dir_ / "ids.txt").string();
  fake("sbatch", "echo \"$@\" >>'" + calls + "'; echo x >>'" + ids + "'; echo $((100 + $(wc -l <'" +
                     ids + "')))");
  fake("squeue",
       "case \"$*\" in *--jobs=101*) echo '101|0|101_0|RUNNING|None|node1|0:07';"
       " echo '101|1|101_1|PENDING|Priority||0:00';; esac");
  fake("sacct", "exit 1");
  const Outcome o = gpf_with_fakes("sweep s.toml --out out --slurm --throttle 3");
  ASSERT_EQ(o.status, 0) << o.err;
  const fs::path out = fs::canonical(dir_ / "out"), script = out / "slurm" / "array.sh";
  EXPECT_EQ(read_text(dir_ / "sbatch.txt"),
            "--parsable --array=0-3%3 " + script.string() + " 0\n" +
                "--parsable --array=0-1%3 --dependency=afterany:101 " + script.string() + " 4\n");
  EXPECT_NE(o.out.find("gpf: submitted job array 101 (tasks 0-3%3) for point(s) 0-3"),
            std::string::npos)
      << o.out;
  EXPECT_NE(o.out.find("gpf: submitted job array 102 (tasks 0-1%3) for point(s) 4-5"),
            std::string::npos)
      << o.out;
  const json jobs = read_json(out / "slurm" / "jobs.json");
  ASSERT_EQ(jobs["arrays"].size(), 2u);
  EXPECT_EQ(jobs["arrays"][1]["job"], "102");
  EXPECT_EQ(jobs["arrays"][1]["offset"], 4);
  EXPECT_EQ(jobs["arrays"][1]["points"], json({4, 5}));

  // The stand-in squeue now says 101_0 runs and 101_1 waits: --status tells so, and exits 4.
  const Outcome s = gpf_with_fakes("sweep s.toml --out out --status");
  EXPECT_EQ(s.status, 4) << s.out << s.err;
  EXPECT_NE(s.out.find("   0  running  " + kFolders[0] + "  slurm 101_0 RUNNING on node1"),
            std::string::npos)
      << s.out;
  EXPECT_NE(s.out.find("   1  pending  " + kFolders[1]), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("  slurm 101_1 PENDING (Priority)\n"), std::string::npos) << s.out;
  // Submitting again sends only the points that are neither queued nor running.
  fs::remove(dir_ / "sbatch.txt");
  const Outcome again = gpf_with_fakes("sweep s.toml --out out --slurm");
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_EQ(read_text(dir_ / "sbatch.txt"), "--parsable --array=2-3 " + script.string() + " 0\n" +
                                                "--parsable --array=0-1 " + script.string() +
                                                " 4\n");
  EXPECT_NE(again.out.find("2 already queued"), std::string::npos) << again.out;
}

TEST_F(SweepPoints, AFailingSbatchIsOneClearError) {
  fake("scontrol", "exit 1");
  fake("sbatch", "echo 'sbatch: error: invalid partition specified: nope' >&2; exit 1");
  fake("squeue", "exit 1");
  fake("sacct", "exit 1");
  const Outcome o = gpf_with_fakes("sweep s.toml --out out --slurm --sbatch=--partition=nope");
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("sbatch: error: invalid partition specified: nope"), std::string::npos)
      << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "out" / "slurm" / "jobs.json"));
}
