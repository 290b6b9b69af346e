// What the molecular-dynamics readers share (md_files.h): binary input, numbers in either byte
// order, the cell; .gro and PDB frames (gro_pdb.h) as particle frames.
#include <cerrno>
#include <cmath>
#include <cstring>

#include "text_scan.h"
#include "tools/gro_pdb.h"
#include "tools/md_files.h"

namespace osao {

using namespace scan;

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

namespace {

// A .gro or PDB file's frames (gro_pdb.h) as particle frames.
class ConfSource : public FrameSource {
 public:
  explicit ConfSource(std::unique_ptr<ConfReader> reader) : reader_(std::move(reader)) {}

  bool next(ParticleFrame& frame) override {
    try {
      if (!reader_->next(conf_)) return false;
    } catch (const ConfFileError& e) {
      throw ParseError(e.what());
    }
    clear_frame(frame);
    frame.step = conf_.step;
    frame.time = conf_.time;
    frame.position = std::move(conf_.x);
    frame.type = std::move(conf_.type);
    frame.type_names = std::move(conf_.type_names);
    frame.bonds = std::move(conf_.bonds);
    frame.bond_type.assign(frame.bonds.size() / 2, 1);
    frame.notes = std::move(conf_.notes);
    frame.has_box = conf_.has_box && box_from_vectors(conf_.cell.data(), frame.box);
    if (!frame.has_box) bounds_of_positions(frame);
    return true;
  }

 private:
  std::unique_ptr<ConfReader> reader_;
  ConfFrame conf_;
};

}  // namespace

std::unique_ptr<FrameSource> md_source(ParticleFormat format, std::istream& in,
                                       const std::string& path) {
  switch (format) {
    case ParticleFormat::gro:
      return std::make_unique<ConfSource>(gro_reader(in, path));
    case ParticleFormat::pdb:
      return std::make_unique<ConfSource>(pdb_reader(in, path));
    case ParticleFormat::xtc:
      return xtc_source(in, path);
    case ParticleFormat::trr:
      return trr_source(in, path);
    case ParticleFormat::dcd:
      return dcd_source(in, path);
    default:
      return nullptr;
  }
}

}  // namespace osao
