// What LAMMPS's text and binary dumps share (lammps_dump.cpp, lammps_binary_dump.cpp): which
// column is which, and the cell that scaled coordinates are fractions of.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "scene.h"
#include "text_scan.h"

namespace osao {

// The columns of a dump's atoms: what each one is.
struct DumpColumns {
  std::vector<std::string> names;
  std::vector<scan::Column> role;
  bool old_style = false;  // old `dump atom` without column names: id type xs ys zs [ix iy iz]
  bool scaled = false;     // xs ys zs: fractions of the cell
  bool has_radius = false;
  int scalar_at = -1;      // the `color_by` column
  int64_t atoms_line = 0;  // the line of ITEM: ATOMS (text dumps)
};

// The roles of `names` (positions x y z, else xu yu zu, xs ys zs, xsu ysu zsu; id, type (else
// element: dump_modify element's names, types in the order first seen); radius or diameter; the
// `color_by` column) into `d`. Returns "" or what is missing, for a message.
std::string assign_dump_columns(std::vector<std::string> names, const std::string& scalar_column,
                                DumpColumns& d);

// The cell that scaled coordinates are fractions of.
struct DumpCell {
  std::array<double, 3> lo{}, tilt{0, 0, 0};  // tilt: xy xz yz
  double lx = 0, ly = 0, lz = 0;
};

// The cell of a dump's box, whose lo, hi are LAMMPS's bounds (the tilted cell's bounding box).
DumpCell dump_cell(const Box& box);

// Scaled coordinates (fractions of the cell) to positions.
inline void unscale(const DumpCell& cell, double p[3]) {
  const double xs = p[0], ys = p[1], zs = p[2];
  p[0] = cell.lo[0] + xs * cell.lx + ys * cell.tilt[0] + zs * cell.tilt[1];
  p[1] = cell.lo[1] + ys * cell.ly + zs * cell.tilt[2];
  p[2] = cell.lo[2] + zs * cell.lz;
}

}  // namespace osao
