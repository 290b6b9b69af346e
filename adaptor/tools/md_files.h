// Readers of the molecular-dynamics formats osao-render draws besides LAMMPS's: GROMACS .gro and
// .xtc/.trr (gro_pdb.cpp, xdr_files.cpp), PDB, and CHARMM/NAMD DCD (dcd_file.cpp). All are
// written here from the formats' descriptions (docs/other-codes.md says why not libgromacs).
// Lengths are Angstrom whatever the file's unit (GROMACS writes nm), as PDB, DCD and IMD have
// them, so that a trajectory and its topology agree and `diameter` means one thing.
#pragma once

#include <cstdint>
#include <istream>
#include <memory>
#include <string>
#include <vector>

#include "particle_file.h"

namespace osao {

// A reader of one of these formats, frame by frame over a stream ParticleFileReader opened.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The next frame; false at a clean end of the file, ParseError on anything else.
  virtual bool next(ParticleFrame& frame) = 0;
};

// The reader of a .gro, PDB, .xtc, .trr or DCD file; null for the other formats.
std::unique_ptr<FrameSource> md_source(ParticleFormat format, std::istream& in,
                                       const std::string& path);
std::unique_ptr<FrameSource> xtc_source(std::istream& in, const std::string& path);
std::unique_ptr<FrameSource> trr_source(std::istream& in, const std::string& path);
std::unique_ptr<FrameSource> dcd_source(std::istream& in, const std::string& path);

// The binary formats by their first bytes (XDR magic numbers, DCD's "CORD" record); false for
// anything else.
bool detect_binary_format(const unsigned char* head, size_t n, ParticleFormat& format);

constexpr double kAngstromPerNm = 10;

// Bytes of a binary file, read as they come: a length the file claims is only allocated as its
// bytes arrive, so a hostile header cannot take memory the file does not back.
class BinaryInput {
 public:
  BinaryInput(std::istream& in, const std::string& path) : in_(in), path_(path) {}
  // `n` bytes into `out`; false if the file ends first (none were there: `at_end`).
  bool read(size_t n, std::vector<unsigned char>& out);
  bool at_end();  // no byte left
  int64_t offset() const { return offset_; }
  const std::string& path() const { return path_; }

 private:
  std::istream& in_;
  std::string path_;
  int64_t offset_ = 0;
};

// Big- or little-endian numbers at `p`.
inline uint32_t load_u32(const unsigned char* p, bool big_endian) {
  return big_endian ? uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]
                    : uint32_t(p[3]) << 24 | uint32_t(p[2]) << 16 | uint32_t(p[1]) << 8 | p[0];
}
float load_f32(const unsigned char* p, bool big_endian);
double load_f64(const unsigned char* p, bool big_endian);

// The cell of box vectors a, b, c (a along x, b in the xy plane, as GROMACS keeps them),
// periodic; false if they make none.
bool box_from_vectors(const double v[9], Box& box);

}  // namespace osao
