// CHARMM and NAMD DCD trajectories: Fortran unformatted records (each framed by its length before
// and after) in the writer's byte order: a header (frames, first step, interval, flags), a
// title, the atom count, then per frame the unit cell (CHARMM, where its flag is set) and the x,
// y and z records as floats, Angstrom (after the first frame, the free atoms' alone where some
// are fixed). X-PLOR's flavour has no CHARMM version and no cell.
// Written from the format's description.
#include <cmath>
#include <cstring>

#include "text_scan.h"
#include "tools/gro_pdb.h"
#include "tools/md_files.h"

namespace osao {

using namespace scan;

namespace {

class DcdSource : public FrameSource {
 public:
  DcdSource(std::istream& in, const std::string& path) : in_(in, path) { header(); }

  bool next(ParticleFrame& frame) override {
    if (in_.at_end()) return false;
    clear_frame(frame);
    ++frame_index_;
    frame.step = first_step_ + (frame_index_ - 1) * interval_;
    if (time_per_step_ > 0) frame.time = double(frame.step) * time_per_step_;
    if (has_cell_) cell(frame, record(48, "the unit cell"));
    // With fixed atoms, frames after the first hold the free atoms alone; the fixed stay where
    // the first frame put them.
    const bool all = free_.empty() || frame_index_ == 1;
    const size_t n = atoms_, m = all ? n : free_.size();
    for (int a = 0; a < 3; ++a) {
      const unsigned char* p = record(int64_t(4 * m), a == 0 ? "x" : a == 1 ? "y" : "z");
      if (a == 0 && all) frame.position.resize(3 * n);  // now the count is backed by bytes
      if (a == 0 && !all) frame.position = first_;
      for (size_t i = 0; i < m; ++i)
        frame.position[3 * (all ? i : free_[i]) + a] = load_f32(p + 4 * i, big_endian_);
    }
    if (has_4d_) record(int64_t(4 * m), "the fourth dimension");
    if (!free_.empty() && frame_index_ == 1) first_ = frame.position;
    frame.type.assign(n, 1);
    if (!frame.has_box) bounds_of_positions(frame);
    return true;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    const std::string where = frame_index_ ? "frame " + std::to_string(frame_index_) : "header";
    throw ParseError(in_.path() + ": " + where + " (byte " + std::to_string(in_.offset()) +
                     "): " + what);
  }

  // One record's bytes; `length` what it must hold (-1: any, up to 64 KiB, as a title's).
  const unsigned char* record(int64_t length, const char* what) {
    if (!in_.read(4, bytes_)) fail(std::string("the file ends before the record of ") + what);
    const int64_t marker = int32_t(load_u32(bytes_.data(), big_endian_));
    if ((length >= 0 && marker != length) || (length < 0 && (marker < 0 || marker > 65536)))
      fail(std::string("the record of ") + what + " has " + std::to_string(marker) +
           " bytes, expected " + (length >= 0 ? std::to_string(length) : "0 to 65536"));
    if (!in_.read(size_t(marker) + 4, bytes_))
      fail(std::string("the file ends inside the record of ") + what);
    if (int32_t(load_u32(bytes_.data() + marker, big_endian_)) != marker)
      fail(std::string("the record of ") + what + " ends with another length than it starts with");
    return bytes_.data();
  }

  void header() {
    unsigned char first[4];
    std::vector<unsigned char> peek;
    if (!in_.read(4, peek)) fail("the file ends in the header");
    std::memcpy(first, peek.data(), 4);
    big_endian_ = load_u32(first, true) == 84;
    const bool read = in_.read(84 + 4, bytes_);
    if (bytes_.size() >= 8 && std::memcmp(bytes_.data() + 4, "CORD", 4) == 0)
      fail("64-bit record lengths (some old CHARMM builds'): osao reads the 32-bit ones");
    if (!read || load_u32(bytes_.data() + 84, big_endian_) != 84)
      fail("expected the 84-byte header record");
    if (std::memcmp(bytes_.data(), "CORD", 4) != 0) fail("expected a coordinate file (CORD)");
    int32_t control[20];
    for (int k = 0; k < 20; ++k)
      control[k] = int32_t(load_u32(bytes_.data() + 4 + 4 * k, big_endian_));
    const bool charmm = control[19] != 0;
    first_step_ = control[1];
    interval_ = control[2] > 0 ? control[2] : 1;
    has_cell_ = charmm && control[10] != 0;
    has_4d_ = charmm && control[11] != 0;
    // The time step: a float (CHARMM's flavour) or a double (X-PLOR's) in AKMA units, as CHARMM,
    // NAMD and OpenMM write it (the frame's time is its step times it, in ps, as MDAnalysis
    // reads it); LAMMPS's `dump dcd` writes its own time step, in the run's units.
    const double delta = charmm ? double(load_f32(bytes_.data() + 40, big_endian_))
                                : load_f64(bytes_.data() + 40, big_endian_);
    const unsigned char* title = record(-1, "the title");
    const std::string_view words(reinterpret_cast<const char*>(title), bytes_.size() - 4);
    const bool lammps = words.find("LAMMPS") != std::string_view::npos;
    constexpr double kPsPerAkma = 0.0488882129;
    if (std::isfinite(delta) && delta > 0) time_per_step_ = lammps ? delta : delta * kPsPerAkma;
    const int32_t n = int32_t(load_u32(record(4, "the atom count"), big_endian_));
    if (n < 0) fail("a negative atom count: " + std::to_string(n));
    atoms_ = size_t(n);
    if (control[8] != 0) free_atoms(control[8]);
  }

  // The free atoms' indices (1-based) where `fixed` atoms do not move.
  void free_atoms(int32_t fixed) {
    if (fixed < 0 || size_t(fixed) >= atoms_)
      fail(std::to_string(fixed) + " fixed atoms of " + std::to_string(atoms_));
    const size_t m = atoms_ - size_t(fixed);
    const unsigned char* p = record(int64_t(4 * m), "the free atoms");
    free_.resize(m);
    for (size_t i = 0; i < m; ++i) {
      const int64_t index = int32_t(load_u32(p + 4 * i, big_endian_));
      if (index < 1 || index > int64_t(atoms_))
        fail("a free atom's index " + std::to_string(index) + " outside 1.." +
             std::to_string(atoms_));
      free_[i] = size_t(index - 1);
    }
  }

  // A, cos(gamma) or gamma, B, beta, alpha, C: CHARMM writes the angles' cosines, NAMD and
  // others the angles in degrees.
  void cell(ParticleFrame& frame, const unsigned char* p) {
    double c[6];
    for (int k = 0; k < 6; ++k) c[k] = load_f64(p + 8 * k, big_endian_);
    double abc[3] = {c[0], c[2], c[5]}, angles[3] = {c[4], c[3], c[1]};
    const bool cosines =
        std::abs(angles[0]) <= 1 && std::abs(angles[1]) <= 1 && std::abs(angles[2]) <= 1;
    for (double& a : angles)
      if (cosines) a = std::acos(a) * 180 / M_PI;
    // A cell of zero lengths is no cell (a run without periodic boundaries).
    std::array<double, 9> v;
    frame.has_box = cell_vectors(abc, angles, v) && box_from_vectors(v.data(), frame.box);
  }

  BinaryInput in_;
  bool big_endian_ = false, has_cell_ = false, has_4d_ = false;
  int64_t first_step_ = 0, interval_ = 1, frame_index_ = 0;
  double time_per_step_ = 0;  // ps (a LAMMPS run's unit); 0 where the header gives none
  size_t atoms_ = 0;
  std::vector<size_t> free_;   // with fixed atoms: the others' indices
  std::vector<double> first_;  // with fixed atoms: the first frame's positions
  std::vector<unsigned char> bytes_;
};

}  // namespace

std::unique_ptr<FrameSource> dcd_source(std::istream& in, const std::string& path) {
  return std::make_unique<DcdSource>(in, path);
}

}  // namespace osao
