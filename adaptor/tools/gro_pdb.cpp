// GROMACS .gro and PDB files: fixed columns of text, one frame per block (.gro) or MODEL (PDB).
// Written from the formats' descriptions. See gro_pdb.h.
#define OSAO_SCAN_WORDS_ONLY
#include "tools/gro_pdb.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <unordered_set>

#include "text_scan.h"

namespace osao {

using namespace scan;

namespace {

constexpr double kAngstromPerNm = 10;

// Element symbols as types: 1, 2, ... in the order the file first names them, kept across frames.
class ElementTypes {
 public:
  int32_t type(const std::string& symbol) {
    auto known = index_.find(symbol);
    if (known != index_.end()) return known->second;
    names_.push_back(symbol);
    return index_[symbol] = int32_t(names_.size());
  }
  const std::vector<std::string>& names() const { return names_; }

 private:
  std::vector<std::string> names_;
  std::unordered_map<std::string, int32_t> index_;
};

// Lines of a text file, bounded in length, numbered for messages.
class TextLines {
 public:
  TextLines(std::istream& in, const std::string& path) : in_(in), path_(path) {}
  bool next(std::string& line) {
    if (unread_) {
      unread_ = false;
      line.swap(held_);
      ++number_;
      return true;
    }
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
    throw ConfFileError(path_ + ":" + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void fail(const std::string& what) const { fail(number_, what); }
  // `line`, the last one read, is read again by the next call of next().
  void unread(std::string& line) {
    held_.swap(line);
    unread_ = true;
    --number_;
  }

 private:
  std::istream& in_;
  std::string path_;
  int64_t number_ = 0;
  std::string held_;
  bool unread_ = false;
};

// Columns [begin, begin + width) of a line, trimmed ("" past its end).
std::string_view columns(std::string_view line, size_t begin, size_t width) {
  if (begin >= line.size()) return {};
  return trim(line.substr(begin, width));
}

class GroReader : public ConfReader {
 public:
  GroReader(std::istream& in, const std::string& path) : lines_(in, path) {}

  // A frame: title, atom count, one line per atom, the box line.
  bool next(ConfFrame& frame) override {
    if (!lines_.next(line_)) return false;
    const bool blank_title = trim(line_).empty();
    frame = ConfFrame();
    frame.step = title(line_, frame);
    bool more = lines_.next(line_);
    // Blank lines at the end (an editor's, a concatenation's): a blank title followed by more
    // blank lines is read on to the count, or to the end of the file.
    while (more && blank_title && trim(line_).empty()) more = lines_.next(line_);
    if (!more) {
      if (blank_title) return false;  // blank lines at the end
      lines_.fail("expected the atom count after the title, file ends");
    }
    int64_t count = -1;
    if (!parse_int(trim(line_), count) || count < 0 || count > kMaxCount)
      lines_.fail("expected an atom count (0 to " + std::to_string(kMaxCount) + "), got " +
                  quoted(line_));
    const size_t n = size_t(count);
    frame.x.reserve(3 * std::min(n, kMaxReserve));
    frame.type.reserve(std::min(n, kMaxReserve));
    for (size_t i = 0; i < n; ++i) atom(frame, n);
    box(frame);
    frame.type_names = types_.names();
    return true;
  }

 private:
  // GROMACS's titles end in "t= 100.00000 step= 50000" (trjconv, gmx writes them): the frame's
  // time in ps, and its step. Returns the step: the title's where it is above the last frame's,
  // else the one after it (the first frame 0), so that no frame takes an earlier one's place (a
  // step drawn again replaces its picture) where a converter wrote step= 0 on every frame.
  int64_t title(std::string_view s, ConfFrame& frame) {
    const auto after = [&](std::string_view key) -> std::string_view {
      for (size_t at = s.find(key); at != s.npos; at = s.find(key, at + 1))
        if (at == 0 || s[at - 1] == ' ' || s[at - 1] == '\t') {
          std::string_view rest = trim(s.substr(at + key.size()));
          return rest.substr(0, std::min(rest.find_first_of(" \t"), rest.size()));
        }
      return {};
    };
    double t;
    if (parse_double(after("t="), t) && std::isfinite(t)) frame.time = t;
    int64_t step;
    if (!parse_int(after("step="), step) || step <= last_step_) step = last_step_ + 1;
    return last_step_ = step;
  }

  // resnr(5) resname(5) atom name(5) atom nr(5), then x y z in fields as wide as the distance
  // between their decimal points (%8.3f as GROMACS writes them), nm.
  void atom(ConfFrame& frame, size_t n) {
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
    for (size_t a = 0; a < 3; ++a) {
      double x;
      const std::string_view field = columns(s, 20 + a * width, width);
      if (!parse_double(field, x))
        lines_.fail(std::string("expected a number for ") + "xyz"[a] + " in columns " +
                    std::to_string(21 + a * width) + "-" + std::to_string(20 + (a + 1) * width) +
                    ", got " + quoted(field));
      frame.x.push_back(x * kAngstromPerNm);
    }
    frame.type.push_back(types_.type(element_of_atom(columns(s, 10, 5), columns(s, 5, 5))));
  }

  // v1(x) v2(y) v3(z), or all nine: v1(x) v2(y) v3(z) v1(y) v1(z) v2(x) v2(z) v3(x) v3(y).
  void box(ConfFrame& frame) {
    if (!lines_.next(line_)) lines_.fail("expected the box line after the atoms, file ends");
    std::vector<std::string_view> tok;
    split(line_, tok);
    double b[9] = {0};
    if (tok.size() != 3 && tok.size() != 9)
      lines_.fail("expected a box line of 3 or 9 numbers, got " + quoted(line_));
    for (size_t k = 0; k < tok.size(); ++k)
      if (!parse_double(tok[k], b[k]) || !std::isfinite(b[k]))
        lines_.fail("expected a number in the box line, got " + quoted(tok[k]));
    const double v[9] = {b[0], b[3], b[4], b[5], b[1], b[6], b[7], b[8], b[2]};
    for (int k = 0; k < 9; ++k) frame.cell[k] = v[k] * kAngstromPerNm;
    // A zero box is GROMACS's "no box" (the atoms' bounds frame the picture).
    if (b[0] == 0 && b[1] == 0 && b[2] == 0) return;
    if (!(b[0] > 0 && b[1] > 0 && b[2] > 0) || b[3] != 0 || b[4] != 0 || b[6] != 0)
      lines_.fail("expected a box with a along x and b in the xy plane, got " + quoted(line_));
    frame.has_box = true;
  }

  TextLines lines_;
  std::string line_;
  ElementTypes types_;
  int64_t last_step_ = -1;
};

class PdbReader : public ConfReader {
 public:
  PdbReader(std::istream& in, const std::string& path) : lines_(in, path) {}

  // Records up to ENDMDL or END (or the end of the file) are one frame; MODEL gives its step.
  bool next(ConfFrame& frame) override {
    frame = ConfFrame();
    frame.step = frame_index_;
    serial_.clear();
    conformers_.clear();
    bonded_.clear();
    left_out_ = 0;
    bool any = false, conect = false;
    while (lines_.next(line_)) {
      const std::string_view s = line_, record = columns(s, 0, 6);
      if (record == "ATOM" || record == "HETATM") {
        atom(frame, s);
        any = true;
      } else if (record == "CONECT" && any) {
        bonds(frame, s);
        conect = true;
      } else if (record == "CRYST1") {
        cryst1(s);
      } else if (record == "MODEL") {
        int64_t model;
        if (parse_int(columns(s, 6, 20), model)) frame.step = model;
      } else if (record == "ENDMDL" && any) {
        // CONECT records after the model's end (as MDAnalysis writes them) are its.
        while (lines_.next(line_)) {
          if (columns(line_, 0, 6) != "CONECT") {
            lines_.unread(line_);
            break;
          }
          bonds(frame, line_);
          conect = true;
        }
        break;
      } else if (record == "END" && any) {
        break;
      }
    }
    if (!any) return false;
    ++frame_index_;
    frame.has_box = has_cell_;
    frame.cell = cell_;
    frame.type_names = types_.names();
    // A model without CONECT records of its own has the bonds of the last one that had them,
    // where its atoms are as many (programs that write models write the records once).
    if (conect && bonds_.empty() && frame_index_ > 1 && !late_said_)
      frame.notes.push_back("the CONECT records come after model " + std::to_string(frame.step) +
                            ": the models before it are drawn without bonds (the file is read "
                            "once, front to back) (said once)");
    if (conect) {
      late_said_ = true;
      bonds_ = frame.bonds;
      atoms_with_bonds_ = frame.count();
    } else if (!bonds_.empty() && frame.count() == atoms_with_bonds_) {
      frame.bonds = bonds_;
    }
    notes(frame);
    return true;
  }

 private:
  // x y z in columns 31-54 (Angstrom), the element in 77-78 (else from the atom name, 13-16).
  // Of an atom's alternate locations (column 17: A, B, ...) the first is kept, as viewers draw
  // them; both were drawn, one inside the other.
  void atom(ConfFrame& frame, std::string_view s) {
    const std::string serial(columns(s, 6, 5));
    if (s.size() > 16 && s[16] != ' ') {
      // The atom: its name (13-16), residue, chain, number and insertion code (18-27).
      std::string key(columns(s, 12, 4));
      key += '|';
      key += columns(s, 17, 10);
      if (!conformers_.insert(std::move(key)).second) {
        ++left_out_;
        serial_[serial] = kLeftOut;
        return;
      }
    }
    if (frame.count() >= size_t(kMaxCount))
      lines_.fail("more than " + std::to_string(kMaxCount) + " atoms in a model");
    for (int a = 0; a < 3; ++a) {
      double x;
      const std::string_view field = columns(s, 30 + 8 * a, 8);
      if (!parse_double(field, x))
        lines_.fail(std::string("expected a number for ") + "xyz"[a] + " in columns " +
                    std::to_string(31 + 8 * a) + "-" + std::to_string(38 + 8 * a) + ", got " +
                    quoted(field));
      frame.x.push_back(x);
    }
    // The serial as written (decimal; hexadecimal or hybrid-36 past 99999, as VMD, OpenMM and
    // others write them): CONECT records name atoms the same way. One that comes twice (`*****`,
    // numbers that wrap round at 100000) names no atom.
    const auto [at, added] = serial_.emplace(serial, int32_t(frame.count()));
    if (!added) at->second = kTwice;
    std::string element(columns(s, 76, 2));  // "C", "CL"; some programs write "Cl" or "cl"
    if (!element.empty()) element[0] = char(std::toupper(static_cast<unsigned char>(element[0])));
    if (element.size() == 2)
      element[1] = char(std::tolower(static_cast<unsigned char>(element[1])));
    if (element.empty() || !std::isalpha(static_cast<unsigned char>(element[0])))
      element = hetero_element(s);
    if (element.empty()) element = element_of_atom(columns(s, 12, 4), columns(s, 17, 3));
    frame.type.push_back(types_.type(element));
  }

  // CONECT: an atom's serial (columns 7-11), then up to four atoms bonded to it (12-16, 17-21,
  // 22-26, 27-31; the hydrogen-bond and salt-bridge columns after them are no bonds). Each bond
  // once, however often it is written (from both ends, a double bond twice).
  void bonds(ConfFrame& frame, std::string_view s) {
    const int32_t a = atom_of(columns(s, 6, 5));
    for (size_t k = 0; k < 4; ++k) {
      const std::string_view field = columns(s, 11 + 5 * k, 5);
      if (field.empty()) continue;
      const int32_t b = atom_of(field);
      if (a == kLeftOut || b == kLeftOut) continue;  // a bond of a conformer left out
      if (a < 0 || b < 0) {
        ++(a == kTwice || b == kTwice ? ambiguous_ : no_atom_);
        continue;
      }
      if (a == b) continue;
      const uint64_t key = uint64_t(std::min(a, b)) << 32 | uint32_t(std::max(a, b));
      if (!bonded_.insert(key).second) continue;
      frame.bonds.push_back(std::min(a, b));
      frame.bonds.push_back(std::max(a, b));
    }
  }

  int32_t atom_of(std::string_view serial) const {
    const auto at = serial_.find(std::string(serial));
    return at == serial_.end() ? kNone : at->second;
  }

  // What was left out, each said once.
  void notes(ConfFrame& frame) {
    const auto say = [&](int64_t n, bool& said, const std::string& what) {
      if (n == 0 || said) return;
      frame.notes.push_back(std::to_string(n) + " " + what + " (said once)");
      said = true;
    };
    say(left_out_, left_out_said_,
        std::string(left_out_ == 1 ? "atom record is an alternate location"
                                   : "atom records are alternate locations") +
            " (column 17) of an atom given before: each atom is drawn at its first location, "
            "the others are left out");
    say(no_atom_, no_atom_said_,
        std::string(no_atom_ == 1 ? "CONECT bond names" : "CONECT bonds name") +
            " an atom serial that no ATOM or HETATM record of the model has: left out");
    say(ambiguous_, ambiguous_said_,
        std::string(ambiguous_ == 1 ? "CONECT bond names" : "CONECT bonds name") +
            " an atom serial that more than one atom record of the model has (serials past "
            "99999 written as ***** or wrapped round): left out");
    no_atom_ = ambiguous_ = 0;
  }

  // A hetero atom's two-letter element by the PDB's rule, or "": the atom name (columns 13-16)
  // holds the element right-justified in 13-14, so a HETATM name that begins in column 13 with
  // two letters, no letter after them, is a two-letter element (heme's "FE  ", "ZN  ", "CL  "),
  // where " CA " is a carbon. One beginning with H is a hydrogen's unless the two letters are
  // all of it (HG1, HD11). Only HETATM: in standard residues (ATOM) the elements are one letter,
  // and some programs write those names from column 13 too.
  static std::string hetero_element(std::string_view s) {
    const auto letter = [&](size_t k) {
      return k < s.size() && std::isalpha(static_cast<unsigned char>(s[k]));
    };
    if (s.substr(0, 6) != "HETATM" || !letter(12) || !letter(13) || letter(14) || letter(15))
      return "";
    const char first = char(std::toupper(static_cast<unsigned char>(s[12])));
    if (first == 'H' && trim(s.substr(14, 2)).size() > 0) return "";
    return {first, char(std::tolower(static_cast<unsigned char>(s[13])))};
  }

  // a b c (Angstrom) alpha beta gamma (degrees); 1 1 1 is the PDB's "no cell".
  void cryst1(std::string_view s) {
    double abc[3], angles[3];
    for (int k = 0; k < 3; ++k) {
      if (!parse_double(columns(s, 6 + 9 * k, 9), abc[k]) ||
          !parse_double(columns(s, 33 + 7 * k, 7), angles[k]))
        lines_.fail("expected CRYST1 a b c alpha beta gamma, got " + quoted(s));
    }
    has_cell_ = !(abc[0] == 1 && abc[1] == 1 && abc[2] == 1);
    if (has_cell_ && !cell_vectors(abc, angles, cell_))
      lines_.fail("CRYST1 makes no cell: " + quoted(s));
  }

  static constexpr int32_t kNone = -1, kTwice = -2, kLeftOut = -3;  // atom_of's no atom

  TextLines lines_;
  std::string line_;
  ElementTypes types_;
  std::array<double, 9> cell_{};
  bool has_cell_ = false;
  int64_t frame_index_ = 0;
  std::unordered_map<std::string, int32_t> serial_;  // the model's serials: the atom, or kTwice
  std::unordered_set<std::string> conformers_;       // the model's atoms with an alternate location
  std::unordered_set<uint64_t> bonded_;              // the model's CONECT bonds so far
  std::vector<int32_t> bonds_;                       // the last CONECT bonds, for later models
  size_t atoms_with_bonds_ = 0;                      // the atoms of the model they are of
  int64_t left_out_ = 0, no_atom_ = 0, ambiguous_ = 0;
  bool left_out_said_ = false, no_atom_said_ = false, ambiguous_said_ = false, late_said_ = false;
};

}  // namespace

std::unique_ptr<ConfReader> gro_reader(std::istream& in, const std::string& path) {
  return std::make_unique<GroReader>(in, path);
}

std::unique_ptr<ConfReader> pdb_reader(std::istream& in, const std::string& path) {
  return std::make_unique<PdbReader>(in, path);
}

namespace {

// Names force fields give ions (CHARMM's SOD, POT, CLA, CAL; AMBER's and GROMACS's NA, K, CL, CA,
// MG, ZN, ...), by their letters in capitals (AMBER's "Na+", "Cl-", CHARMM's residue ZN2 read
// as NA, CL, ZN), and the ion's element.
struct IonName {
  const char* name;
  const char* element;
};
constexpr IonName kIonNames[] = {
    {"SOD", "Na"}, {"NA", "Na"},  {"POT", "K"}, {"K", "K"},    {"CLA", "Cl"}, {"CL", "Cl"},
    {"CAL", "Ca"}, {"CA", "Ca"},  {"MG", "Mg"}, {"ZN", "Zn"},  {"FE", "Fe"},  {"LIT", "Li"},
    {"LI", "Li"},  {"CES", "Cs"}, {"CS", "Cs"}, {"RUB", "Rb"}, {"RB", "Rb"},  {"BAR", "Ba"},
    {"BA", "Ba"},  {"CD", "Cd"},  {"MN", "Mn"}, {"CU", "Cu"},  {"NI", "Ni"},  {"CO", "Co"},
    {"SR", "Sr"},  {"BR", "Br"},  {"IOD", "I"}, {"I", "I"},    {"F", "F"},    {"HG", "Hg"},
    {"AG", "Ag"},  {"AL", "Al"}};

// Residues that hold an ion under another name than the ion's own ("ION", as some builders name
// every ion's residue), and cofactors whose metal atom is named by its element: heme's FE,
// chlorophyll's MG (their other atoms, heme's NA, NB, ... nitrogens, are not ions).
struct MetalResidue {
  const char* residue;
  const char* atom;  // the one atom name that is the metal; "" for any ion name
};
constexpr MetalResidue kMetalResidues[] = {
    {"ION", ""},   {"IONS", ""},  {"HEM", "FE"}, {"HEME", "FE"}, {"HEC", "FE"}, {"HEA", "FE"},
    {"HEB", "FE"}, {"HEO", "FE"}, {"CLA", "MG"}, {"CHL", "MG"},  {"BCL", "MG"}};

std::string capital_letters(std::string_view s) {
  std::string letters;
  for (char c : s)
    if (std::isalpha(static_cast<unsigned char>(c)))
      letters += char(std::toupper(static_cast<unsigned char>(c)));
  return letters;
}

const char* ion_element(std::string_view letters) {
  for (const IonName& ion : kIonNames)
    if (letters == ion.name) return ion.element;
  return nullptr;
}

}  // namespace

std::string element_of_atom(std::string_view atom_name, std::string_view residue_name) {
  const std::string letters = capital_letters(atom_name), residue = capital_letters(residue_name);
  if (letters.empty()) return std::string(trim(atom_name));
  // An ion: its name is its residue's (SOD in SOD, Na+ in Na+), or both are names of one ion
  // (CA in CAL), or its residue holds ions or the metal (FE in HEM). A protein's CA (carbon
  // alpha), SER's HG (a hydrogen), heme's NA (a nitrogen) are none of these.
  if (const char* ion = ion_element(letters)) {
    const char* of_residue = ion_element(residue);
    if (residue == letters || (of_residue && std::strcmp(of_residue, ion) == 0)) return ion;
    for (const MetalResidue& r : kMetalResidues)
      if (residue == r.residue && (!*r.atom || letters == r.atom)) return ion;
  }
  const auto upper = [](char c) { return char(std::toupper(static_cast<unsigned char>(c))); };
  if (letters.size() == 2 && iequals(trim(atom_name), trim(residue_name)))
    return {upper(letters[0]), char(std::tolower(static_cast<unsigned char>(letters[1])))};
  return std::string(1, upper(letters[0]));
}

bool cell_vectors(const double abc[3], const double angles[3], std::array<double, 9>& v) {
  constexpr double kRadian = M_PI / 180;
  const double ca = std::cos(angles[0] * kRadian), cb = std::cos(angles[1] * kRadian),
               cg = std::cos(angles[2] * kRadian), sg = std::sin(angles[2] * kRadian);
  if (!(abc[0] > 0 && abc[1] > 0 && abc[2] > 0 && sg > 0)) return false;
  v = {abc[0], 0, 0, abc[1] * cg, abc[1] * sg, 0, abc[2] * cb, abc[2] * (ca - cb * cg) / sg, 0};
  const double zz = abc[2] * abc[2] - v[6] * v[6] - v[7] * v[7];
  if (!(zz > 0) || !std::isfinite(zz)) return false;
  v[8] = std::sqrt(zz);
  // A right angle's cosine is not quite 0 in floating point: no tilt from it.
  for (int k : {3, 6, 7})
    if (std::abs(v[k]) < 1e-9 * (abc[0] + abc[1] + abc[2])) v[k] = 0;
  return true;
}

bool is_pdb_record(std::string_view word) {
  for (const char* r : {"HEADER", "TITLE", "COMPND", "REMARK", "CRYST1", "MODEL", "ATOM", "HETATM",
                        "AUTHOR", "EXPDTA", "SOURCE", "KEYWDS"})
    if (word == r) return true;
  return false;
}

namespace {

// .gro: a title, then the atom count alone on its line; PDB: a record name first.
enum class TopologyKind { data, gro, pdb };

TopologyKind topology_kind(const std::string& path) {
  std::ifstream in(path);
  TextLines lines(in, path);
  std::string first, second;
  if (!lines.next(first)) return TopologyKind::data;
  std::vector<std::string_view> tok;
  split(first, tok);
  if (!tok.empty() && is_pdb_record(tok[0])) return TopologyKind::pdb;
  return lines.next(second) && is_integer_line(second) ? TopologyKind::gro : TopologyKind::data;
}

}  // namespace

LammpsData read_topology_file(const std::string& path, std::vector<std::string>* type_names) {
  TopologyKind kind;
  ConfFrame f;
  try {
    kind = topology_kind(path);
    if (kind == TopologyKind::data) return read_lammps_data_file(path);
    std::ifstream in(path);
    if (!in) throw DataFileError(path + ": " + std::strerror(errno));
    auto reader = kind == TopologyKind::gro ? gro_reader(in, path) : pdb_reader(in, path);
    if (!reader->next(f)) throw DataFileError(path + ": no atoms in the file");
  } catch (const ConfFileError& e) {
    throw DataFileError(e.what());
  }
  LammpsData d;
  d.x = std::move(f.x);
  d.type = std::move(f.type);
  d.id.resize(d.type.size());
  for (size_t i = 0; i < d.id.size(); ++i) d.id[i] = int64_t(i + 1);
  d.atom_types = int(f.type_names.size());
  d.atom_style = kind == TopologyKind::gro ? "gro" : "pdb";
  d.has_box = f.has_box;
  const auto& c = f.cell;  // LAMMPS's restricted triclinic cell, from the origin
  d.hi = {c[0], c[4], c[8]};
  d.tilt = {c[3], c[6], c[7]};
  if (type_names) *type_names = f.type_names;
  return d;
}

}  // namespace osao
