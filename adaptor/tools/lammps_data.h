// LAMMPS data files (read_data / write_data): the box, each atom's ID, type, position and, for
// atom style sphere, radius, and the bonds. The atom style comes from the Atoms section's comment,
// which write_data always writes ("Atoms # full"); without one, five or eight columns are atomic.
#pragma once

#include <array>
#include <cstdint>
#include <istream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tools/printable.h"

namespace osao {

// Its message quotes the file: printable, whatever the file holds.
struct DataFileError : std::runtime_error {
  explicit DataFileError(const std::string& what) : std::runtime_error(printable(what)) {}
};

struct LammpsData {
  std::array<double, 3> lo{0, 0, 0}, hi{0, 0, 0};
  std::array<double, 3> tilt{0, 0, 0};  // xy xz yz
  bool has_box = false;
  int atom_types = 0;
  std::string atom_style;  // as the Atoms section names it
  // Per atom, sorted by ID (the order LAMMPS fix imd sends them in).
  std::vector<int64_t> id;
  std::vector<int32_t> type;
  std::vector<double> x;       // x y z per atom
  std::vector<double> radius;  // atom style sphere: diameter / 2; else empty
  // The Bonds section: per bond the two atoms' indices in the arrays above, and its type.
  std::vector<int32_t> bonds;  // index pairs
  std::vector<int32_t> bond_type;
};

// Reads `in` (named `name` in errors, which say the line). DataFileError for what is not a data
// file osao can draw: no Atoms section, an atom style it does not read, a short or unreadable
// line, an ID twice, a type outside 1..atom types, a count that does not match the header's, a
// bond to an atom the file does not have.
// Whether osao reads a data file of `style`, and the styles it reads, as a message says them:
// "atomic, charge, bond, angle, molecular, full and sphere".
bool is_data_atom_style(const std::string& style);
const char* data_atom_styles();

// `atom_style`: the style where the Atoms line names none (the run's atom_style); "": only a
// `dump atom`-like 5 or 8 columns are read as atomic without it.
LammpsData read_lammps_data(std::istream& in, const std::string& name,
                            const std::string& atom_style = "");
LammpsData read_lammps_data_file(const std::string& path);

// Moves each atom into the cell along the `periodic` axes, as LAMMPS's read_data does
// (Domain::remap): an atom a side of the cell is put a period back inside, [lo, hi); a tilted
// cell's atoms through their fractional coordinates, so along its lattice vectors. Image flags
// do not unwrap it: LAMMPS stores the wrapped position, which its dumps then write. The other
// axes, and a file without a box, are left as given.
void wrap_into_cell(LammpsData& d, const std::array<bool, 3>& periodic);

}  // namespace osao
