// LAMMPS binary dumps (`dump custom` or `dump atom` to a file named *.bin): the header LAMMPS
// writes before each frame, in its old form (timestep first) and its newer one (a magic string,
// byte order and format revision; from revision 2 the unit style, the time and the column
// names), then the frame's values in one chunk per MPI rank that wrote. Told by content.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "particle_file.h"
#include "tools/dump_columns.h"
#include "tools/gzip_input.h"

namespace osao {

// True when `head`, a file's first bytes, begin a LAMMPS binary dump.
bool is_lammps_binary_dump(std::string_view head);

// Reads frames from `in`; its messages name `path`, the frame and the byte where it went wrong.
// Without column names (the old header, or revision 1) the values are read as `dump atom`'s
// default layout: id type xs ys zs, or id type xs ys zs ix iy iz; any other width is refused.
class LammpsBinaryDump {
 public:
  LammpsBinaryDump(GzipInput& in, std::string path, std::string scalar_column)
      : in_(in), path_(std::move(path)), scalar_column_(std::move(scalar_column)) {}
  bool next(ParticleFrame& frame, int64_t frame_index);  // false at a clean end of the file

 private:
  struct Header;
  bool header(Header& h, ParticleFrame& frame);  // false at a clean end of the file
  void magic(Header& h, int64_t length);
  void box(Header& h, ParticleFrame& frame);
  void columns(const Header& h);
  void chunks(const Header& h, ParticleFrame& frame);
  void atom(const double* v, int64_t index, ParticleFrame& frame, const DumpCell& cell);
  template <typename T>
  T value(const char* what);                         // the next value, or an error naming `what`
  std::string text(const char* what, int64_t most);  // a length, then its bytes
  [[noreturn]] void fail(const std::string& what) const;

  GzipInput& in_;
  std::string path_, scalar_column_;
  int64_t offset_ = 0;       // bytes read so far: where a message points
  int64_t frame_start_ = 0;  // the byte where this frame's header begins
  int64_t frame_index_ = 0;
  DumpColumns columns_;
  std::vector<double> chunk_;  // a chunk's values, read a block at a time
};

}  // namespace osao
