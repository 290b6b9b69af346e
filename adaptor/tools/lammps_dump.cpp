// LAMMPS text dumps (`dump atom`, `dump custom`): the timestep, count, box and atom lines of
// each frame. See particle_file.h.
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

#include "text_scan.h"

namespace osao {

using namespace scan;

// The lines after ITEM: ATOMS: what each column is.
struct ParticleFileReader::DumpColumns {
  std::vector<std::string> names;
  std::vector<Column> role;
  bool old_style = false;  // old `dump atom`: id type xs ys zs [ix iy iz]
  bool scaled = false;     // xs ys zs: fractions of the cell
  bool has_radius = false;
  int scalar_at = -1;      // the `color_by` column
  int64_t atoms_line = 0;  // the line of ITEM: ATOMS
};

// The cell that scaled coordinates are fractions of.
struct ParticleFileReader::DumpCell {
  std::array<double, 3> lo{}, tilt{0, 0, 0};  // tilt: xy xz yz
  double lx = 0, ly = 0, lz = 0;
};

// Skips blank lines; at the end of the file says what was expected.
void ParticleFileReader::need_line(const std::string& expected) {
  do {
    if (!read_line(line_)) fail(expected + ", got end of file");
  } while (trim(line_).empty());
  split(line_, tok_);
}

bool ParticleFileReader::next_dump(ParticleFrame& frame) {
  tok_.reserve(32);
  if (!dump_timestep(frame)) return false;
  const int64_t count = dump_count();
  const DumpCell cell = dump_box(frame);
  DumpColumns columns = dump_columns();
  dump_atoms(frame, size_t(count), columns, cell);
  return true;
}

bool ParticleFileReader::dump_timestep(ParticleFrame& frame) {
  // ITEM: TIMESTEP (after optional ITEM: UNITS / ITEM: TIME of dump_modify units/time yes).
  do {
    if (!read_line(line_)) return false;
  } while (trim(line_).empty());
  clear_frame(frame);
  split(line_, tok_);
  while (is_item(tok_, {"UNITS"}) || is_item(tok_, {"TIME"})) {
    std::string item(trim(line_));
    need_line("expected a value after '" + item + "'");
    need_line("expected 'ITEM: TIMESTEP'");
  }
  if (!is_item(tok_, {"TIMESTEP"}) || tok_.size() != 2) {
    std::string what = "expected 'ITEM: TIMESTEP'";
    if (frame_index_ > 0) what += " (is the atom count of the previous frame wrong?)";
    fail(what + ", got " + quoted(line_));
  }
  need_line("expected a timestep after 'ITEM: TIMESTEP'");
  if (tok_.size() != 1 || !parse_int(tok_[0], frame.step)) {
    fail("expected a timestep (an integer), got " + quoted(line_));
  }

  return true;
}

int64_t ParticleFileReader::dump_count() {
  // ITEM: NUMBER OF ATOMS
  need_line("expected 'ITEM: NUMBER OF ATOMS'");
  if (!is_item(tok_, {"NUMBER", "OF", "ATOMS"}) || tok_.size() != 4) {
    fail("expected 'ITEM: NUMBER OF ATOMS', got " + quoted(line_));
  }
  need_line("expected an atom count after 'ITEM: NUMBER OF ATOMS'");
  int64_t count = -1;
  if (tok_.size() != 1 || !parse_int(tok_[0], count)) {
    fail("expected an atom count, got " + quoted(line_));
  }
  if (count < 0 || count > kMaxCount) {
    fail("expected an atom count between 0 and 2147483647, got " + quoted(line_));
  }

  return count;
}

ParticleFileReader::DumpCell ParticleFileReader::dump_box(ParticleFrame& frame) {
  // ITEM: BOX BOUNDS [xy xz yz] [pp pp pp]
  need_line("expected 'ITEM: BOX BOUNDS'");
  if (!is_item(tok_, {"BOX", "BOUNDS"})) fail("expected 'ITEM: BOX BOUNDS', got " + quoted(line_));
  bool triclinic = false;
  size_t t = 3;
  if (t < tok_.size() && tok_[t] == "abc") {
    fail(
        "expected an orthogonal or restricted triclinic box (general triclinic 'abc origin' "
        "boxes are not supported), got " +
        quoted(line_));
  }
  if (t < tok_.size() && tok_[t] == "xy") {
    if (tok_.size() < t + 3 || tok_[t + 1] != "xz" || tok_[t + 2] != "yz") {
      fail("expected 'xy xz yz' after 'ITEM: BOX BOUNDS', got " + quoted(line_));
    }
    triclinic = true;
    t += 3;
  }
  if (t < tok_.size()) {
    if (tok_.size() != t + 3) {
      fail("expected 3 boundary flags (like 'pp pp pp') in 'ITEM: BOX BOUNDS', got " +
           quoted(line_));
    }
    for (int a = 0; a < 3; ++a) {
      std::string_view f = tok_[t + a];
      bool ok = f.size() == 2;
      for (char c : f) ok = ok && (c == 'p' || c == 'f' || c == 's' || c == 'm');
      if (!ok) fail("expected a boundary flag (pp, ff, fs, sm, ...), got " + quoted(f));
      frame.box.periodic[a] = f[0] == 'p';
    }
  }
  DumpCell cell;
  std::array<double, 3>& tilt = cell.tilt;  // xy xz yz
  const size_t per_line = triclinic ? 3 : 2;
  static const char* const bound_names[2][3] = {
      {"xlo xhi", "ylo yhi", "zlo zhi"},
      {"xlo_bound xhi_bound xy", "ylo_bound yhi_bound xz", "zlo zhi yz"}};
  for (int a = 0; a < 3; ++a) {
    const std::string expected = std::string("expected ") + (triclinic ? "3" : "2") + " numbers (" +
                                 bound_names[triclinic][a] + ")";
    need_line(expected);
    double v[3];
    if (tok_.size() != per_line) fail(expected + ", got " + quoted(line_));
    for (size_t k = 0; k < per_line; ++k) {
      if (!parse_double(tok_[k], v[k])) fail(expected + ", got " + quoted(tok_[k]));
      if (!std::isfinite(v[k])) fail(expected + ", finite, got " + quoted(tok_[k]));
    }
    if (v[1] < v[0]) fail(expected + " with hi >= lo, got " + quoted(line_));
    frame.box.lo[a] = v[0];
    frame.box.hi[a] = v[1];
    if (triclinic) tilt[a] = v[2];
  }
  frame.has_box = true;
  frame.box.tilt = tilt;  // lo, hi are the bounds: Box's own convention
  // The cell itself, from the bounding box (LAMMPS dump doc).
  std::array<double, 3> lo = frame.box.lo, hi = frame.box.hi;
  if (triclinic) {
    const double xy = tilt[0], xz = tilt[1], yz = tilt[2];
    lo[0] -= std::min({0.0, xy, xz, xy + xz});
    hi[0] -= std::max({0.0, xy, xz, xy + xz});
    lo[1] -= std::min(0.0, yz);
    hi[1] -= std::max(0.0, yz);
  }
  const double lx = hi[0] - lo[0], ly = hi[1] - lo[1], lz = hi[2] - lo[2];

  cell.lo = lo, cell.lx = lx, cell.ly = ly, cell.lz = lz;
  return cell;
}

ParticleFileReader::DumpColumns ParticleFileReader::dump_columns() {
  DumpColumns d;
  // ITEM: ATOMS <columns>
  need_line("expected 'ITEM: ATOMS'");
  if (!is_item(tok_, {"ATOMS"})) fail("expected 'ITEM: ATOMS', got " + quoted(line_));
  const int64_t atoms_line = line_number_;
  std::vector<std::string> names;
  for (size_t k = 2; k < tok_.size(); ++k) names.emplace_back(tok_[k]);
  const bool old_style = names.empty();  // old `dump atom`: id type xs ys zs [ix iy iz]
  if (old_style) names = {"id", "type", "xs", "ys", "zs"};

  std::vector<Column> role(names.size(), Column::ignore);
  auto find = [&](const char* n) -> int {
    for (size_t k = 0; k < names.size(); ++k) {
      if (names[k] == n) return int(k);
    }
    return -1;
  };
  static const char* const families[4][3] = {
      {"x", "y", "z"}, {"xu", "yu", "zu"}, {"xs", "ys", "zs"}, {"xsu", "ysu", "zsu"}};
  int family = -1;
  for (int f = 0; f < 4 && family < 0; ++f) {
    if (find(families[f][0]) >= 0 && find(families[f][1]) >= 0 && find(families[f][2]) >= 0) {
      family = f;
    }
  }
  if (family < 0) {
    // Name what is missing from the family that came closest.
    int best = 0, best_n = -1;
    for (int f = 0; f < 4; ++f) {
      int n = 0;
      for (int a = 0; a < 3; ++a) n += find(families[f][a]) >= 0;
      if (n > best_n) best = f, best_n = n;
    }
    std::string missing;
    for (int a = 0; a < 3; ++a) {
      if (find(families[best][a]) < 0)
        missing += std::string(missing.empty() ? "" : " ") + families[best][a];
    }
    fail("expected position columns x y z (or xu yu zu, xs ys zs, xsu ysu zsu), missing " +
         missing + ", got " + quoted(line_));
  }
  const bool scaled = family >= 2;
  for (int a = 0; a < 3; ++a) {
    role[find(families[family][a])] = Column(int(Column::px) + a);
  }
  int k;
  if ((k = find("id")) >= 0) role[k] = Column::id;
  if ((k = find("type")) >= 0) role[k] = Column::type;
  bool has_radius = false;
  if ((k = find("radius")) >= 0) {
    role[k] = Column::radius;
    has_radius = true;
  } else if ((k = find("diameter")) >= 0) {
    role[k] = Column::diameter;
    has_radius = true;
  }

  // The `color_by` column: any column, positions and types included.
  const int scalar_at = scalar_column_.empty() ? -1 : find(scalar_column_.c_str());
  if (!scalar_column_.empty() && scalar_at < 0)
    fail("`color_by " + scalar_column_ + "` needs a column '" + scalar_column_ +
         "', and this dump has " + join(names) + "; dump it, or colour by one of those");
  d.names = std::move(names), d.role = std::move(role);
  d.old_style = old_style, d.scaled = scaled, d.has_radius = has_radius;
  d.scalar_at = scalar_at, d.atoms_line = atoms_line;
  return d;
}

void ParticleFileReader::dump_atoms(ParticleFrame& frame, size_t n, DumpColumns& d,
                                    const DumpCell& cell) {
  std::vector<std::string>& names = d.names;
  const bool old_style = d.old_style;
  const int scalar_at = d.scalar_at;
  const int64_t atoms_line = d.atoms_line;
  const size_t reserve = std::min(n, kMaxReserve);
  frame.position.reserve(3 * reserve);
  frame.type.reserve(reserve);
  if (d.has_radius) frame.radius.reserve(reserve);
  if (scalar_at >= 0) frame.scalar.reserve(reserve);
  size_t ncols = names.size();
  std::string expected_cols = std::to_string(ncols) + " columns (" + join(names) + ")";

  for (size_t i = 0; i < n; ++i) {
    if (!read_line(line_)) {
      fail("expected " + std::to_string(n) + " atom lines after line " +
           std::to_string(atoms_line) + ", file ends at line " + std::to_string(line_number_));
    }
    split(line_, tok_);
    if (old_style && i == 0 && tok_.size() == 8) {
      names = {"id", "type", "xs", "ys", "zs", "ix", "iy", "iz"};
      d.role.resize(8, Column::ignore);
      ncols = 8;
      expected_cols = "8 columns (" + join(names) + ")";
    }
    if (tok_.size() != ncols || tok_[0] == "ITEM:") {
      if (!tok_.empty() && tok_[0] == "ITEM:") {
        fail("expected " + std::to_string(n) + " atom lines after line " +
             std::to_string(atoms_line) + " (NUMBER OF ATOMS), got " + quoted(line_) + " after " +
             std::to_string(i));
      }
      fail("expected " + expected_cols + ", got " + std::to_string(tok_.size()));
    }
    double p[3] = {0, 0, 0};
    int64_t type = 1;
    double r = 0;
    dump_atom(d, p, type, r);
    if (scalar_at >= 0) {
      double v;
      if (!parse_double(tok_[scalar_at], v))
        fail("expected a number for " + names[scalar_at] + " (color_by), got " +
             quoted(tok_[scalar_at]));
      frame.scalar.push_back(v);
    }
    if (d.scaled) {
      const double xs = p[0], ys = p[1], zs = p[2];
      const auto &lo = cell.lo, &tilt = cell.tilt;
      p[0] = lo[0] + xs * cell.lx + ys * tilt[0] + zs * tilt[1];
      p[1] = lo[1] + ys * cell.ly + zs * tilt[2];
      p[2] = lo[2] + zs * cell.lz;
    }
    frame.position.insert(frame.position.end(), p, p + 3);
    frame.type.push_back(int32_t(type));
    if (d.has_radius) frame.radius.push_back(r);
  }
}

// The values of one atom line (tok_) that make the atom: position, type, radius.
void ParticleFileReader::dump_atom(const DumpColumns& d, double p[3], int64_t& type, double& r) {
  for (size_t c = 0; c < d.role.size(); ++c) {
    switch (d.role[c]) {
      case Column::ignore:
        break;
      case Column::id: {
        int64_t id;
        if (!parse_int(tok_[c], id)) fail("expected an integer atom id, got " + quoted(tok_[c]));
        break;
      }
      case Column::type:
        if (!parse_int(tok_[c], type) || type < 1 || type > kMaxCount) {
          fail("expected an atom type (an integer >= 1), got " + quoted(tok_[c]));
        }
        break;
      case Column::px:
      case Column::py:
      case Column::pz: {
        int a = int(d.role[c]) - int(Column::px);
        if (!parse_double(tok_[c], p[a])) {
          fail("expected a number for " + d.names[c] + ", got " + quoted(tok_[c]));
        }
        break;
      }
      case Column::radius:
      case Column::diameter:
        if (!parse_double(tok_[c], r)) {
          fail("expected a number for " + d.names[c] + ", got " + quoted(tok_[c]));
        }
        if (d.role[c] == Column::diameter) r *= 0.5;
        break;
    }
  }
}

}  // namespace osao
