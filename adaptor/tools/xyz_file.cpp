// XYZ and extended XYZ files: the count line, the comment (lattice and periodicity) and the
// atom lines of each frame. See particle_file.h.
#include "particle_file.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>
#include <system_error>
#include <type_traits>

#include "config/keywords.h"  // kMaxTypes; it brings std::quoted, hence scan::quoted below
#include "text_scan.h"

namespace osao {

using namespace scan;

namespace {

// Reads key=value pairs of an extended XYZ comment line (values may be "quoted").
// Calls `on(key, value)` for each.
template <typename F>
void for_each_key_value(std::string_view s, F on) {
  size_t i = 0, n = s.size();
  while (i < n) {
    while (i < n && is_space(s[i])) ++i;
    size_t kb = i;
    while (i < n && !is_space(s[i]) && s[i] != '=') ++i;
    std::string_view key = s.substr(kb, i - kb);
    size_t j = i;
    while (j < n && is_space(s[j])) ++j;
    if (j < n && s[j] == '=') {
      ++j;
      while (j < n && is_space(s[j])) ++j;
      std::string_view value;
      if (j < n && (s[j] == '"' || s[j] == '\'')) {
        char q = s[j++];
        size_t vb = j;
        while (j < n && s[j] != q) ++j;
        value = s.substr(vb, j - vb);
        if (j < n) ++j;
      } else {
        size_t vb = j;
        while (j < n && !is_space(s[j])) ++j;
        value = s.substr(vb, j - vb);
      }
      i = j;
      if (!key.empty()) on(key, value);
    } else if (key.empty()) {
      ++i;  // a stray character
    }
  }
}

bool parse_bool(std::string_view s, bool& v) {
  if (iequals(s, "t") || iequals(s, "true") || s == "1") return v = true, true;
  if (iequals(s, "f") || iequals(s, "false") || s == "0") return v = false, true;
  return false;
}

}  // namespace

namespace {

// Bounding box of the cell spanned by a, b, c from the origin (the cell itself when the lattice
// is diagonal).
Box lattice_bounds(const std::array<double, 9>& lattice) {
  Box b;
  for (int a = 0; a < 3; ++a) {
    double lo = 0, hi = 0;
    for (int corner = 1; corner < 8; ++corner) {
      double v = 0;
      for (int vec = 0; vec < 3; ++vec) {
        if (corner & (1 << vec)) v += lattice[3 * vec + a];
      }
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    b.lo[a] = lo;
    b.hi[a] = hi;
  }
  return b;
}

// The number after `label` in a comment line ("Timestep: 500"), if one follows it.
template <typename T>
bool number_after(std::string_view line, std::string_view label, T& v) {
  const size_t at = line.find(label);
  if (at == std::string_view::npos) return false;
  std::string_view rest = trim(line.substr(at + label.size()));
  rest = rest.substr(0, std::min(rest.find_first_of(" \t"), rest.size()));
  if constexpr (std::is_integral_v<T>) {
    int64_t n;
    return parse_int(rest, n) && (v = n, true);
  } else {
    return parse_double(rest, v);
  }
}

// Angstrom per unit of an i-PI length unit ("atomic_unit" is the bohr), 0 for one unknown.
double ipi_length_unit(std::string_view unit) {
  if (unit.empty() || iequals(unit, "angstrom")) return 1;
  if (iequals(unit, "atomic_unit") || iequals(unit, "bohr")) return 0.529177210903;
  if (iequals(unit, "nanometer")) return 10;
  if (iequals(unit, "picometer")) return 0.01;
  return 0;
}

// The unit in braces after `name` ("cell{atomic_unit}"), or after the first other name
// ("positions{angstrom}", "x_centroid{angstrom}") when `name` is empty.
std::string_view ipi_unit(std::string_view line, std::string_view name) {
  for (size_t open = line.find('{'); open != std::string_view::npos;
       open = line.find('{', open + 1)) {
    const size_t start = line.find_last_of(" \t", open) + 1;  // npos + 1 is 0
    const std::string_view before = line.substr(start, open - start);
    if (name.empty() ? before == "cell" : before != name) continue;
    const size_t close = line.find('}', open);
    if (close == std::string_view::npos) return {};
    return line.substr(open + 1, close - open - 1);
  }
  return {};
}

}  // namespace

// i-PI's xyz comment line: "# CELL(abcABC): a b c alpha beta gamma Step: N Bead: K
// positions{angstrom} cell{atomic_unit}", the cell in its own unit. Sets the lattice (in the
// positions' unit, a along x and b in the xy plane, every side periodic) and the step.
void ParticleFileReader::ipi_comment(std::string_view line, XyzCell& cell, int64_t& step) {
  const size_t at = line.find("CELL(abcABC):");
  if (at == std::string_view::npos) return;
  number_after(line, "Step:", step);
  std::vector<std::string_view> tok;
  split(line.substr(at + 13), tok);
  double v[6];
  for (int k = 0; k < 6; ++k)
    if (size_t(k) >= tok.size() || !parse_double(tok[k], v[k]) || !std::isfinite(v[k]))
      fail("expected 6 numbers after CELL(abcABC): (i-PI's a b c alpha beta gamma), got " +
           scan::quoted(line.substr(at + 13)));
  const std::string_view cell_unit = ipi_unit(line, "cell"), atom_unit = ipi_unit(line, "");
  const double cell_scale = ipi_length_unit(cell_unit), atom_scale = ipi_length_unit(atom_unit);
  if (cell_scale == 0 || atom_scale == 0)
    fail("unknown i-PI length unit '" + std::string(cell_scale == 0 ? cell_unit : atom_unit) +
         "' (known: atomic_unit, angstrom, nanometer, picometer)");
  if (v[0] <= 0 || v[1] <= 0 || v[2] <= 0) return;  // no cell: framed by the atoms
  const double scale = cell_scale / atom_scale, pi = std::acos(-1.0);
  const double a = v[0] * scale, b = v[1] * scale, c = v[2] * scale;
  const double ca = std::cos(v[3] * pi / 180), cb = std::cos(v[4] * pi / 180);
  const double cg = std::cos(v[5] * pi / 180), sg = std::sin(v[5] * pi / 180);
  const double cy = c * (ca - cb * cg) / sg, cz2 = c * c - c * cb * c * cb - cy * cy;
  if (!(sg > 0) || !(cz2 > 0))
    fail("CELL(abcABC): the angles " + std::to_string(v[3]) + " " + std::to_string(v[4]) + " " +
         std::to_string(v[5]) + " make no cell");
  cell.lattice = {a, 0, 0, b * cg, b * sg, 0, c * cb, cy, std::sqrt(cz2)};
  // The restricted form wants exact zeros and a cos(90 degrees) of 6e-17 is a tilt: rounded.
  for (double& x : cell.lattice)
    if (std::abs(x) < 1e-12 * std::max({a, b, c})) x = 0;
  cell.has_lattice = cell.has_pbc = true;
  cell.pbc = {true, true, true};
}

// Extended XYZ's comment line: Lattice="ax ay az bx by bz cx cy cz" pbc="T T T".
ParticleFileReader::XyzCell ParticleFileReader::xyz_comment(const std::string& line) {
  XyzCell cell;
  std::vector<std::string_view> tok;
  for_each_key_value(line, [&](std::string_view key, std::string_view value) {
    if (iequals(key, "lattice")) {
      split(value, tok);
      if (tok.size() != 9)
        fail("expected 9 numbers in Lattice=\"...\", got " + scan::quoted(value));
      for (int k = 0; k < 9; ++k) {
        if (!parse_double(tok[k], cell.lattice[k]) || !std::isfinite(cell.lattice[k])) {
          fail("expected 9 numbers in Lattice=\"...\", got " + scan::quoted(tok[k]));
        }
      }
      cell.has_lattice = true;
    } else if (iequals(key, "pbc")) {
      split(value, tok);
      if (tok.size() != 3) fail("expected 3 flags in pbc=\"T T T\", got " + scan::quoted(value));
      for (int k = 0; k < 3; ++k) {
        if (!parse_bool(tok[k], cell.pbc[k])) {
          fail("expected T or F in pbc=\"...\", got " + scan::quoted(tok[k]));
        }
      }
      cell.has_pbc = true;
    } else if (iequals(key, "origin")) {
      split(value, tok);
      if (tok.size() != 3) fail("expected 3 numbers in Origin=\"...\", got " + scan::quoted(value));
      for (int k = 0; k < 3; ++k) {
        if (!parse_double(tok[k], cell.origin[k]) || !std::isfinite(cell.origin[k]))
          fail("expected 3 numbers in Origin=\"...\", got " + scan::quoted(tok[k]));
      }
    } else if (iequals(key, "properties")) {
      cell.properties = value;
    } else if (iequals(key, "time")) {  // ASE's and others' Time=0.5
      double t;
      if (parse_double(trim(value), t) && std::isfinite(t)) cell.time = t;
    }
  });

  return cell;
}

// What each value of an atom line is. Without Properties: name x y z, and anything after them
// ignored; with them, exactly the columns they declare.
struct ParticleFileReader::XyzColumns {
  bool declared = false;
  size_t width = 4;  // values per atom line (at least, when not declared)
  int species = 0, pos = 1, radius = -1, scalar = -1;  // the first value of each; -1: none
  std::string layout = "name x y z";                   // for messages
};

// Extended XYZ's Properties=name:type:width:...: species (S:1, or I:1 types), pos (R:3), radius
// or radii (R:1), the `color_by` column (R or I, width 1); the others are skipped by their width.
ParticleFileReader::XyzColumns ParticleFileReader::xyz_columns(const std::string& properties) {
  XyzColumns c;
  if (properties.empty() && !scalar_column_.empty())
    fail("`color_by " + scalar_column_ + "` needs a property '" + scalar_column_ +
         "' in an extended XYZ comment line (Properties=species:S:1:pos:R:3:" + scalar_column_ +
         ":R:1), and this frame declares none");
  if (properties.empty()) return c;
  std::vector<std::string_view> f;
  for (size_t b = 0;;) {
    const size_t e = std::min(properties.find(':', b), properties.size());
    f.push_back(std::string_view(properties).substr(b, e - b));
    if (e == properties.size()) break;
    b = e + 1;
  }
  const std::string expected =
      "expected Properties=name:type:width:... (type S, R, I or L, width 1 to 1000), got ";
  if (f.size() % 3 != 0) fail(expected + scan::quoted(properties));
  c = XyzColumns{true, 0, -1, -1, -1, -1, properties};
  std::vector<std::string> names;
  for (size_t k = 0; k < f.size(); k += 3) {
    const std::string_view name = f[k], type = f[k + 1];
    int64_t width = 0;
    if (name.empty() || type.size() != 1 ||
        std::string_view("SRILsril").find(type[0]) == std::string_view::npos ||
        !parse_int(f[k + 2], width) || width < 1 || width > 1000)
      fail(expected +
           scan::quoted(std::string(name) + ":" + std::string(type) + ":" + std::string(f[k + 2])));
    const char t = char(std::toupper(static_cast<unsigned char>(type[0])));
    const bool one_number = width == 1 && (t == 'R' || t == 'I');
    auto take = [&](int& at, bool fits, const char* form) {
      if (!fits)
        fail("expected " + std::string(name) + " as " + form + " in Properties, got " +
             scan::quoted(std::string(name) + ":" + std::string(type) + ":" +
                          std::string(f[k + 2])));
      at = int(c.width);
    };
    if (name == "species")
      take(c.species, width == 1 && (t == 'S' || t == 'I'), "S:1 or I:1");
    else if (name == "pos")
      take(c.pos, width == 3 && t == 'R', "R:3");
    else if (name == "radius" || name == "radii")
      take(c.radius, one_number, "R:1");
    if (!scalar_column_.empty() && name == scalar_column_)
      take(c.scalar, one_number, "R:1 or I:1 (one number per atom, for color_by)");
    names.emplace_back(name);
    c.width += size_t(width);
  }
  if (c.pos < 0) fail("expected pos:R:3 in Properties, got " + scan::quoted(properties));
  if (!scalar_column_.empty() && c.scalar < 0)
    fail("`color_by " + scalar_column_ + "` needs a property '" + scalar_column_ +
         "' in the Properties of each frame, and this one has " + join(names));
  return c;
}

// The type of an atom's name: an integer type, or a name numbered in the order of first
// appearance. Only the colour table's types (1 to kMaxTypes) are told apart: names past the
// kMaxTypes-th are all kMaxTypes + 1, drawn grey as any type past the table. So a file of
// per-atom labels (C1 ... CN) keeps a table of at most kMaxTypes names.
int64_t ParticleFileReader::xyz_type(std::string_view name, int& last_element) {
  int64_t type;
  const bool numeric =
      (name[0] >= '0' && name[0] <= '9') ||
      ((name[0] == '-' || name[0] == '+') && name.size() > 1 && name[1] >= '0' && name[1] <= '9');
  if (numeric) {
    if (!parse_int(name, type) || type < 1 || type > kMaxCount) {
      fail("expected an element name or an atom type (an integer >= 1), got " + scan::quoted(name));
    }
    return type;
  }
  int e = -1;
  if (last_element >= 0 && xyz_elements_[last_element] == name) {
    e = last_element;
  } else if (auto known = xyz_element_index_.find(std::string(name));
             known != xyz_element_index_.end()) {
    e = known->second;
  } else if (xyz_elements_.size() < size_t(kMaxTypes)) {
    xyz_elements_.emplace_back(name);
    e = int(xyz_elements_.size() - 1);
    xyz_element_index_.emplace(xyz_elements_.back(), e);
  } else {
    return kMaxTypes + 1;
  }
  last_element = e;
  return e + 1;
}

void ParticleFileReader::continue_names(const std::vector<std::string>& names) {
  xyz_elements_.clear();
  xyz_element_index_.clear();
  for (const std::string& name : names) {
    if (xyz_elements_.size() == size_t(kMaxTypes)) break;
    if (xyz_element_index_.emplace(name, int(xyz_elements_.size())).second)
      xyz_elements_.push_back(name);
  }
}

// One atom line's values, as the columns say.
void ParticleFileReader::xyz_atom(const XyzColumns& c, const std::vector<std::string_view>& tok,
                                  int& last_element, ParticleFrame& frame) {
  const int64_t type = c.species >= 0 ? xyz_type(tok[c.species], last_element) : 1;
  double p[3];
  for (int a = 0; a < 3; ++a) {
    if (!parse_double(tok[c.pos + a], p[a]))
      fail(std::string("expected a number for ") + "xyz"[a] + ", got " +
           scan::quoted(tok[c.pos + a]));
  }
  frame.position.insert(frame.position.end(), p, p + 3);
  frame.type.push_back(int32_t(type));
  double v;
  if (c.radius >= 0) {
    if (!parse_double(tok[c.radius], v))
      fail("expected a number for the radius, got " + scan::quoted(tok[c.radius]));
    frame.radius.push_back(v);
  }
  if (c.scalar >= 0) {
    if (!parse_double(tok[c.scalar], v))
      fail("expected a number for " + scalar_column_ + " (color_by), got " +
           scan::quoted(tok[c.scalar]));
    frame.scalar.push_back(v);
  }
}

bool ParticleFileReader::next_xyz(ParticleFrame& frame) {
  std::string line;
  std::vector<std::string_view> tok;
  tok.reserve(16);

  do {
    if (!read_line(line)) return false;
  } while (trim(line).empty());
  clear_frame(frame);
  frame.step = frame_index_;
  int64_t count = -1;
  if (!parse_int(trim(line), count)) {
    std::string what = "expected an atom count";
    if (frame_index_ > 0) what += " (is the atom count of the previous frame wrong?)";
    fail(what + ", got " + scan::quoted(line));
  }
  if (count < 0 || count > kMaxCount) {
    fail("expected an atom count between 0 and " + std::to_string(kMaxCount) + ", got " +
         scan::quoted(line));
  }
  const int64_t count_line = line_number_;
  const size_t n = size_t(count);

  if (!read_line(line)) {
    fail("expected a comment line after the atom count at line " + std::to_string(count_line) +
         ", file ends at line " + std::to_string(line_number_));
  }
  // LAMMPS's `dump xyz` writes " Atoms. Timestep: 500" (and " Time: 2.5" with dump_modify time
  // yes): the frames then carry the run's steps, as its other dumps do.
  number_after(line, "Timestep:", frame.step);
  number_after(line, "Time:", frame.time);
  XyzCell cell = xyz_comment(line);
  if (std::isfinite(cell.time)) frame.time = cell.time;
  if (!cell.has_lattice) ipi_comment(line, cell, frame.step);
  const XyzColumns columns = xyz_columns(cell.properties);
  const size_t reserve = std::min(n, kMaxReserve);
  frame.position.reserve(3 * reserve);
  frame.type.reserve(reserve);
  int last_element = -1;  // index into xyz_elements_ of the previous line's name
  for (size_t i = 0; i < n; ++i) {
    if (!read_line(line)) {
      fail("expected " + std::to_string(n) + " atom lines after line " +
           std::to_string(count_line + 1) + ", file ends at line " + std::to_string(line_number_));
    }
    split(line, tok);
    if (tok.size() < columns.width || (columns.declared && tok.size() != columns.width)) {
      if (tok.size() == 1 && is_integer_line(tok[0])) {
        fail("expected " + std::to_string(n) + " atom lines after line " +
             std::to_string(count_line + 1) + " (atom count at line " + std::to_string(count_line) +
             "), got " + scan::quoted(line) + " after " + std::to_string(i));
      }
      fail("expected " + std::string(columns.declared ? "" : "at least ") +
           std::to_string(columns.width) + " columns (" + columns.layout + "), got " +
           std::to_string(tok.size()) + cut_note());
    }
    xyz_atom(columns, tok, last_element, frame);
  }

  frame.type_names = xyz_elements_;  // the names so far, in the order of their types

  if (cell.has_lattice) {
    const auto& l = cell.lattice;  // a b c, each x y z
    // A lattice in LAMMPS's restricted form (a along x, b in the xy plane) is a triclinic cell
    // with tilts; any other is drawn as its bounding box.
    // The cell's corner is the origin, or Origin="x y z" (OVITO writes it: a LAMMPS box from
    // -L/2 to L/2 was drawn from 0 to L, its atoms outside it).
    const bool restricted = l[1] == 0 && l[2] == 0 && l[5] == 0 && l[0] > 0 && l[4] > 0 && l[8] > 0;
    const auto& o = cell.origin;
    frame.box = restricted
                    ? Box::cell(o, {o[0] + l[0], o[1] + l[4], o[2] + l[8]}, {l[3], l[6], l[7]})
                    : lattice_bounds(cell.lattice);
    if (!restricted)
      for (int a = 0; a < 3; ++a) frame.box.lo[a] += o[a], frame.box.hi[a] += o[a];
    if (cell.has_pbc) frame.box.periodic = cell.pbc;
    frame.has_box = true;
  } else {
    bounds_of_positions(frame);
  }
  return true;
}

}  // namespace osao
