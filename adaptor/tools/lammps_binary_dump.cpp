// LAMMPS binary dumps: see lammps_binary_dump.h. The layout is LAMMPS's own (src/dump_custom.cpp
// and src/dump_atom.cpp, header_binary* and write_binary; tools/binary2txt.cpp reads it back):
// native byte order, bigint as int64, every per-atom value a double.
#include "tools/lammps_binary_dump.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "text_scan.h"

namespace osao {

using namespace scan;

namespace {

template <typename T>
T load(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

std::string number(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.17g", v);
  return s;
}

constexpr int64_t kMaxMagic = 64;              // "DUMPCUSTOM" is 10
constexpr int64_t kMaxValuesPerAtom = 100000;  // far above any dump's columns
constexpr int64_t kMaxColumnText = 1 << 20;
constexpr size_t kBlockValues = 1 << 16;  // a chunk is read this many values at a time

}  // namespace

bool is_lammps_binary_dump(std::string_view head) {
  if (head.size() < 8) return false;
  const int64_t first = load<int64_t>(head.data());
  if (first < 0) {  // the newer header: minus the magic string's length, then the string
    if (first < -kMaxMagic || head.size() < size_t(8 - first)) return false;
    return head.substr(8, 4) == "DUMP";
  }
  // The old header: timestep, atom count, triclinic flag, boundary flags.
  if (head.size() < 44) return false;
  const int64_t natoms = load<int64_t>(head.data() + 8);
  const int32_t triclinic = load<int32_t>(head.data() + 16);
  bool flags = natoms >= 0 && natoms <= kMaxCount && (triclinic == 0 || triclinic == 1);
  for (int k = 0; k < 6 && flags; ++k) {
    const int32_t b = load<int32_t>(head.data() + 20 + 4 * k);
    flags = b >= 0 && b <= 3;
  }
  return flags;
}

struct LammpsBinaryDump::Header {
  std::string magic;  // empty for the old header
  int32_t revision = 0;
  int64_t step = 0, natoms = 0;
  double time = std::numeric_limits<double>::quiet_NaN();  // from revision 2, where it is kept
  int32_t triclinic = 0;
  int32_t size_one = 0;
  std::string columns;  // from revision 2
  int32_t nchunk = 0;
};

void LammpsBinaryDump::fail(const std::string& what) const {
  throw ParseError(path_ + ": frame " + std::to_string(frame_index_ + 1) + " (its header at byte " +
                   std::to_string(frame_start_) + "), byte " + std::to_string(offset_) + ": " +
                   what);
}

template <typename T>
T LammpsBinaryDump::value(const char* what) {
  char bytes[sizeof(T)];
  in_.read(bytes, sizeof bytes);
  if (in_.gcount() != std::streamsize(sizeof bytes)) {
    if (!in_.error().empty()) fail(in_.error());
    fail(std::string("the file ends where ") + what + " should be (is it cut short?)");
  }
  offset_ += int64_t(sizeof bytes);
  return load<T>(bytes);
}

std::string LammpsBinaryDump::text(const char* what, int64_t most) {
  const int32_t length = value<int32_t>(what);
  if (length < 0 || length > most)
    fail(std::string("expected the length of ") + what + " (0 to " + std::to_string(most) +
         "), got " + std::to_string(length));
  std::string s(size_t(length), '\0');
  in_.read(s.data(), length);
  if (in_.gcount() != length) fail(std::string("the file ends inside ") + what);
  offset_ += length;
  return s;
}

// The newer header's start, after minus the magic string's length: the string, the byte order
// and the format revision.
void LammpsBinaryDump::magic(Header& h, int64_t length) {
  if (length > kMaxMagic)
    fail("expected a timestep or minus a magic string's length, got " + std::to_string(-length));
  h.magic.resize(size_t(length));
  in_.read(h.magic.data(), length);
  if (in_.gcount() != length) fail("the file ends inside the magic string");
  offset_ += length;
  if (h.magic != "DUMPCUSTOM" && h.magic != "DUMPATOM")
    fail("a binary dump of kind " + quoted(h.magic) +
         "; osao reads the atoms of `dump custom` and `dump atom` (DUMPCUSTOM, DUMPATOM)");
  const int32_t endian = value<int32_t>("the byte-order flag");
  if (endian == 0x01000000)
    fail(
        "written on a machine of the other byte order; convert it there with LAMMPS's "
        "tools/binary2txt");
  if (endian != 1) fail("expected the byte-order flag 1, got " + std::to_string(endian));
  h.revision = value<int32_t>("the format revision");
  if (h.revision < 1 || h.revision > 2)
    fail("format revision " + std::to_string(h.revision) + "; osao reads revisions 1 and 2");
}

bool LammpsBinaryDump::header(Header& h, ParticleFrame& frame) {
  if (in_.peek() == std::char_traits<char>::eof()) {  // a clean end, unless a .gz was cut
    if (!in_.error().empty()) fail(in_.error());
    return false;
  }
  frame_start_ = offset_;
  h.step = value<int64_t>("the timestep");
  if (h.step < 0) {  // the newer header; the timestep follows the revision
    magic(h, -h.step);
    h.step = value<int64_t>("the timestep");
  }
  h.natoms = value<int64_t>("the atom count");
  if (h.natoms < 0 || h.natoms > kMaxCount)
    fail("expected an atom count between 0 and " + std::to_string(kMaxCount) + ", got " +
         std::to_string(h.natoms));
  box(h, frame);
  h.size_one = value<int32_t>("the values per atom");
  if (h.size_one < 1 || h.size_one > kMaxValuesPerAtom)
    fail("expected the values per atom (1 to " + std::to_string(kMaxValuesPerAtom) + "), got " +
         std::to_string(h.size_one));
  if (h.revision >= 2) {  // unit style (in the first frame only), time, column names
    text("the unit style", 256);
    const char has_time = value<char>("the time flag");
    if (has_time != 0 && has_time != 1)
      fail("expected the time flag 0 or 1, got " + std::to_string(int(has_time)));
    if (has_time) h.time = value<double>("the time");
    h.columns = text("the column names", kMaxColumnText);
  }
  h.nchunk = value<int32_t>("the chunk count");
  if (h.nchunk < 0) fail("expected a chunk count >= 0, got " + std::to_string(h.nchunk));
  return true;
}

// Triclinic flag, boundary flags, bounds and tilts: as a text dump's ITEM: BOX BOUNDS.
void LammpsBinaryDump::box(Header& h, ParticleFrame& frame) {
  h.triclinic = value<int32_t>("the triclinic flag");
  if (h.triclinic == 2)
    fail(
        "a general triclinic box (avec bvec cvec); osao reads orthogonal and restricted "
        "triclinic boxes");
  if (h.triclinic != 0 && h.triclinic != 1)
    fail("expected the triclinic flag 0 or 1, got " + std::to_string(h.triclinic));
  for (int k = 0; k < 6; ++k) {
    const int32_t b = value<int32_t>("a boundary flag");
    if (b < 0 || b > 3) fail("expected a boundary flag 0 to 3 (p f s m), got " + std::to_string(b));
    if (k % 2 == 0) frame.box.periodic[k / 2] = b == 0;
  }
  static const char* const names[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};
  for (int a = 0; a < 3; ++a) {
    const double lo = value<double>(names[a]), hi = value<double>(names[a]);
    if (!std::isfinite(lo) || !std::isfinite(hi) || hi < lo)
      fail(std::string("expected finite bounds ") + names[a] + " with hi >= lo, got " + number(lo) +
           " " + number(hi));
    frame.box.lo[a] = lo, frame.box.hi[a] = hi;
  }
  for (int k = 0; k < 3 && h.triclinic; ++k) {
    frame.box.tilt[k] = value<double>("a tilt factor (xy xz yz)");
    if (!std::isfinite(frame.box.tilt[k]))
      fail("expected a finite tilt factor, got " + number(frame.box.tilt[k]));
  }
  frame.has_box = true;
}

// What each value of an atom is: the header's column names, or `dump atom`'s default layout.
void LammpsBinaryDump::columns(const Header& h) {
  std::vector<std::string> names;
  std::vector<std::string_view> words;
  split(h.columns, words);
  for (const auto w : words) names.emplace_back(w);
  if (names.empty() && (h.size_one == 5 || h.size_one == 8)) {
    names = {"id", "type", "xs", "ys", "zs"};
    if (h.size_one == 8) names.insert(names.end(), {"ix", "iy", "iz"});
  } else if (names.empty()) {
    fail("no column names (a header before LAMMPS's format revision 2) and " +
         std::to_string(h.size_one) +
         " values per atom; osao reads such a dump as `dump atom`'s id type xs ys zs [ix iy iz] "
         "(5 or 8 values). Write it with a LAMMPS of 2021 or later, which names the columns, or "
         "convert it with LAMMPS's tools/binary2txt and name them in its ITEM: ATOMS lines");
  }
  if (names.size() != size_t(h.size_one))
    fail("the header names " + std::to_string(names.size()) + " columns (" + join(names) +
         ") for " + std::to_string(h.size_one) + " values per atom");
  const std::string missing = assign_dump_columns(std::move(names), scalar_column_, columns_);
  if (!missing.empty()) fail(missing);
}

// The frame's values, one chunk per rank that wrote: a value count, then the values.
void LammpsBinaryDump::chunks(const Header& h, ParticleFrame& frame) {
  const size_t natoms = size_t(h.natoms), size_one = size_t(h.size_one);
  const size_t reserve = std::min(natoms, kMaxReserve);
  frame.position.reserve(3 * reserve);
  frame.type.reserve(reserve);
  if (columns_.has_radius) frame.radius.reserve(reserve);
  if (columns_.scalar_at >= 0) frame.scalar.reserve(reserve);
  const DumpCell cell = dump_cell(frame.box);
  const size_t block_rows = std::max<size_t>(1, kBlockValues / size_one);
  size_t rows = 0;
  for (int32_t c = 0; c < h.nchunk; ++c) {
    const int32_t n = value<int32_t>("a chunk's value count");
    if (n < 0 || n % h.size_one != 0)
      fail("expected a chunk's value count, a multiple of " + std::to_string(h.size_one) +
           " values per atom, got " + std::to_string(n));
    const size_t chunk_rows = size_t(n) / size_one;
    if (chunk_rows > natoms - rows)
      fail("chunk " + std::to_string(c + 1) + " of " + std::to_string(h.nchunk) + " holds " +
           std::to_string(chunk_rows) + " atoms, past the header's " + std::to_string(natoms) +
           " (" + std::to_string(rows) + " before it)");
    for (size_t done = 0; done < chunk_rows;) {
      const size_t k = std::min(block_rows, chunk_rows - done);
      chunk_.resize(k * size_one);
      in_.read(reinterpret_cast<char*>(chunk_.data()), std::streamsize(k * size_one * 8));
      if (in_.gcount() != std::streamsize(k * size_one * 8))
        fail("the file ends inside chunk " + std::to_string(c + 1) + " of " +
             std::to_string(h.nchunk) + " (is it cut short?)");
      for (size_t i = 0; i < k; ++i, ++rows) {
        atom(&chunk_[i * size_one], int64_t(rows), frame, cell);  // a message points at it
        offset_ += int64_t(size_one * 8);
      }
      done += k;
    }
  }
  if (rows != natoms)
    fail("the frame's " + std::to_string(h.nchunk) + " chunks hold " + std::to_string(rows) +
         " atoms, and its header says " + std::to_string(natoms));
}

// One atom's values: position, type, radius and the `color_by` value.
void LammpsBinaryDump::atom(const double* v, int64_t index, ParticleFrame& frame,
                            const DumpCell& cell) {
  double p[3] = {0, 0, 0}, r = 0;
  int32_t type = 1;
  for (size_t c = 0; c < columns_.role.size(); ++c) {
    switch (columns_.role[c]) {
      case Column::id:
        if (!(v[c] >= 0 && v[c] <= 9e15 && v[c] == std::floor(v[c])))
          fail("atom " + std::to_string(index + 1) +
               ": expected an atom id (an integer >= 0), got " + number(v[c]));
        frame.id.push_back(int64_t(v[c]));
        break;
      case Column::type:
        if (!(v[c] >= 1 && v[c] <= double(kMaxCount) && v[c] == std::floor(v[c])))
          fail("atom " + std::to_string(index + 1) +
               ": expected an atom type (an integer >= 1), got " + number(v[c]));
        type = int32_t(v[c]);
        break;
      case Column::px:
      case Column::py:
      case Column::pz:
        p[int(columns_.role[c]) - int(Column::px)] = v[c];
        break;
      case Column::radius:
      case Column::diameter:
        r = columns_.role[c] == Column::diameter ? 0.5 * v[c] : v[c];
        break;
      default:
        break;
    }
  }
  if (columns_.scaled) unscale(cell, p);
  frame.position.insert(frame.position.end(), p, p + 3);
  frame.type.push_back(type);
  if (columns_.has_radius) frame.radius.push_back(r);
  if (columns_.scalar_at >= 0) frame.scalar.push_back(v[columns_.scalar_at]);
}

bool LammpsBinaryDump::next(ParticleFrame& frame, int64_t frame_index) {
  frame_index_ = frame_index;
  clear_frame(frame);
  Header h;
  if (!header(h, frame)) return false;
  frame.step = h.step;
  frame.time = h.time;
  columns(h);
  chunks(h, frame);
  return true;
}

}  // namespace osao
