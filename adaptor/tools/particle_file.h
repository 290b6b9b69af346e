// Readers for particle files that osao-render draws: LAMMPS dumps (`dump atom`, `dump custom`;
// text, and binary: lammps_binary_dump.h), XYZ files (extended XYZ too) and LAMMPS data files
// (lammps_data.h), each gzip'ed or not (told by content, as the format is; "-" is standard
// input). Every malformed input raises ParseError whose message names the file, the line (or
// frame and byte) and what was expected there.
#pragma once

#include <array>
#include <cstdint>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "particles.h"
#include "scene.h"
#include "tools/gzip_input.h"
#include "tools/printable.h"

namespace osao {

struct DumpColumns;
struct DumpCell;
class LammpsBinaryDump;

// Every message a reader gives names the file, the line or record and what was wrong there. It
// quotes the file, so it is made printable here, in the one place every message passes.
struct ParseError : std::runtime_error {
  explicit ParseError(const std::string& what) : std::runtime_error(printable(what)) {}
};

// One timestep of a particle file. Positions are unscaled, unwrapped as the file gives them
// (scaled xs ys zs columns are converted with the frame's box, triclinic tilts included).
struct ParticleFrame {
  int64_t step = 0;  // TIMESTEP of a dump; LAMMPS XYZ's "Timestep: N", else the frame index
  // The simulation time where the file gives it (a dump's ITEM: TIME, a binary dump's, an .xtc
  // or .trr frame's in ps, a DCD frame's (its step times the header's time step: ps, or a LAMMPS
  // run's unit), LAMMPS XYZ's "Time: T", extended XYZ's Time=T), else NaN.
  double time = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> position;    // 3 per particle, x y z
  std::vector<int32_t> type;       // 1 per particle, LAMMPS atom type (>= 1)
  std::vector<double> radius;      // empty, or 1 per particle (from a radius or diameter column)
  std::vector<double> scalar;      // empty, or 1 per particle: the reader's scalar column
  std::vector<int64_t> id;         // atom IDs where the file has them (a dump's id column,
                                   // a data file), else empty
  std::vector<int32_t> bonds;      // index pairs (a LAMMPS data file's Bonds), else empty
  std::vector<int32_t> bond_type;  // 1 per bond
  Box box;                         // the dump's box; for XYZ the particle bounds, not periodic
  bool has_box = false;            // true for dumps (and extended XYZ with a Lattice)
  // Where the file names its types (.gro, .pdb elements; XYZ's names so far, elements or
  // labels): type k is type_names[k - 1].
  std::vector<std::string> type_names;
  // What the reader left out of this frame or the file, each said once (with the first frame it
  // concerns): a PDB's alternate locations, CONECT records that name no atom.
  std::vector<std::string> notes;

  size_t count() const { return type.size(); }
};

// The frame's arrays as the renderer reads them (no pointer into an empty frame).
ParticleView particle_view(const ParticleFrame& frame);

enum class ParticleFormat {
  lammps_dump,
  xyz,
  lammps_data,
  lammps_binary_dump,
  gro,
  pdb,
  xtc,
  trr,
  dcd
};

// Formats whose atoms carry no type (a trajectory's positions only): a topology gives them.
inline bool has_types(ParticleFormat f) {
  return f != ParticleFormat::xtc && f != ParticleFormat::trr && f != ParticleFormat::dcd;
}

class FrameSource;  // md_files.h

// Guesses the format from a file's first bytes, `head` (a LAMMPS binary dump's header; else the
// first non-empty line: "ITEM: TIMESTEP" means a LAMMPS dump, an integer alone on a line XYZ, a
// title and "N atoms" a data file). Throws ParseError, naming `path`, if none fits.
ParticleFormat detect_particle_format(std::string_view head, const std::string& path);
ParticleFormat detect_particle_format(const std::string& path);  // opens the file

// Reads a file frame by frame; a file may hold many timesteps.
class ParticleFileReader {
 public:
  // Opens the file (ParseError if it cannot be opened; "-" is standard input) and detects its
  // format. `scalar_column`: a dump column or an extended XYZ property to read into
  // ParticleFrame::scalar (`color_by NAME`); a file without it, and data files, raise ParseError.
  // `atom_style`: a LAMMPS data file's, where its Atoms line names none (osao-render's
  // --atom-style; LAMMPS takes it from the run's atom_style).
  explicit ParticleFileReader(const std::string& path, const std::string& scalar_column = "",
                              const std::string& atom_style = "");
  ~ParticleFileReader();
  // Reads the next frame into `frame`. Returns false at a clean end of file; throws ParseError
  // on malformed or truncated input.
  bool next(ParticleFrame& frame);
  ParticleFormat format() const { return format_; }
  size_t element_names() const { return xyz_elements_.size(); }  // XYZ names with a type
  // XYZ: the names another reader gave types (the files before this one, in the order of their
  // types), so that a name keeps its type from file to file; new names follow them. Before the
  // first frame.
  void continue_names(const std::vector<std::string>& names);

 private:
  bool next_dump(ParticleFrame& frame);
  // The parts of a dump frame, in the order of the file.
  bool dump_timestep(ParticleFrame& frame);  // false at a clean end of file
  int64_t dump_count();
  DumpCell dump_box(ParticleFrame& frame);
  DumpColumns dump_columns();
  void dump_atoms(ParticleFrame& frame, size_t n, DumpColumns& columns, const DumpCell& cell);
  void dump_atom(const DumpColumns& columns, double p[3], int64_t& type, double& r, int64_t& id,
                 int& last_element);
  void need_line(const std::string& expected);  // the next line that is not blank, into tok_
  bool next_xyz(ParticleFrame& frame);
  bool next_data(ParticleFrame& frame);
  bool next_source(ParticleFrame& frame);
  struct XyzCell {
    bool has_lattice = false, has_pbc = false;
    std::array<double, 9> lattice{};
    std::array<double, 3> origin{0, 0, 0};  // Origin="x y z" (OVITO's): the cell's corner
    std::array<bool, 3> pbc{false, false, false};
    std::string properties;  // extended XYZ's Properties= value, "" if none
    double time = std::numeric_limits<double>::quiet_NaN();  // extended XYZ's Time=, else NaN
  };
  struct XyzColumns;
  XyzCell xyz_comment(const std::string& line);
  void ipi_comment(std::string_view line, XyzCell& cell, int64_t& step);
  XyzColumns xyz_columns(const std::string& properties);
  void xyz_atom(const XyzColumns& c, const std::vector<std::string_view>& tok, int& last_element,
                ParticleFrame& frame);
  int64_t xyz_type(std::string_view name, int& last_element);
  bool read_line(std::string& line);                      // false at end of file; counts lines
  [[noreturn]] void fail(const std::string& what) const;  // "path:line: what"
  std::string cut_note() const;  // for a line that ends the file without a line break

  std::string path_;
  std::string scalar_column_;
  std::string atom_style_;
  GzipInput in_;  // gzip'ed or plain
  ParticleFormat format_;
  std::unique_ptr<LammpsBinaryDump> binary_;  // its reader, for a binary dump
  std::unique_ptr<FrameSource> source_;       // .gro, .pdb, .xtc, .trr, .dcd (md_files.h)
  int64_t line_number_ = 0;
  bool line_cut_ = false;  // the last line read ends the file without a line break
  int64_t frame_index_ = 0;
  std::vector<std::string> xyz_elements_;  // XYZ names, in order of first appearance
  std::unordered_map<std::string, int> xyz_element_index_;  // name -> index in xyz_elements_
  std::vector<char> line_buffer_;                           // read_line's chunk
  std::string line_;                                        // the line being read (dumps)
  std::vector<std::string_view> tok_;                       // its words
};

}  // namespace osao
