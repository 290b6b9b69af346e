// Readers for LAMMPS text dumps and (extended) XYZ files; see particle_file.h.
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

namespace osao {
namespace {

constexpr int64_t kMaxCount = std::numeric_limits<int32_t>::max();
// The longest line read: far above a dump's or an XYZ file's (an extended XYZ header included).
constexpr size_t kMaxLineBytes = size_t(16) << 20;
// Vectors are reserved up to this many particles from the count line; beyond it they grow as
// lines arrive, so a corrupt count cannot make us allocate gigabytes before the file runs out.
constexpr size_t kMaxReserve = size_t{1} << 22;

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

std::string_view trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && is_space(s[b])) ++b;
  while (e > b && is_space(s[e - 1])) --e;
  return s.substr(b, e - b);
}

// Splits `s` on blanks into `out` (cleared first; capacity is kept, so no allocation per line).
void split(std::string_view s, std::vector<std::string_view>& out) {
  out.clear();
  size_t i = 0, n = s.size();
  while (true) {
    while (i < n && is_space(s[i])) ++i;
    if (i >= n) break;
    size_t b = i;
    while (i < n && !is_space(s[i])) ++i;
    out.push_back(s.substr(b, i - b));
  }
}

// The offending text for a message, cut to about 40 characters.
// The file's text as a message quotes it: at most 40 bytes, control characters as \xNN (a file
// must not set the terminal's title or clear its screen through osao's messages).
std::string quoted(std::string_view s) {
  s = trim(s);
  std::string q = "'";
  for (const char c : s.substr(0, 40)) {
    const unsigned char byte = static_cast<unsigned char>(c);
    if (byte < 32 || byte == 127) {
      static const char hex[] = "0123456789abcdef";
      q += "\\x", q += hex[byte >> 4], q += hex[byte & 15];
    } else {
      q += c;
    }
  }
  if (s.size() > 40) q += "...";
  q += "'";
  return q;
}

bool parse_int(std::string_view s, int64_t& v) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// Any finite number, inf or nan (a later stage filters non-finite positions).
bool parse_double(std::string_view s, double& v) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  if (s.empty() || s[0] == '+') return false;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v, std::chars_format::general);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool is_integer_line(std::string_view line) {
  int64_t v;
  return parse_int(trim(line), v);
}

// "ITEM: NUMBER OF ATOMS" and the like, whatever the spacing.
bool is_item(const std::vector<std::string_view>& tok, std::initializer_list<std::string_view> w) {
  if (tok.size() < w.size() + 1 || tok[0] != "ITEM:") return false;
  size_t i = 1;
  for (std::string_view x : w) {
    if (tok[i++] != x) return false;
  }
  return true;
}

bool starts_with(std::string_view s, std::string_view p) {
  return s.size() >= p.size() && s.substr(0, p.size()) == p;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = char(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = char(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

std::string join(const std::vector<std::string>& v, size_t max_chars = 60) {
  std::string s;
  for (const auto& x : v) {
    if (!s.empty()) s += ' ';
    s += x;
  }
  if (s.size() > max_chars) s = s.substr(0, max_chars) + "...";
  return s;
}

enum class Column { ignore, id, type, px, py, pz, radius, diameter };

void bounds_of_positions(ParticleFrame& f) {
  Box b;
  bool any = false;
  const size_t n = f.count();
  for (size_t i = 0; i < n; ++i) {
    const double* p = &f.position[3 * i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
    for (int a = 0; a < 3; ++a) {
      if (!any || p[a] < b.lo[a]) b.lo[a] = p[a];
      if (!any || p[a] > b.hi[a]) b.hi[a] = p[a];
    }
    any = true;
  }
  f.box = b;
}

void clear_frame(ParticleFrame& f) {
  f.step = 0;
  f.position.clear();
  f.type.clear();
  f.radius.clear();
  f.scalar.clear();
  f.box = Box{};
  f.has_box = false;
}

}  // namespace

ParticleView particle_view(const ParticleFrame& frame) {
  ParticleView view;
  view.count = frame.count();
  view.real = Real::f64;
  view.position_stride = 3 * sizeof(double);
  if (view.count == 0) return view;
  view.x = frame.position.data();
  view.y = frame.position.data() + 1;
  view.z = frame.position.data() + 2;
  view.type = frame.type.data();
  if (!frame.radius.empty()) view.radius = frame.radius.data(), view.radius_stride = sizeof(double);
  if (!frame.scalar.empty()) view.scalar = frame.scalar.data(), view.scalar_stride = sizeof(double);
  return view;
}

ParticleFormat detect_particle_format(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError(path + ": cannot open file: " + std::strerror(errno));
  std::string line;
  int64_t number = 0;
  // Reads at most 4 KiB of a line, so a binary file without newlines is not slurped whole.
  auto get_line = [&]() {
    line.clear();
    int c;
    bool got = false;
    while ((c = in.get()) != EOF) {
      got = true;
      if (c == '\n') break;
      if (line.size() < 4096) line.push_back(char(c));
    }
    if (got) ++number;
    return got;
  };
  while (get_line()) {
    std::string_view s = line;
    if (number == 1 && starts_with(s, "\xEF\xBB\xBF")) s.remove_prefix(3);
    s = trim(s);
    if (s.empty()) continue;
    std::vector<std::string_view> tok;
    split(s, tok);
    if (is_item(tok, {"TIMESTEP"}) || is_item(tok, {"UNITS"}) || is_item(tok, {"TIME"})) {
      return ParticleFormat::lammps_dump;
    }
    if (is_integer_line(s)) return ParticleFormat::xyz;
    throw ParseError(path + ":" + std::to_string(number) +
                     ": expected 'ITEM: TIMESTEP' (LAMMPS dump) or an atom count (XYZ), got " +
                     quoted(s));
  }
  throw ParseError(path + ":" + std::to_string(std::max<int64_t>(number, 1)) +
                   ": no frames (the file is empty)");
}

ParticleFileReader::ParticleFileReader(const std::string& path, const std::string& scalar_column)
    : path_(path), scalar_column_(scalar_column) {
  format_ = detect_particle_format(path);
  if (format_ == ParticleFormat::xyz && !scalar_column_.empty())
    throw ParseError(path + ": `color_by " + scalar_column_ +
                     "` reads a column of a LAMMPS dump; XYZ files have none to colour by");
  in_.open(path, std::ios::binary);
  if (!in_) throw ParseError(path + ": cannot open file: " + std::strerror(errno));
}

bool ParticleFileReader::read_line(std::string& line) {
  // At most kMaxLineBytes: a file with no line breaks (or a huge one) must not take the
  // machine's memory before it is refused.
  constexpr std::streamsize kChunk = 1 << 16;
  line_buffer_.resize(size_t(kChunk));
  line.clear();
  for (;;) {
    in_.getline(line_buffer_.data(), kChunk);
    const std::streamsize n = in_.gcount();
    if (in_.fail() && !in_.eof() && n == kChunk - 1) {  // the chunk filled: the line goes on
      line.append(line_buffer_.data(), size_t(n));
      if (line.size() > kMaxLineBytes)
        throw ParseError(path_ + ":" + std::to_string(line_number_ + 1) + ": a line longer than " +
                         std::to_string(kMaxLineBytes >> 20) +
                         " MiB; is this a LAMMPS dump or an XYZ file?");
      in_.clear();
      continue;
    }
    if (n == 0 && in_.eof() && line.empty()) return false;
    // The newline was taken (and counted) unless the file ended first.
    line.append(line_buffer_.data(), size_t(n) - (in_.eof() ? 0 : 1));
    break;
  }
  ++line_number_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line_number_ == 1 && starts_with(line, "\xEF\xBB\xBF")) line.erase(0, 3);
  return true;
}

void ParticleFileReader::fail(const std::string& what) const {
  throw ParseError(path_ + ":" + std::to_string(line_number_) + ": " + what);
}

bool ParticleFileReader::next(ParticleFrame& frame) {
  bool got = format_ == ParticleFormat::lammps_dump ? next_dump(frame) : next_xyz(frame);
  if (!got && frame_index_ == 0) fail("no frames in the file");
  if (got) ++frame_index_;
  return got;
}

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

}  // namespace

// Extended XYZ's comment line: Lattice="ax ay az bx by bz cx cy cz" pbc="T T T".
ParticleFileReader::XyzCell ParticleFileReader::xyz_comment(const std::string& line) {
  XyzCell cell;
  std::vector<std::string_view> tok;
  for_each_key_value(line, [&](std::string_view key, std::string_view value) {
    if (iequals(key, "lattice")) {
      split(value, tok);
      if (tok.size() != 9) fail("expected 9 numbers in Lattice=\"...\", got " + quoted(value));
      for (int k = 0; k < 9; ++k) {
        if (!parse_double(tok[k], cell.lattice[k]) || !std::isfinite(cell.lattice[k])) {
          fail("expected 9 numbers in Lattice=\"...\", got " + quoted(tok[k]));
        }
      }
      cell.has_lattice = true;
    } else if (iequals(key, "pbc")) {
      split(value, tok);
      if (tok.size() != 3) fail("expected 3 flags in pbc=\"T T T\", got " + quoted(value));
      for (int k = 0; k < 3; ++k) {
        if (!parse_bool(tok[k], cell.pbc[k])) {
          fail("expected T or F in pbc=\"...\", got " + quoted(tok[k]));
        }
      }
      cell.has_pbc = true;
    }
  });

  return cell;
}

// The type of an atom line's first word: an integer type, or an element name numbered in the
// order of first appearance.
int64_t ParticleFileReader::xyz_type(std::string_view name, int& last_element) {
  int64_t type;
  const bool numeric =
      (name[0] >= '0' && name[0] <= '9') ||
      ((name[0] == '-' || name[0] == '+') && name.size() > 1 && name[1] >= '0' && name[1] <= '9');
  if (numeric) {
    if (!parse_int(name, type) || type < 1 || type > kMaxCount) {
      fail("expected an element name or an atom type (an integer >= 1), got " + quoted(name));
    }
  } else {
    int e = -1;
    if (last_element >= 0 && xyz_elements_[last_element] == name) {
      e = last_element;
    } else if (auto known = xyz_element_index_.find(std::string(name));
               known != xyz_element_index_.end()) {
      e = known->second;  // a lookup, not a scan: labels C1 ... CN are N names
    } else {
      if (xyz_elements_.size() >= size_t(kMaxCount)) fail("too many element names");
      xyz_elements_.emplace_back(name);
      e = int(xyz_elements_.size() - 1);
      xyz_element_index_.emplace(xyz_elements_.back(), e);
    }
    last_element = e;
    type = e + 1;
  }
  return type;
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
    fail(what + ", got " + quoted(line));
  }
  if (count < 0 || count > kMaxCount) {
    fail("expected an atom count between 0 and 2147483647, got " + quoted(line));
  }
  const int64_t count_line = line_number_;
  const size_t n = size_t(count);

  if (!read_line(line)) {
    fail("expected a comment line after the atom count at line " + std::to_string(count_line) +
         ", file ends at line " + std::to_string(line_number_));
  }
  const XyzCell cell = xyz_comment(line);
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
    if (tok.size() < 4) {
      if (tok.size() == 1 && is_integer_line(tok[0])) {
        fail("expected " + std::to_string(n) + " atom lines after line " +
             std::to_string(count_line + 1) + " (atom count at line " + std::to_string(count_line) +
             "), got " + quoted(line) + " after " + std::to_string(i));
      }
      fail("expected at least 4 columns (name x y z), got " + std::to_string(tok.size()));
    }
    const int64_t type = xyz_type(tok[0], last_element);
    double p[3];
    for (int a = 0; a < 3; ++a) {
      if (!parse_double(tok[1 + a], p[a])) {
        fail(std::string("expected a number for ") + "xyz"[a] + ", got " + quoted(tok[1 + a]));
      }
    }
    frame.position.insert(frame.position.end(), p, p + 3);
    frame.type.push_back(int32_t(type));
  }

  if (cell.has_lattice) {
    const auto& l = cell.lattice;  // a b c, each x y z
    // A lattice in LAMMPS's restricted form (a along x, b in the xy plane) is a triclinic cell
    // with tilts; any other is drawn as its bounding box.
    const bool restricted = l[1] == 0 && l[2] == 0 && l[5] == 0 && l[0] > 0 && l[4] > 0 && l[8] > 0;
    frame.box = restricted ? Box::cell({0, 0, 0}, {l[0], l[4], l[8]}, {l[3], l[6], l[7]})
                           : lattice_bounds(cell.lattice);
    if (cell.has_pbc) frame.box.periodic = cell.pbc;
    frame.has_box = true;
  } else {
    bounds_of_positions(frame);
  }
  return true;
}

}  // namespace osao
