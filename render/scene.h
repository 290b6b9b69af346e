// Plain descriptions of what is drawn: the simulation box and the particles handed to the
// renderer. Shared by render/ and by the adaptor, which fills them from the simulation.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace osao {

// The simulation box. lo and hi bound it on every axis: an orthogonal box, or the bounding box of
// a triclinic cell (LAMMPS's boxlo_bound/boxhi_bound, what `dump image` frames and a dump's
// header gives). `tilt` holds the cell's xy, xz and yz as in LAMMPS: its edges are a = (lx, 0,
// 0), b = (xy, ly, 0), c = (xz, yz, lz); all zero for an orthogonal box.
struct Box {
  std::array<double, 3> lo{0, 0, 0};
  std::array<double, 3> hi{0, 0, 0};
  std::array<bool, 3> periodic{false, false, false};
  std::array<double, 3> tilt{0, 0, 0};  // xy xz yz

  std::array<double, 3> extent() const { return {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]}; }
  bool empty() const { return !(hi[0] > lo[0] || hi[1] > lo[1] || hi[2] > lo[2]); }
  bool triclinic() const { return tilt[0] != 0 || tilt[1] != 0 || tilt[2] != 0; }

  // The cell from LAMMPS's boxlo, boxhi (the cell's own lo and hi) and tilt factors.
  static Box cell(const std::array<double, 3>& boxlo, const std::array<double, 3>& boxhi,
                  const std::array<double, 3>& tilt) {
    Box b;
    b.lo = boxlo, b.hi = boxhi, b.tilt = tilt;
    const double xy = tilt[0], xz = tilt[1], yz = tilt[2];
    b.lo[0] += std::min({0.0, xy, xz, xy + xz}), b.hi[0] += std::max({0.0, xy, xz, xy + xz});
    b.lo[1] += std::min(0.0, yz), b.hi[1] += std::max(0.0, yz);
    return b;
  }
  // Corner k of the cell (bit 0: + a, bit 1: + b, bit 2: + c; LAMMPS's domain->corners order).
  std::array<double, 3> corner(int k) const {
    const double xy = tilt[0], xz = tilt[1], yz = tilt[2];
    // The cell's origin and lengths, back from the bounding box.
    const double x0 = lo[0] - std::min({0.0, xy, xz, xy + xz}), y0 = lo[1] - std::min(0.0, yz);
    const double lx = hi[0] - std::max({0.0, xy, xz, xy + xz}) - x0;
    const double ly = hi[1] - std::max(0.0, yz) - y0, lz = hi[2] - lo[2];
    const double i = k & 1, j = (k >> 1) & 1, l = (k >> 2) & 1;
    return {x0 + i * lx + j * xy + l * xz, y0 + j * ly + l * yz, lo[2] + l * lz};
  }
};

}  // namespace osao
