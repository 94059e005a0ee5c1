#include "cli/export_command.hpp"

#include <sys/stat.h>

#include <fmt/format.h>

#include <array>
#include <cerrno>
#include <cstdlib>
#include <stdexcept>
#include <vector>

#include "cli/cli_error.hpp"
#include "cli/run_command.hpp"
#include "common/build_info.hpp"
#include "h5md/h5md_reader.hpp"
#include "io/atomic_file.hpp"
#include "io/gsd_file.hpp"
#include "io/xyz_file.hpp"

namespace gpf {
namespace {

// One integer, the whole text, or nothing.
bool parse_index(const std::string& s, long long& out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtoll(s.c_str(), &end, 10);
  return end == s.c_str() + s.size() && errno == 0;
}

// HOOMD's schema, as gsd.hoomd 2.x writes it (1.4: with log/ chunks).
constexpr std::uint32_t kHoomdSchema = gsd_version(1, 4);

// The HOOMD box is centred on the origin: GSD position = lab position - (L/2, W/2), x wrapped
// into [-L/2, L/2) also after rounding to float32, which HOOMD insists on. wraps counts the
// edges added (+1) or taken off (-1) by that wrap, which the GSD image must make up for.
float centred(double v, double edge, bool wrap, std::int32_t& wraps) {
  const double c = v - edge / 2;
  float f = static_cast<float>(c);
  wraps = 0;
  if (wrap) {
    const float half = static_cast<float>(edge / 2);
    if (f >= half) f = static_cast<float>(c - edge), wraps = -1;
    if (f < -half) f = static_cast<float>(c + edge), wraps = 1;
  }
  return f;
}

void write_gsd(const H5mdReader& run, const std::filesystem::path& out, FrameRange range) {
  const H5mdHeader& h = run.header();
  const std::size_t n = run.particles();
  const bool periodic_y = h.boundary_y == BoundaryY::periodic;
  GsdWriter gsd(out, "gpf " + std::string(gpf_version()), "hoomd", kHoomdSchema);
  Snapshot s;
  std::vector<float> pos(3 * n), vel(3 * n);
  // HOOMD's unwrapped position is position + image * (Lx, Ly): run.h5's counts, less the edges
  // the centring wrap added.
  const bool images = run.has_images();
  std::vector<std::int32_t> image_x, image_y, image(3 * n);
  for (std::size_t k = range.first; k < range.end; ++k) {
    const std::int64_t step = run.read_frame(k, s);
    if (images) run.read_images(k, image_x, image_y);
    if (k == range.first) {
      // Time-independent chunks in the first frame only: GSD readers take a chunk missing from
      // a frame from frame 0.
      const std::uint8_t dimensions = 2;
      gsd.write_chunk("configuration/dimensions", GsdType::uint8, 1, 1, &dimensions);
      // Lx, Ly, Lz (0: a 2-D box), tilts xy, xz, yz; GSD keeps 1-column chunks as N x 1.
      const std::array<float, 6> box{float(h.length), float(h.width), 0, 0, 0, 0};
      gsd.write_chunk("configuration/box", GsdType::float32, 6, 1, box.data());
      const std::uint32_t count = static_cast<std::uint32_t>(n);
      gsd.write_chunk("particles/N", GsdType::uint32, 1, 1, &count);
      const char types[5] = {'d', 'i', 's', 'k', '\0'};  // one type, NUL-padded rows
      gsd.write_chunk("particles/types", GsdType::int8, 1, 5, types);
      const std::vector<std::uint32_t> typeid_(n, 0);
      gsd.write_chunk("particles/typeid", GsdType::uint32, n, 1, typeid_.data());
      const std::vector<float> ones(n, 1.0f);
      gsd.write_chunk("particles/diameter", GsdType::float32, n, 1, ones.data());
      gsd.write_chunk("particles/mass", GsdType::float32, n, 1, ones.data());
      // How to get back to gpf's frame: lab position = GSD position + lab_offset; the walls
      // (absent for a periodic y) in GSD coordinates.
      const std::array<double, 2> offset{h.length / 2, h.width / 2};
      gsd.write_chunk("log/gpf/lab_offset", GsdType::float64, 2, 1, offset.data());
      if (!periodic_y) {
        const std::array<double, 2> walls{-h.width / 2, h.width / 2};
        gsd.write_chunk("log/gpf/walls_y", GsdType::float64, 2, 1, walls.data());
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      std::int32_t wraps_x = 0, wraps_y = 0;
      pos[3 * i] = centred(s.x[i], h.length, true, wraps_x);
      pos[3 * i + 1] = centred(s.y[i], h.width, periodic_y, wraps_y);
      pos[3 * i + 2] = 0;
      if (images) {
        image[3 * i] = image_x[i] - wraps_x;
        image[3 * i + 1] = image_y[i] - wraps_y;
        image[3 * i + 2] = 0;
      }
      vel[3 * i] = static_cast<float>(s.vx[i]);
      vel[3 * i + 1] = static_cast<float>(s.vy[i]);
      vel[3 * i + 2] = 0;
    }
    const std::uint64_t gsd_step = static_cast<std::uint64_t>(step);
    gsd.write_chunk("configuration/step", GsdType::uint64, 1, 1, &gsd_step);
    gsd.write_chunk("particles/position", GsdType::float32, n, 3, pos.data());
    gsd.write_chunk("particles/velocity", GsdType::float32, n, 3, vel.data());
    if (images) gsd.write_chunk("particles/image", GsdType::int32, n, 3, image.data());
    // The simulated time, which HOOMD's step alone does not give (gpf's step counts events).
    gsd.write_chunk("log/gpf/time", GsdType::float64, 1, 1, &s.time);
    gsd.end_frame();
  }
  gsd.close();
}

void write_xyz(const H5mdReader& run, const std::filesystem::path& out, FrameRange range) {
  AtomicFileWriter file(out);
  Snapshot s;
  std::string text;
  XyzFrame frame;
  frame.snapshot = &s;
  frame.periodic_y = run.header().boundary_y == BoundaryY::periodic;
  std::vector<std::int32_t> image_x, image_y;
  if (run.has_images()) frame.image_x = &image_x, frame.image_y = &image_y;
  for (std::size_t k = range.first; k < range.end; ++k) {
    frame.step = run.read_frame(k, s);
    if (run.has_images()) run.read_images(k, image_x, image_y);
    text.clear();
    append_xyz_frame(text, frame);
    file.write(text);
  }
  file.commit();
}

std::string extension_format(const std::filesystem::path& out) {
  const std::string ext = out.extension().string();
  if (ext == ".gsd") return "gsd";
  if (ext == ".xyz" || ext == ".extxyz") return "xyz";
  return "";
}

}  // namespace

FrameRange parse_frame_range(const std::string& text, std::size_t frames) {
  const std::string allowed = fmt::format(
      "allowed: A:B (frames A to B - 1, counted from 0), A:, :B or K (one frame), negative "
      "counting from the end; the run holds {} frames (0..{})",
      frames, frames == 0 ? 0 : frames - 1);
  const long long count = static_cast<long long>(frames);
  if (text.empty()) return {0, frames};
  const auto colon = text.find(':');
  long long a = 0, b = count;
  const auto bad = [&]() {
    return std::invalid_argument(
        fmt::format("--frames {} is not a range of frames; {}", text, allowed));
  };
  if (colon == std::string::npos) {
    if (!parse_index(text, a)) throw bad();
    if (a < 0) a += count;
    b = a + 1;
  } else {
    const std::string left = text.substr(0, colon), right = text.substr(colon + 1);
    if (right.find(':') != std::string::npos) throw bad();
    if (!left.empty() && !parse_index(left, a)) throw bad();
    if (!right.empty() && !parse_index(right, b)) throw bad();
    if (!left.empty() && a < 0) a += count;
    if (!right.empty() && b < 0) b += count;
  }
  if (a < 0 || a >= count || b > count || b <= a)
    throw std::invalid_argument(
        fmt::format("--frames {} selects no frame of this run; {}", text, allowed));
  return {static_cast<std::size_t>(a), static_cast<std::size_t>(b)};
}

int export_command(const ExportOptions& o) {
  std::filesystem::path file = o.file;
  if (std::filesystem::is_directory(file)) file /= "run.h5";
  std::string format = o.format;
  if (format.empty() && !o.out.empty()) format = extension_format(o.out);
  if (format.empty()) {
    print_error(o.out.empty()
                    ? "export needs --format gsd or --format xyz"
                    : fmt::format("--out {}: cannot tell the format from its extension; give "
                                  "--format gsd or --format xyz (or name it .gsd or .xyz)",
                                  o.out.string()));
    return kExitUsage;
  }
  if (format != "gsd" && format != "xyz") {
    print_error(fmt::format("--format {} is not a format; allowed: gsd, xyz", format));
    return kExitUsage;
  }
  const std::filesystem::path out =
      o.out.empty() ? file.parent_path() / (file.stem().string() + "." + format) : o.out;
  // The export is renamed over out when complete: whatever is there would be replaced, a device
  // node or a link as well as a file.
  struct stat st;
  if (::lstat(out.c_str(), &st) == 0) {
    if (!S_ISREG(st.st_mode)) {
      const char* what = S_ISLNK(st.st_mode)                          ? "a symbolic link"
                         : S_ISDIR(st.st_mode)                        ? "a folder"
                         : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "a device"
                                                                      : "not a regular file";
      print_error(fmt::format(
          "{}: is {}; gpf export writes a new regular file and never replaces anything else: "
          "give another --out",
          out.string(), what));
      return kExitUsage;
    }
    if (!o.force) {
      print_error(
          fmt::format("{}: exists; use --force to replace it, or another --out", out.string()));
      return kExitUsage;
    }
  }
  try {
    const H5mdReader run(file);
    if (run.frames() == 0) {
      print_error(fmt::format(
          "{}: no trajectory to export (/particles/all has no positions); run the scene with "
          "output.trajectory_every > 0, e.g. --set output.trajectory_every=1",
          file.string()));
      return kExitFailure;
    }
    FrameRange range;
    try {
      range = parse_frame_range(o.frames, run.frames());
    } catch (const std::invalid_argument& e) {
      print_error(e.what());
      return kExitUsage;
    }
    if (format == "gsd")
      write_gsd(run, out, range);
    else
      write_xyz(run, out, range);
    if (!o.quiet)
      fmt::print("gpf: wrote {} ({} {} of {} disks, {})\n", out.string(), range.end - range.first,
                 range.end - range.first == 1 ? "frame" : "frames", run.particles(),
                 format == "gsd" ? "GSD, HOOMD schema" : "extended XYZ");
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace gpf
