// GROMACS .gro and PDB files: fixed columns of text, one frame per block (.gro) or MODEL (PDB);
// and what the molecular-dynamics readers share (md_files.h).
#include <cerrno>
#include <cmath>
#include <cstring>

#include "palette.h"
#include "text_scan.h"
#include "tools/md_files.h"

namespace osao {

using namespace scan;

int32_t ElementTypes::type(std::string_view symbol) {
  std::string key(symbol);
  auto known = index_.find(key);
  if (known != index_.end()) return known->second;
  if (names_.size() >= size_t(kMaxCount)) throw ParseError("too many element names");
  names_.push_back(key);
  return index_[key] = int32_t(names_.size());
}

std::string element_of_atom(std::string_view atom_name, std::string_view residue_name) {
  std::string letters;
  for (char c : atom_name)
    if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z')) letters += c;
  if (letters.empty()) return std::string(trim(atom_name));
  if (letters.size() == 2 && iequals(trim(atom_name), trim(residue_name))) {
    std::string ion{char(std::toupper(letters[0])), char(std::tolower(letters[1]))};
    if (element_style(ion)) return ion;
  }
  return std::string(1, char(std::toupper(letters[0])));
}

bool BinaryInput::read(size_t n, std::vector<unsigned char>& out) {
  // In steps of at most 64 MiB, so that the vector grows only as far as the file goes.
  constexpr size_t kStep = size_t(64) << 20;
  out.clear();
  while (out.size() < n) {
    const size_t have = out.size(), want = std::min(kStep, n - have);
    out.resize(have + want);
    in_.read(reinterpret_cast<char*>(out.data() + have), std::streamsize(want));
    const size_t got = size_t(in_.gcount());
    offset_ += int64_t(got);
    if (got < want) {
      out.resize(have + got);
      return false;
    }
  }
  return true;
}

bool BinaryInput::at_end() {
  return in_.peek() == std::char_traits<char>::eof();
}

float load_f32(const unsigned char* p, bool big_endian) {
  const uint32_t u = load_u32(p, big_endian);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

double load_f64(const unsigned char* p, bool big_endian) {
  const uint64_t hi = load_u32(p + (big_endian ? 0 : 4), big_endian),
                 lo = load_u32(p + (big_endian ? 4 : 0), big_endian);
  const uint64_t u = hi << 32 | lo;
  double d;
  std::memcpy(&d, &u, 8);
  return d;
}

bool box_from_vectors(const double v[9], Box& box) {
  // GROMACS keeps a along x and b in the xy plane: LAMMPS's tilts xy = bx, xz = cx, yz = cy.
  for (int k = 0; k < 9; ++k)
    if (!std::isfinite(v[k])) return false;
  if (!(v[0] > 0 && v[4] > 0 && v[8] > 0) || v[1] != 0 || v[2] != 0 || v[5] != 0) return false;
  box = Box::cell({0, 0, 0}, {v[0], v[4], v[8]}, {v[3], v[6], v[7]});
  box.periodic = {true, true, true};
  return true;
}

bool box_from_lengths_angles(const double abc[3], const double angles[3], Box& box) {
  constexpr double kRadian = M_PI / 180;
  const double ca = std::cos(angles[0] * kRadian), cb = std::cos(angles[1] * kRadian),
               cg = std::cos(angles[2] * kRadian), sg = std::sin(angles[2] * kRadian);
  double v[9] = {abc[0], 0, 0, abc[1] * cg, abc[1] * sg, 0, abc[2] * cb, 0, 0};
  if (!(sg > 0)) return false;
  v[7] = abc[2] * (ca - cb * cg) / sg;
  v[8] = std::sqrt(abc[2] * abc[2] - v[6] * v[6] - v[7] * v[7]);
  // Round-off tilts of a right-angled cell are no tilts.
  for (int k : {3, 6, 7})
    if (std::abs(v[k]) < 1e-9 * (abc[0] + abc[1] + abc[2])) v[k] = 0;
  return box_from_vectors(v, box);
}

namespace {

// Lines of a text file, bounded in length, numbered for messages.
class TextLines {
 public:
  TextLines(std::istream& in, const std::string& path) : in_(in), path_(path) {}
  bool next(std::string& line) {
    line.clear();
    std::streambuf* buf = in_.rdbuf();
    int c = buf->sbumpc();
    if (c == EOF) return false;
    for (; c != EOF && c != '\n'; c = buf->sbumpc()) {
      if (line.size() >= kMaxLineBytes) fail(number_ + 1, "a line longer than 16 MiB");
      line.push_back(char(c));
    }
    if (!line.empty() && line.back() == '\r') line.pop_back();
    ++number_;
    return true;
  }
  [[noreturn]] void fail(int64_t line, const std::string& what) const {
    throw ParseError(path_ + ":" + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void fail(const std::string& what) const { fail(number_, what); }
  int64_t number() const { return number_; }

 private:
  std::istream& in_;
  std::string path_;
  int64_t number_ = 0;
};

// Columns [begin, begin + width) of a line, trimmed ("" past its end).
std::string_view columns(std::string_view line, size_t begin, size_t width) {
  if (begin >= line.size()) return {};
  return trim(line.substr(begin, width));
}

class GroSource : public FrameSource {
 public:
  GroSource(std::istream& in, const std::string& path) : lines_(in, path) {}

  // A frame: title, atom count, one line per atom, the box line.
  bool next(ParticleFrame& frame) override {
    if (!lines_.next(line_)) return false;
    clear_frame(frame);
    frame.step = frame_index_++;
    int64_t count = -1;
    if (!lines_.next(line_)) lines_.fail("expected the atom count after the title, file ends");
    if (!parse_int(trim(line_), count) || count < 0 || count > kMaxCount)
      lines_.fail("expected an atom count (0 to 2147483647), got " + quoted(line_));
    const size_t n = size_t(count);
    frame.position.reserve(3 * std::min(n, kMaxReserve));
    frame.type.reserve(std::min(n, kMaxReserve));
    for (size_t i = 0; i < n; ++i) atom(frame, n);
    box(frame);
    frame.type_names = types_.names();
    return true;
  }

 private:
  // resnr(5) resname(5) atom name(5) atom nr(5), then x y z in fields as wide as the distance
  // between their decimal points (%8.3f as GROMACS writes them).
  void atom(ParticleFrame& frame, size_t n) {
    if (!lines_.next(line_))
      lines_.fail("expected " + std::to_string(n) + " atom lines, file ends after " +
                  std::to_string(frame.count()));
    const std::string_view s = line_;
    const size_t first = s.find('.', 20),
                 second = first == s.npos ? s.npos : s.find('.', first + 1);
    if (second == s.npos)
      lines_.fail("expected an atom line (residue, atom name, number, x y z in nm), got " +
                  quoted(s));
    const size_t width = second - first;
    for (int a = 0; a < 3; ++a) {
      double x;
      const std::string_view field = columns(s, 20 + a * width, width);
      if (!parse_double(field, x))
        lines_.fail(std::string("expected a number for ") + "xyz"[a] + " in columns " +
                    std::to_string(21 + a * width) + "-" + std::to_string(20 + (a + 1) * width) +
                    ", got " + quoted(field));
      frame.position.push_back(x * kAngstromPerNm);
    }
    frame.type.push_back(types_.type(element_of_atom(columns(s, 10, 5), columns(s, 5, 5))));
  }

  // v1(x) v2(y) v3(z), or all nine: v1(x) v2(y) v3(z) v1(y) v1(z) v2(x) v2(z) v3(x) v3(y).
  void box(ParticleFrame& frame) {
    if (!lines_.next(line_)) lines_.fail("expected the box line after the atoms, file ends");
    std::vector<std::string_view> tok;
    split(line_, tok);
    double b[9] = {0};
    if (tok.size() != 3 && tok.size() != 9)
      lines_.fail("expected a box line of 3 or 9 numbers, got " + quoted(line_));
    for (size_t k = 0; k < tok.size(); ++k)
      if (!parse_double(tok[k], b[k])) lines_.fail("expected a number in the box line");
    const double v[9] = {b[0], b[3], b[4], b[5], b[1], b[6], b[7], b[8], b[2]};
    double angstrom[9];
    for (int k = 0; k < 9; ++k) angstrom[k] = v[k] * kAngstromPerNm;
    // A zero box is GROMACS's "no box": the atoms' bounds frame the picture.
    frame.has_box = box_from_vectors(angstrom, frame.box);
    if (!frame.has_box && (b[0] != 0 || b[1] != 0 || b[2] != 0))
      lines_.fail("expected a box with a along x and b in the xy plane, got " + quoted(line_));
    if (!frame.has_box) bounds_of_positions(frame);
  }

  TextLines lines_;
  std::string line_;
  ElementTypes types_;
  int64_t frame_index_ = 0;
};

class PdbSource : public FrameSource {
 public:
  PdbSource(std::istream& in, const std::string& path) : lines_(in, path) {}

  // Records up to ENDMDL or END (or the end of the file) are one frame; MODEL gives its step.
  bool next(ParticleFrame& frame) override {
    clear_frame(frame);
    frame.step = frame_index_;
    bool any = false;
    while (lines_.next(line_)) {
      const std::string_view s = line_, record = columns(s, 0, 6);
      if (record == "ATOM" || record == "HETATM") {
        atom(frame, s);
        any = true;
      } else if (record == "CRYST1") {
        cryst1(s);
      } else if (record == "MODEL") {
        int64_t model;
        if (parse_int(columns(s, 6, 20), model)) frame.step = model;
      } else if ((record == "ENDMDL" || record == "END") && any) {
        break;
      }
    }
    if (!any) return false;
    ++frame_index_;
    frame.has_box = has_cell_;
    if (has_cell_) frame.box = cell_;
    if (!has_cell_) bounds_of_positions(frame);
    frame.type_names = types_.names();
    return true;
  }

 private:
  // x y z in columns 31-54 (Angstrom), the element in 77-78 (else from the atom name, 13-16).
  void atom(ParticleFrame& frame, std::string_view s) {
    if (frame.count() >= size_t(kMaxCount)) lines_.fail("more than 2147483647 atoms in a model");
    for (int a = 0; a < 3; ++a) {
      double x;
      const std::string_view field = columns(s, 30 + 8 * a, 8);
      if (!parse_double(field, x))
        lines_.fail(std::string("expected a number for ") + "xyz"[a] + " in columns " +
                    std::to_string(31 + 8 * a) + "-" + std::to_string(38 + 8 * a) + ", got " +
                    quoted(field));
      frame.position.push_back(x);
    }
    std::string element(columns(s, 76, 2));
    if (element.size() == 2) element[1] = char(std::tolower(element[1]));
    if (element.empty() || !std::isalpha(static_cast<unsigned char>(element[0])))
      element = element_of_atom(columns(s, 12, 4), columns(s, 17, 3));
    frame.type.push_back(types_.type(element));
  }

  // a b c (Angstrom) alpha beta gamma (degrees); 1 1 1 90 90 90 is the PDB's "no cell".
  void cryst1(std::string_view s) {
    double abc[3], angles[3];
    for (int k = 0; k < 3; ++k) {
      if (!parse_double(columns(s, 6 + 9 * k, 9), abc[k]) ||
          !parse_double(columns(s, 33 + 7 * k, 7), angles[k]))
        lines_.fail("expected CRYST1 a b c alpha beta gamma, got " + quoted(s));
    }
    if (abc[0] == 1 && abc[1] == 1 && abc[2] == 1) return;
    if (!box_from_lengths_angles(abc, angles, cell_))
      lines_.fail("CRYST1 makes no cell: " + quoted(s));
    has_cell_ = true;
  }

  TextLines lines_;
  std::string line_;
  ElementTypes types_;
  Box cell_;
  bool has_cell_ = false;
  int64_t frame_index_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> gro_source(std::istream& in, const std::string& path) {
  return std::make_unique<GroSource>(in, path);
}

std::unique_ptr<FrameSource> pdb_source(std::istream& in, const std::string& path) {
  return std::make_unique<PdbSource>(in, path);
}

}  // namespace osao
