// GROMACS .gro and PDB files read into plain frames: positions in Angstrom (a .gro's nm times
// 10), element names as types 1, 2, ... in the order first seen, the cell's vectors. Nothing of
// the renderer: osao-imd reads them as topologies beside libosao; osao-render through
// md_files.h.
#pragma once

#include <array>
#include <cstdint>
#include <istream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "tools/lammps_data.h"

namespace osao {

// What is malformed: names the file, the line and what was wrong.
struct ConfFileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct ConfFrame {
  int64_t step = 0;  // the title's step= (.gro, as trjconv writes it), else the frame index;
                     // MODEL number (PDB)
  double time = std::numeric_limits<double>::quiet_NaN();  // the title's t= (.gro), ps
  std::vector<double> x;                                   // x y z per atom, Angstrom
  std::vector<int32_t> type;  // 1 per atom: its element's index in type_names, plus 1
  std::vector<std::string> type_names;
  bool has_box = false;
  std::array<double, 9> cell{};  // vectors a, b, c (a along x, b in the xy plane), Angstrom
  std::vector<int32_t> bonds;    // index pairs (PDB's CONECT records), else empty
  // What the reader left out, each said once, with the frame where it first happened
  // (a PDB's alternate locations, CONECT records naming no atom).
  std::vector<std::string> notes;

  size_t count() const { return type.size(); }
};

class ConfReader {
 public:
  virtual ~ConfReader() = default;
  // The next frame; false at a clean end of the file, ConfFileError on anything else.
  virtual bool next(ConfFrame& frame) = 0;
};

std::unique_ptr<ConfReader> gro_reader(std::istream& in, const std::string& path);
std::unique_ptr<ConfReader> pdb_reader(std::istream& in, const std::string& path);

// The cell of lengths a, b, c and angles alpha, beta, gamma (degrees) as vectors a, b, c (a along
// x, b in the xy plane); false if the numbers make no cell.
bool cell_vectors(const double abc[3], const double angles[3], std::array<double, 9>& v);

// An atom's element from its name as GROMACS and PDB files write it ("OW", "HW1", "CA", "1HB"):
// the name's first letter, or both letters of an ion's two-letter name where its residue has the
// same name ("NA" in residue NA is "Na").
std::string element_of_atom(std::string_view atom_name, std::string_view residue_name);

// Whether `word` is a record a PDB file begins with, as programs write them (HEADER, REMARK,
// CRYST1, Open Babel's COMPND, ...): how a PDB file is told by its first line.
bool is_pdb_record(std::string_view word);

// osao-imd's --topology: a LAMMPS data file, a .gro or a PDB file (told by content), the first
// frame of the latter two as a data file's atoms (IDs 1, 2, ... in the file's order, the order
// GROMACS sends its IMD group in). DataFileError where it is none of them or malformed.
LammpsData read_topology_file(const std::string& path, std::vector<std::string>* type_names);

}  // namespace osao
