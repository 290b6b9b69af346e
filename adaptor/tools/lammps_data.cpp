#include "tools/lammps_data.h"

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <numeric>
#include <sstream>

namespace osao {

namespace {

// Columns of an Atoms line by atom style: where the type, the position and the diameter are.
struct Style {
  const char* name;
  int columns, type, x, diameter;  // diameter -1: none
};
constexpr Style kStyles[] = {
    {"atomic", 5, 1, 2, -1}, {"charge", 6, 1, 3, -1},    {"bond", 6, 2, 3, -1},
    {"angle", 6, 2, 3, -1},  {"molecular", 6, 2, 3, -1}, {"full", 7, 2, 4, -1},
    {"sphere", 7, 1, 4, 2},
};

std::vector<std::string> words(const std::string& line) {
  std::vector<std::string> w;
  std::istringstream s(line.substr(0, line.find('#')));
  for (std::string t; s >> t;) w.push_back(t);
  return w;
}

struct Reader {
  std::istream& in;
  const std::string& name;
  size_t line_number = 0;

  // At most 1 MiB a line: a file without line breaks must not take the memory before it is
  // refused.
  bool next(std::string& line) {
    line.clear();
    std::streambuf& buf = *in.rdbuf();
    int c;
    while ((c = buf.sbumpc()) != std::char_traits<char>::eof() && c != '\n') {
      if (line.size() == size_t(1) << 20) {
        ++line_number;
        fail("a line longer than 1 MiB");
      }
      line.push_back(char(c));
    }
    if (c == std::char_traits<char>::eof() && line.empty()) return false;
    ++line_number;
    return true;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw DataFileError(name + ":" + std::to_string(line_number) + ": " + what);
  }
  double number(const std::string& w) const {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(w.c_str(), &end);
    if (*end || end == w.c_str() || errno == ERANGE || !(std::abs(v) < 1e30))
      fail("'" + w + "' is not a finite number");
    return v;
  }
  int64_t integer(const std::string& w) const {
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(w.c_str(), &end, 10);
    if (*end || end == w.c_str() || errno == ERANGE) fail("'" + w + "' is not an integer");
    return v;
  }
};

const Style& style_of(const Reader& r, const std::string& comment, size_t columns) {
  const std::vector<std::string> w = words(comment);
  if (!w.empty()) {
    for (const Style& s : kStyles)
      if (w[0] == s.name) return s;
    r.fail("atom style '" + w[0] + "': osao reads " + data_atom_styles());
  }
  if (columns == 5 || columns == 8) return kStyles[0];
  r.fail(
      "the Atoms section names no atom style: write it as 'Atoms # full' (or the style of the "
      "run's atom_style), or give osao-render --atom-style full");
}

// A header line: the atom count, the atom types, the box and its tilt.
void header_line(const Reader& r, const std::vector<std::string>& w, LammpsData& d, int64_t& atoms,
                 int64_t& bonds) {
  if (w.back() == "atoms" && w.size() == 2) {
    atoms = r.integer(w[0]);
    if (atoms < 0) r.fail("a negative atom count");
  }
  if (w.back() == "bonds" && w.size() == 2) {
    bonds = r.integer(w[0]);
    if (bonds < 0) r.fail("a negative bond count");
  }
  if (w.size() == 3 && w[1] == "atom" && w[2] == "types") {
    const int64_t types = r.integer(w[0]);
    if (types < 1 || types > INT32_MAX) r.fail("'" + w[0] + "' atom types: give 1 or more");
    d.atom_types = int(types);
  }
  for (const char* general : {"avec", "bvec", "cvec"})
    if (w.back() == general || (w.size() >= 2 && w[w.size() - 2] == "abc"))
      r.fail(
          "a general triclinic box (avec, bvec, cvec): osao reads LAMMPS's restricted "
          "triclinic form (xlo xhi ... xy xz yz), which write_data writes by default");
  for (int a = 0; a < 3; ++a) {
    const std::string lo = std::string(1, "xyz"[a]) + "lo", hi = std::string(1, "xyz"[a]) + "hi";
    if (w.size() == 4 && w[2] == lo && w[3] == hi) {
      d.lo[a] = r.number(w[0]), d.hi[a] = r.number(w[1]);
      if (!(d.hi[a] > d.lo[a]))
        r.fail(lo + " " + hi + ": the box's upper side is not above its lower");
      d.has_box = true;
    }
  }
  if (w.size() == 6 && w[3] == "xy" && w[4] == "xz" && w[5] == "yz")
    for (int k = 0; k < 3; ++k) d.tilt[k] = r.number(w[k]);
}

// An Atoms line of atom style `s`.
void atom_line(const Reader& r, const std::vector<std::string>& w, const Style& s, LammpsData& d) {
  if (int(w.size()) != s.columns && int(w.size()) != s.columns + 3)
    r.fail("an Atoms line of atom style " + std::string(s.name) + " has " +
           std::to_string(s.columns) + " columns (or 3 more image flags), not " +
           std::to_string(w.size()));
  d.id.push_back(r.integer(w[0]));
  const int64_t type = r.integer(w[size_t(s.type)]);
  if (type < 1 || type > INT32_MAX || (d.atom_types > 0 && type > d.atom_types))
    r.fail("atom type " + w[size_t(s.type)] + " is outside 1.." + std::to_string(d.atom_types));
  d.type.push_back(int32_t(type));
  for (int a = 0; a < 3; ++a) d.x.push_back(r.number(w[size_t(s.x + a)]));
  if (s.diameter >= 0) {
    const double diameter = r.number(w[size_t(s.diameter)]);
    if (diameter < 0) r.fail("a negative diameter");
    d.radius.push_back(diameter / 2);
  }
}

// A Bonds line: ID, type, the two atoms' IDs (turned into indices once the atoms are sorted).
void bond_line(const Reader& r, const std::vector<std::string>& w, std::vector<int64_t>& ids,
               std::vector<int32_t>& types) {
  if (w.size() < 4) r.fail("a Bonds line needs ID, type and two atom IDs");
  const int64_t type = r.integer(w[1]);
  if (type < 0 || type > INT32_MAX) r.fail("bond type '" + w[1] + "' is not 0 or more");
  types.push_back(int32_t(type));
  ids.push_back(r.integer(w[2]));
  ids.push_back(r.integer(w[3]));
}

// The bonds' atom IDs as indices into the atoms sorted by ID.
void index_bonds(LammpsData& d, const std::vector<int64_t>& ids, const std::string& name) {
  d.bonds.reserve(ids.size());
  for (int64_t id : ids) {
    auto at = std::lower_bound(d.id.begin(), d.id.end(), id);
    if (at == d.id.end() || *at != id)
      throw DataFileError(name + ": a bond names atom ID " + std::to_string(id) +
                          ", which the Atoms section does not have");
    d.bonds.push_back(int32_t(at - d.id.begin()));
  }
}

// `d`'s atoms by ID, as a simulation numbers them; an ID twice is an error.
LammpsData sorted_by_id(const LammpsData& d, const std::string& name) {
  std::vector<size_t> order(d.id.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return d.id[a] < d.id[b]; });
  LammpsData sorted = d;
  for (size_t k = 0; k < order.size(); ++k) {
    const size_t i = order[k];
    if (k && d.id[i] == sorted.id[k - 1])
      throw DataFileError(name + ": atom ID " + std::to_string(d.id[i]) + " appears twice");
    sorted.id[k] = d.id[i], sorted.type[k] = d.type[i];
    for (int a = 0; a < 3; ++a) sorted.x[3 * k + a] = d.x[3 * i + a];
    if (!d.radius.empty()) sorted.radius[k] = d.radius[i];
  }
  return sorted;
}

// `v` into [lo, lo + period) as Domain::remap moves it: a period at a time (an atom beyond more
// than one is first brought within one, exactly, by fmod: no loop over a far-off atom's periods).
double into_period(double v, double lo, double period) {
  const double hi = lo + period;
  if (v >= lo && v < hi) return v;
  if (v < lo - period || v >= hi + period) {
    double r = std::fmod(v - lo, period);
    if (r < 0) r += period;
    v = lo + r;
  }
  while (v < lo) v += period;
  while (v >= hi) v -= period;
  return std::max(v, lo);
}

}  // namespace

void wrap_into_cell(LammpsData& d, const std::array<bool, 3>& periodic) {
  if (!d.has_box) return;
  const double lx = d.hi[0] - d.lo[0], ly = d.hi[1] - d.lo[1], lz = d.hi[2] - d.lo[2];
  const double xy = d.tilt[0], xz = d.tilt[1], yz = d.tilt[2];
  const bool tilted = xy != 0 || xz != 0 || yz != 0;
  for (size_t i = 0; i + 2 < d.x.size(); i += 3) {
    double* p = &d.x[i];
    if (!tilted) {
      const double period[3] = {lx, ly, lz};
      for (int a = 0; a < 3; ++a)
        if (periodic[a]) p[a] = into_period(p[a], d.lo[a], period[a]);
      continue;
    }
    // Domain::x2lamda and lamda2x: the position in the cell's vectors a = (lx, 0, 0),
    // b = (xy, ly, 0), c = (xz, yz, lz) from its origin, each periodic one into [0, 1).
    const double dx = p[0] - d.lo[0], dy = p[1] - d.lo[1], dz = p[2] - d.lo[2];
    double s[3] = {dx / lx - xy * dy / (lx * ly) + (yz * xy - ly * xz) * dz / (lx * ly * lz),
                   dy / ly - yz * dz / (ly * lz), dz / lz};
    bool moved = false;
    for (int a = 0; a < 3; ++a)
      if (periodic[a] && !(s[a] >= 0 && s[a] < 1)) s[a] = into_period(s[a], 0, 1), moved = true;
    if (!moved) continue;  // inside: as given, not rounded through the fractions
    p[0] = d.lo[0] + lx * s[0] + xy * s[1] + xz * s[2];
    p[1] = d.lo[1] + ly * s[1] + yz * s[2];
    p[2] = d.lo[2] + lz * s[2];
  }
}

bool is_data_atom_style(const std::string& style) {
  return std::any_of(std::begin(kStyles), std::end(kStyles),
                     [&](const Style& s) { return style == s.name; });
}

const char* data_atom_styles() {
  return "atomic, charge, bond, angle, molecular, full and sphere";
}

LammpsData read_lammps_data(std::istream& in, const std::string& name,
                            const std::string& atom_style) {
  Reader r{in, name};
  LammpsData d;
  std::string line;
  r.next(line);  // the first line is a title
  int64_t atoms = -1, bonds = 0;
  bool in_atoms = false, in_bonds = false;
  std::vector<int64_t> bond_ids;
  const Style* style = nullptr;
  std::string style_comment;
  while (r.next(line)) {
    const std::vector<std::string> w = words(line);
    if (w.empty()) continue;
    const bool keyword_line = std::isalpha(static_cast<unsigned char>(w[0][0]));
    if (keyword_line) {  // a section starts (its entries follow a blank line)
      in_atoms = w[0] == "Atoms";
      in_bonds = w[0] == "Bonds";
      if (in_atoms) {
        if (d.id.size()) r.fail("a second Atoms section");
        const size_t hash = line.find('#');
        style_comment = hash == std::string::npos ? atom_style : line.substr(hash + 1);
      }
      continue;
    }
    if (!in_atoms && !in_bonds && d.id.empty() && w.size() >= 2 && !style) {  // the header
      header_line(r, w, d, atoms, bonds);
      continue;
    }
    if (in_bonds) {
      bond_line(r, w, bond_ids, d.bond_type);
      continue;
    }
    if (!in_atoms) continue;  // Masses, Velocities, Angles...: not drawn
    if (!style) style = &style_of(r, style_comment, w.size());
    atom_line(r, w, *style, d);
  }
  if (d.id.empty()) throw DataFileError(name + ": no Atoms section: is this a LAMMPS data file?");
  if (atoms < 0)
    throw DataFileError(name + ": no 'N atoms' line in the header: is this a LAMMPS data file?");
  if (size_t(atoms) != d.id.size())
    throw DataFileError(name + ": the header says " + std::to_string(atoms) +
                        " atoms, the Atoms section has " + std::to_string(d.id.size()));
  if (size_t(bonds) != d.bond_type.size())
    throw DataFileError(name + ": the header says " + std::to_string(bonds) +
                        " bonds, the Bonds section has " + std::to_string(d.bond_type.size()));
  d.atom_style = style->name;
  LammpsData sorted = sorted_by_id(d, name);
  index_bonds(sorted, bond_ids, name);
  return sorted;
}

LammpsData read_lammps_data_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DataFileError(path + ": " + std::strerror(errno));
  return read_lammps_data(in, path);
}

}  // namespace osao
