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
#include "tools/dump_columns.h"

namespace osao {

using namespace scan;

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
    const bool time = is_item(tok_, {"TIME"});
    std::string item(trim(line_));
    need_line("expected a value after '" + item + "'");
    if (time && (tok_.size() != 1 || !parse_double(tok_[0], frame.time)))
      fail("expected a time (a number) after 'ITEM: TIME', got " + quoted(line_));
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
    fail("expected an atom count between 0 and " + std::to_string(kMaxCount) + ", got " +
         quoted(line_));
  }

  return count;
}

DumpCell ParticleFileReader::dump_box(ParticleFrame& frame) {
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
  std::array<double, 3> tilt{0, 0, 0};  // xy xz yz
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
  return dump_cell(frame.box);
}

DumpColumns ParticleFileReader::dump_columns() {
  DumpColumns d;
  // ITEM: ATOMS <columns>
  need_line("expected 'ITEM: ATOMS'");
  if (!is_item(tok_, {"ATOMS"})) fail("expected 'ITEM: ATOMS', got " + quoted(line_));
  d.atoms_line = line_number_;
  std::vector<std::string> names;
  for (size_t k = 2; k < tok_.size(); ++k) names.emplace_back(tok_[k]);
  d.old_style = names.empty();  // old `dump atom`: id type xs ys zs [ix iy iz]
  if (d.old_style) names = {"id", "type", "xs", "ys", "zs"};
  const std::string missing = assign_dump_columns(std::move(names), scalar_column_, d);
  // A missing position column is shown with the line that lacks it.
  if (!missing.empty())
    fail(missing + (starts_with(missing, "expected position") ? ", got " + quoted(line_) : ""));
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
  int last_element = -1;  // an element column's names are types as XYZ's are (xyz_type)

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
      fail("expected " + expected_cols + ", got " + std::to_string(tok_.size()) + cut_note());
    }
    double p[3] = {0, 0, 0};
    int64_t type = 1, id = -1;
    double r = 0;
    dump_atom(d, p, type, r, id, last_element);
    if (id >= 0) frame.id.push_back(id);
    if (scalar_at >= 0) {
      double v;
      if (!parse_double(tok_[scalar_at], v))
        fail("expected a number for " + names[scalar_at] + " (color_by), got " +
             quoted(tok_[scalar_at]));
      frame.scalar.push_back(v);
    }
    if (d.scaled) unscale(cell, p);
    frame.position.insert(frame.position.end(), p, p + 3);
    frame.type.push_back(int32_t(type));
    if (d.has_radius) frame.radius.push_back(r);
  }
  if (last_element >= 0) frame.type_names = xyz_elements_;  // the names so far, in type order
}

// The values of one atom line (tok_) that make the atom: position, type, radius.
void ParticleFileReader::dump_atom(const DumpColumns& d, double p[3], int64_t& type, double& r,
                                   int64_t& id, int& last_element) {
  for (size_t c = 0; c < d.role.size(); ++c) {
    switch (d.role[c]) {
      case Column::ignore:
        break;
      case Column::id:
        if (!parse_int(tok_[c], id) || id < 0)
          fail("expected an integer atom id, 0 or more, got " + quoted(tok_[c]));
        break;
      case Column::type:
        if (!parse_int(tok_[c], type) || type < 1 || type > kMaxCount) {
          fail("expected an atom type (an integer >= 1), got " + quoted(tok_[c]));
        }
        break;
      case Column::element:
        type = xyz_type(tok_[c], last_element);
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
