#include "io/xyz_file.hpp"

#include <charconv>
#include <stdexcept>

namespace gpf {
namespace {

void number(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  out.append(buf, r.ptr);
}

void number(std::string& out, std::int64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

}  // namespace

void append_xyz_frame(std::string& out, const XyzFrame& f) {
  if (!f.snapshot) throw std::invalid_argument("append_xyz_frame: no snapshot");
  const Snapshot& s = *f.snapshot;
  const std::size_t n = s.x.size();
  if (s.y.size() != n || s.vx.size() != n || s.vy.size() != n)
    throw std::invalid_argument("append_xyz_frame: snapshot arrays differ in length");
  const bool images = f.image_x || f.image_y;
  if (images && !(f.image_x && f.image_y && f.image_x->size() == n && f.image_y->size() == n))
    throw std::invalid_argument("append_xyz_frame: not one image count per disk");
  number(out, std::int64_t(n));
  out += '\n';
  // The cell's third edge (1 d along z, not periodic) only makes the cell a valid 3-D one for
  // readers that need three vectors; every disk sits at z = 0.
  out += "Lattice=\"";
  number(out, s.length);
  out += " 0 0 0 ";
  number(out, s.width);
  // velo is the name OVITO maps to its Velocity; ASE's get_velocities() divides momenta by
  // masses (m = 1, so both columns repeat velo's numbers and ones).
  out +=
      " 0 0 0 1\" Origin=\"0 0 0\" Properties=species:S:1:pos:R:3:velo:R:3:momenta:R:3:masses:R:1:"
      "radius:R:1";
  if (images) out += ":image:I:3";
  out += " pbc=\"T ";
  out += f.periodic_y ? "T" : "F";
  out += " F\" time=";
  number(out, s.time);
  out += " step=";
  number(out, f.step);
  out += '\n';
  for (std::size_t i = 0; i < n; ++i) {
    // "X": ASE's symbol for a site that is no chemical element.
    out += "X ";
    number(out, s.x[i]);
    out += ' ';
    number(out, s.y[i]);
    out += " 0 ";
    number(out, s.vx[i]);
    out += ' ';
    number(out, s.vy[i]);
    out += " 0 ";
    number(out, s.vx[i]);
    out += ' ';
    number(out, s.vy[i]);
    out += " 0 1 ";
    number(out, f.radius);
    if (images) {
      out += ' ';
      number(out, std::int64_t((*f.image_x)[i]));
      out += ' ';
      number(out, std::int64_t((*f.image_y)[i]));
      out += " 0";
    }
    out += '\n';
  }
}

}  // namespace gpf
