// GROMACS trajectories in XDR (big-endian): .trr (positions as floats or doubles) and .xtc
// (positions as integers at a precision, packed in as few bits as their range needs, with runs of
// near neighbours as small differences). Written from the formats' description.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "text_scan.h"
#include "tools/md_files.h"

namespace osao {

using namespace scan;

namespace {

constexpr uint32_t kXtcMagic = 1995, kTrrMagic = 1993;

// The sizes xtc's small differences are coded in: about 2^(k/3), as the format fixes them.
constexpr std::array<int32_t, 73> kMagicInts = {
    0,        0,        0,       0,       0,       0,       0,       0,       0,       8,
    10,       12,       16,      20,      25,      32,      40,      50,      64,      80,
    101,      128,      161,     203,     256,     322,     406,     512,     645,     812,
    1024,     1290,     1625,    2048,    2580,    3250,    4096,    5060,    6501,    8192,
    10321,    13003,    16384,   20642,   26007,   32768,   41285,   52015,   65536,   82570,
    104031,   131072,   165140,  208063,  262144,  330280,  416127,  524287,  660561,  832255,
    1048576,  1321122,  1664510, 2097152, 2642245, 3329021, 4194304, 5284491, 6658042, 8388607,
    10568983, 13316085, 16777216};
constexpr int kFirstIndex = 9;  // the first size above 0

// Reads bits most significant first.
class BitReader {
 public:
  BitReader(const unsigned char* data, size_t size) : data_(data), size_(size) {}
  // The next `n` (<= 32) bits; false past the end.
  bool bits(int n, uint32_t& value) {
    while (have_ < n) {
      if (at_ >= size_) return false;
      buffer_ = buffer_ << 8 | data_[at_++];
      have_ += 8;
    }
    have_ -= n;
    value = uint32_t(buffer_ >> have_) & uint32_t((uint64_t(1) << n) - 1);
    return true;
  }

 private:
  const unsigned char* data_;
  size_t size_, at_ = 0;
  uint64_t buffer_ = 0;
  int have_ = 0;
};

// Bits that hold 0 .. size - 1 ... size: the least n with 2^n > size.
int bits_for(uint64_t size) {
  int n = 0;
  while (n < 64 && (uint64_t(1) << n) <= size) ++n;
  return n;
}

// Three integers coded as one number in mixed radix (sizes[0] the lowest digit), `nbits` long,
// its bytes least significant first.
bool read_triple(BitReader& in, int nbits, const uint32_t sizes[3], int32_t out[3]) {
  unsigned __int128 v = 0;
  int shift = 0;
  for (uint32_t byte; nbits > 0; nbits -= 8, shift += 8) {
    if (!in.bits(std::min(nbits, 8), byte)) return false;
    v |= (unsigned __int128)byte << shift;
  }
  if (shift <= 64) {  // most frames: one machine word, cheaper to divide
    uint64_t w = uint64_t(v);
    out[2] = int32_t(w % sizes[2]), w /= sizes[2];
    out[1] = int32_t(w % sizes[1]), w /= sizes[1];
    out[0] = int32_t(w);
    return true;
  }
  out[2] = int32_t(v % sizes[2]), v /= sizes[2];
  out[1] = int32_t(v % sizes[1]), v /= sizes[1];
  out[0] = int32_t(uint32_t(v));
  return true;
}

struct XtcCoding {
  int32_t min[3];
  uint32_t size[3];
  int bits_each[3];  // where the ranges are too wide to code together, each on its own
  int bits = 0;      // the three together; 0: each on its own
  int small_index;
  float scale;  // 1 / precision
};

// The compressed coordinates of one frame into `out` (3 floats per atom, nm).
class XtcDecoder {
 public:
  XtcDecoder(const XtcCoding& c, BitReader& in, float* out, size_t n)
      : c_(c), in_(in), out_(out), n_(n) {}
  // False where the bits run out or make no sense; `what` says which.
  bool run(const char*& what) {
    int small = c_.small_index;
    int32_t smallnum = kMagicInts[small] / 2;
    int32_t smaller = kMagicInts[std::max(kFirstIndex, small - 1)] / 2;
    uint32_t run = 0;  // a flag of 0 says: the run as long as the last
    for (size_t i = 0; i < n_;) {
      int32_t large[3];
      if (!read_large(large)) return what = "the bits end inside the frame", false;
      ++i;
      uint32_t flag = 0;
      if (!in_.bits(1, flag) || (flag && !in_.bits(5, run)))
        return what = "the bits end inside the frame", false;
      const int step = flag ? int(run % 3) - 1 : 0;  // the small size's change after the run
      if (flag) run -= run % 3;
      if (i + run / 3 > n_) return what = "a run of atoms past the atom count", false;
      if (small + step < kFirstIndex || small + step >= int(kMagicInts.size()))
        return what = "a small-difference size outside the table", false;
      if (!read_run(large, run / 3, small, smallnum, i))
        return what = "the bits end inside a run", false;
      small += step;
      if (step < 0)
        smallnum = smaller, smaller = small > kFirstIndex ? kMagicInts[small - 1] / 2 : 0;
      if (step > 0) smaller = smallnum, smallnum = kMagicInts[small] / 2;
    }
    return true;
  }

 private:
  bool read_large(int32_t p[3]) {
    if (c_.bits > 0) {
      if (!read_triple(in_, c_.bits, c_.size, p)) return false;
    } else {
      for (int a = 0; a < 3; ++a) {
        uint32_t v;
        if (!in_.bits(c_.bits_each[a], v)) return false;
        p[a] = int32_t(v);
      }
    }
    for (int a = 0; a < 3; ++a) p[a] = wrap(p[a], c_.min[a]);
    return true;
  }

  // `count` atoms, each a small difference from the one before; the first is stored before the
  // large one (water's O after its first H packs better), so it is written first.
  bool read_run(const int32_t large[3], uint32_t count, int small, int32_t smallnum, size_t& i) {
    if (count == 0) return put(large), true;
    const uint32_t sizes[3] = {uint32_t(kMagicInts[small]), uint32_t(kMagicInts[small]),
                               uint32_t(kMagicInts[small])};
    int32_t prev[3] = {large[0], large[1], large[2]};
    for (uint32_t k = 0; k < count; ++k, ++i) {
      int32_t d[3];
      if (!read_triple(in_, small, sizes, d)) return false;
      for (int a = 0; a < 3; ++a) prev[a] = wrap(prev[a], d[a] - smallnum);
      put(prev);
      if (k == 0) put(large);
    }
    return true;
  }

  // a + b as the format's 32-bit integers: a malformed frame may overflow them (no undefined
  // behaviour, only wrong positions).
  static int32_t wrap(int32_t a, int32_t b) { return int32_t(uint32_t(a) + uint32_t(b)); }

  void put(const int32_t p[3]) {
    for (int a = 0; a < 3; ++a) *out_++ = float(p[a]) * c_.scale;
  }

  const XtcCoding& c_;
  BitReader& in_;
  float* out_;
  size_t n_;
};

class XdrSource : public FrameSource {
 public:
  XdrSource(std::istream& in, const std::string& path, bool xtc) : in_(in, path), xtc_(xtc) {}

  bool next(ParticleFrame& frame) override {
    for (;;) {  // a .trr frame without positions (velocities only) is read past
      if (in_.at_end()) return false;
      clear_frame(frame);
      const bool got = xtc_ ? xtc_frame(frame) : trr_frame(frame);
      ++frame_index_;
      if (got) return true;
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw ParseError(in_.path() + ": frame " + std::to_string(frame_index_ + 1) + " (byte " +
                     std::to_string(in_.offset()) + "): " + what);
  }
  const unsigned char* need(size_t n, const char* what) {
    if (!in_.read(n, bytes_))
      fail(std::string("the file ends inside ") + what + " (" + std::to_string(bytes_.size()) +
           " of " + std::to_string(n) + " bytes)");
    return bytes_.data();
  }
  uint32_t word(const char* what) { return load_u32(need(4, what), true); }
  int64_t count(const char* what) {
    const int32_t v = int32_t(word(what));
    if (v < 0) fail(std::string("a negative ") + what + ": " + std::to_string(v));
    return v;
  }

  void box(ParticleFrame& frame, const unsigned char* p, bool doubles) {
    double v[9];
    for (int k = 0; k < 9; ++k)
      v[k] = (doubles ? load_f64(p + 8 * k, true) : load_f32(p + 4 * k, true)) * kAngstromPerNm;
    frame.has_box = box_from_vectors(v, frame.box);
  }

  void positions(ParticleFrame& frame, const float* x, size_t n) {
    frame.position.resize(3 * n);
    for (size_t k = 0; k < 3 * n; ++k) frame.position[k] = double(x[k]) * kAngstromPerNm;
    untyped(frame, n);
  }
  static void untyped(ParticleFrame& frame, size_t n) {  // a topology may type them
    frame.type.assign(n, 1);
    if (!frame.has_box) bounds_of_positions(frame);
  }

  bool xtc_frame(ParticleFrame& frame);
  void xtc_compressed(ParticleFrame& frame, size_t n);
  bool trr_frame(ParticleFrame& frame);
  void trr_positions(ParticleFrame& frame, size_t n, int real);

  BinaryInput in_;
  bool xtc_;
  int64_t frame_index_ = 0;
  std::vector<unsigned char> bytes_;
  std::vector<float> x_;
};

// magic, atoms, step, time, box (9 floats), atoms again, then the coordinates: 3 floats per atom
// up to 9 atoms, else compressed.
bool XdrSource::xtc_frame(ParticleFrame& frame) {
  if (word("the frame header") != kXtcMagic) fail("expected an xtc frame (magic number 1995)");
  const int64_t n = count("atom count");
  frame.step = int32_t(word("the step"));
  frame.time = load_f32(need(4, "the time"), true);  // ps
  box(frame, need(36, "the box"), false);
  if (count("second atom count") != n) fail("the frame's two atom counts differ");
  if (n <= 9) {
    const unsigned char* p = need(size_t(12 * n), "the coordinates");
    x_.resize(size_t(3 * n));
    for (size_t k = 0; k < x_.size(); ++k) x_[k] = load_f32(p + 4 * k, true);
    positions(frame, x_.data(), size_t(n));
  } else {
    xtc_compressed(frame, size_t(n));
  }
  return true;
}

void XdrSource::xtc_compressed(ParticleFrame& frame, size_t n) {
  XtcCoding c;
  const float precision = load_f32(need(4, "the precision"), true);
  if (!(precision > 0) || !std::isfinite(precision)) fail("a precision that is not above 0");
  c.scale = 1 / precision;
  const unsigned char* p = need(24, "the coordinate ranges");
  int32_t max[3];
  for (int a = 0; a < 3; ++a) c.min[a] = int32_t(load_u32(p + 4 * a, true));
  for (int a = 0; a < 3; ++a) max[a] = int32_t(load_u32(p + 12 + 4 * a, true));
  bool wide = false;
  for (int a = 0; a < 3; ++a) {
    const int64_t size = int64_t(max[a]) - c.min[a] + 1;
    if (size < 1 || size > (int64_t(1) << 32) - 1) fail("a coordinate range that is empty");
    c.size[a] = uint32_t(size);
    c.bits_each[a] = bits_for(uint64_t(size));
    wide |= size > 0xffffff;
  }
  unsigned __int128 product = uint64_t(c.size[0]) * uint64_t(c.size[1]);
  product *= c.size[2];
  int bits = 0;
  while (bits < 127 && ((unsigned __int128)1 << bits) <= product) ++bits;
  c.bits = wide ? 0 : bits;
  c.small_index = int32_t(word("the small-difference size"));
  if (c.small_index < kFirstIndex || c.small_index >= int(kMagicInts.size()))
    fail("a small-difference size outside the table: " + std::to_string(c.small_index));
  const int64_t length = count("byte count");
  // An atom coded alone takes 2 bits at least (its coordinates and the run flag), one in a run 9.
  if (n > uint64_t(length) * 4) fail("more atoms than the frame's bytes can hold");
  const unsigned char* data = need(size_t((length + 3) & ~int64_t(3)), "the compressed bytes");
  x_.resize(3 * n);
  BitReader bits_in(data, size_t(length));
  const char* what = "";
  if (!XtcDecoder(c, bits_in, x_.data(), n).run(what)) fail(what);
  positions(frame, x_.data(), n);
}

// magic, a version string, the sizes of the sections that follow, atoms, step, then the box,
// virial, pressure, positions, velocities and forces where their sizes are not 0. Reals are
// floats or doubles as GROMACS was built; the sizes say which.
bool XdrSource::trr_frame(ParticleFrame& frame) {
  if (word("the frame header") != kTrrMagic) fail("expected a trr frame (magic number 1993)");
  need(4, "the header");
  const int64_t version = count("the version's length");
  if (version > 64) fail("a version string of " + std::to_string(version) + " bytes");
  need(size_t((version + 3) & ~3), "the version string");
  int64_t size[13];  // ir e box vir pres top sym x v f, then atoms, step, energies
  for (int k = 0; k < 13; ++k) size[k] = count("the header");
  const int64_t n = size[10], box_size = size[2], x_size = size[7];
  if (size[0] || size[1] || size[5] || size[6])
    fail("input-record, energy, topology or symmetry sections (no program writes them now)");
  // As GROMACS tells them (trrio.cpp): by the box, else the first of x, v, f that is there (a
  // frame of velocities alone was taken as floats, and refused where they were doubles).
  const int64_t per_atoms = x_size ? x_size : size[8] ? size[8] : size[9];
  const int real = box_size ? int(box_size / 9) : per_atoms && n ? int(per_atoms / (3 * n)) : 4;
  if (real != 4 && real != 8) fail("reals that are neither floats nor doubles");
  for (int k : {2, 3, 4})
    if (size[k] != 0 && size[k] != 9 * real) fail("a box, virial or pressure of another size");
  for (int k : {7, 8, 9})
    if (size[k] != 0 && size[k] != 3 * n * real)
      fail("positions, velocities or forces of another size than 3 per atom");
  frame.step = size[11];
  const unsigned char* time = need(size_t(2 * real), "the time and lambda");
  frame.time = real == 8 ? load_f64(time, true) : load_f32(time, true);  // ps
  if (box_size) box(frame, need(size_t(box_size), "the box"), real == 8);
  need(size_t(size[3] + size[4]), "the virial and pressure");
  if (x_size) trr_positions(frame, size_t(n), real);
  need(size_t(size[8] + size[9]), "the velocities and forces");
  return x_size > 0;
}

void XdrSource::trr_positions(ParticleFrame& frame, size_t n, int real) {
  const unsigned char* p = need(3 * n * size_t(real), "the positions");
  frame.position.resize(3 * n);
  for (size_t k = 0; k < 3 * n; ++k)
    frame.position[k] =
        (real == 8 ? load_f64(p + 8 * k, true) : load_f32(p + 4 * k, true)) * kAngstromPerNm;
  untyped(frame, n);
}

}  // namespace

std::unique_ptr<FrameSource> xtc_source(std::istream& in, const std::string& path) {
  return std::make_unique<XdrSource>(in, path, true);
}

std::unique_ptr<FrameSource> trr_source(std::istream& in, const std::string& path) {
  return std::make_unique<XdrSource>(in, path, false);
}

bool detect_binary_format(const unsigned char* head, size_t n, ParticleFormat& format) {
  if (n >= 8 && load_u32(head, true) == kXtcMagic) return format = ParticleFormat::xtc, true;
  if (n >= 8 && load_u32(head, true) == kTrrMagic) return format = ParticleFormat::trr, true;
  // DCD: a Fortran record of 84 bytes, either byte order, that starts with "CORD" (or "VELD").
  const bool record84 = n >= 8 && (load_u32(head, true) == 84 || load_u32(head, false) == 84);
  const bool cord = n >= 12 && (std::memcmp(head + 4, "CORD", 4) == 0 ||
                                std::memcmp(head + 8, "CORD", 4) == 0);  // 64-bit lengths
  if (record84 && cord) return format = ParticleFormat::dcd, true;
  return false;
}

}  // namespace osao
