// Particle files: the format guessed, the lines read, the frame handed out; each format's
// reader is in its own file (lammps_dump.cpp, xyz_file.cpp). See particle_file.h.
#include "particle_file.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>
#include <system_error>

#include "text_scan.h"
#include "tools/gro_pdb.h"
#include "tools/gzip_input.h"
#include "tools/lammps_binary_dump.h"
#include "tools/lammps_data.h"
#include "tools/md_files.h"

namespace osao {

using namespace scan;

ParticleView particle_view(const ParticleFrame& frame) {
  ParticleView view;
  view.count = frame.count();
  view.real = Real::f64;
  view.position_stride = 3 * sizeof(double);
  if (view.count == 0) return view;
  view.x = frame.position.data();
  view.y = frame.position.data() + 1;
  view.z = frame.position.data() + 2;
  view.type = frame.type.data();
  if (!frame.radius.empty()) view.radius = frame.radius.data(), view.radius_stride = sizeof(double);
  if (!frame.scalar.empty()) view.scalar = frame.scalar.data(), view.scalar_stride = sizeof(double);
  if (!frame.bonds.empty()) {
    view.bonds.count = frame.bonds.size() / 2;
    view.bonds.atoms = frame.bonds.data();
    view.bonds.type = frame.bond_type.data();
  }
  return view;
}

namespace {

// The lines of a file's first bytes, each cut to 4 KiB (a binary file has none to speak of).
class HeadLines {
 public:
  explicit HeadLines(std::string_view head) : rest_(head) {}
  bool next(std::string_view& line) {
    if (rest_.empty()) return false;
    const size_t end = std::min(rest_.find('\n'), rest_.size());
    line = rest_.substr(0, std::min<size_t>(end, 4096));
    rest_.remove_prefix(std::min(end + 1, rest_.size()));
    ++number_;
    return true;
  }
  int64_t number() const { return number_; }

 private:
  std::string_view rest_;
  int64_t number_ = 0;
};

// What a file that is no particle file is, by its first bytes, and what to do with it; "" for
// any other. A compressed file other than gzip (`dump custom/zstd`, bzip2, xz) was quoted as a
// line of text that is no known format.
std::string other_file_kind(std::string_view head, const std::string& path) {
  const bool named = path != "standard input";
  const std::string file = named ? "'" + path + "'" : "FILE";
  auto compressed = [&](const char* how, const char* command) {
    return std::string("a file compressed with ") + how +
           " (osao reads gzip'ed files itself, not these): decompress it first, `" + command + " " +
           file + " | osao-render -" + (named ? " output 'NAME.*.png'" : "") + " ...`";
  };
  auto starts = [&](std::string_view magic) { return starts_with(head, magic); };
  using namespace std::string_view_literals;
  if (head.size() >= 4 && starts("BZh"sv) && head[3] >= '1' && head[3] <= '9')
    return compressed("bzip2", "bzip2 -dc");
  if (starts("\xFD"
             "7zXZ\0"sv))
    return compressed("xz", "xz -dc");
  if (starts("\x28\xB5\x2F\xFD"sv)) return compressed("zstd (dump custom/zstd)", "zstd -dc");
  if (starts("\x04\x22\x4D\x18"sv)) return compressed("lz4", "lz4 -dc");
  if (starts("PK\x03\x04"sv)) return "a zip archive: unpack the particle files from it first";
  if (starts("\x89PNG"sv) || starts("\xFF\xD8\xFF"sv) || starts("GIF8"sv) || starts("P6\n"sv))
    return "an image, not particle data (is this a picture osao or dump image wrote?)";
  if (starts("\x89HDF\r\n\x1A\n"sv))
    return "an HDF5 file (H5MD, LAMMPS's dump h5md): osao does not read it; write a dump or an "
           ".xtc, or convert it (MDAnalysis, OVITO)";
  if (starts("CDF\x01"sv) || starts("CDF\x02"sv))
    return "a NetCDF file (AMBER's .nc, LAMMPS's dump netcdf): osao does not read it; write a "
           "dump or a .dcd, or convert it (MDAnalysis, cpptraj)";
  if (head.size() >= 16 && head.substr(8, 8) == "VERSION "sv)
    return "a GROMACS run input (.tpr): osao reads no .tpr; make a .gro of it (gmx editconf -f "
           "topol.tpr -o conf.gro) and give that as --topology, or render the .gro";
  return "";
}

}  // namespace

namespace {

// The format of a head of the file. `whole`: the head is all there is to go by (the file, or
// as much of its beginning as is read for this); else a head that cannot tell the format yet
// (a binary header, a line, a data file's header still coming down a pipe) throws Undecided,
// and the caller reads more.
struct Undecided {};

ParticleFormat detect_in_head(std::string_view head, const std::string& path, bool whole) {
  // xtc, trr and dcd by their magic numbers first (md_files.h): an old LAMMPS binary dump has
  // none, and its header's plausibility test would take some of them.
  ParticleFormat binary;
  if (detect_binary_format(reinterpret_cast<const unsigned char*>(head.data()),
                           std::min<size_t>(head.size(), 96), binary))
    return binary;
  if (is_lammps_binary_dump(head)) return ParticleFormat::lammps_binary_dump;
  // A binary header still coming (text has no NUL byte); its magic number needs more.
  if (!whole && head.size() < 96 && head.find('\0') != std::string_view::npos) throw Undecided{};
  if (const std::string other = other_file_kind(head, path); !other.empty())
    throw ParseError(path + ": " + other);
  // Whole lines only, while more may come: a line cut short could read as another.
  HeadLines lines(whole ? head : head.substr(0, head.rfind('\n') + 1));
  std::string_view line;
  bool blank_title = false;  // a data file's title line may be empty: LAMMPS skips it unread
  // "N atoms", also with a comment after it ("3000 atoms # water"), as read_data takes it.
  auto atom_count = [](const std::vector<std::string_view>& header) {
    return header.size() >= 2 && header[1] == "atoms" && is_integer_line(header[0]) &&
           (header.size() == 2 || header[2][0] == '#');
  };
  while (lines.next(line)) {
    std::string_view s = line;
    if (lines.number() == 1 && starts_with(s, "\xEF\xBB\xBF")) s.remove_prefix(3);
    s = trim(s);
    if (s.empty()) {
      blank_title |= lines.number() == 1;
      continue;
    }
    std::vector<std::string_view> tok;
    split(s, tok);
    if (blank_title && atom_count(tok)) return ParticleFormat::lammps_data;
    if (is_item(tok, {"TIMESTEP"}) || is_item(tok, {"UNITS"}) || is_item(tok, {"TIME"})) {
      return ParticleFormat::lammps_dump;
    }
    if (is_integer_line(s)) return ParticleFormat::xyz;
    if (tok[0] == "CRYST1" || tok[0] == "ATOM" || tok[0] == "HETATM" || tok[0] == "MODEL")
      return ParticleFormat::pdb;
    // A LAMMPS data file: a title line, then its header ("N atoms" among the first lines).
    const int64_t title = lines.number();
    const std::string_view first_word = tok[0];
    bool more = true;
    while (lines.number() < title + 40 && (more = lines.next(line))) {
      std::vector<std::string_view> header;
      split(trim(line), header);
      if (atom_count(header)) return ParticleFormat::lammps_data;
      if (lines.number() == title + 1 && header.size() == 1 && is_integer_line(header[0]))
        return ParticleFormat::gro;  // a title, then the atom count
    }
    if (!more && !whole) throw Undecided{};  // a data file's header may be on its way
    if (is_pdb_record(first_word)) return ParticleFormat::pdb;
    throw ParseError(path + ":" + std::to_string(title) +
                     ": expected 'ITEM: TIMESTEP' (LAMMPS dump), an atom count (XYZ), a LAMMPS "
                     "data file's title and header ('N atoms'), a title and an atom count (.gro), "
                     "a PDB record, a LAMMPS binary dump, or an .xtc, .trr or .dcd file, got " +
                     quoted(s));
  }
  if (!whole) throw Undecided{};
  // What was read is all there is to go by: a file of blank lines is not said to be empty.
  if (head.empty()) throw ParseError(path + ":1: no frames (the file is empty)");
  throw ParseError(path + ":" + std::to_string(lines.number()) + ": no frames: only blank lines (" +
                   std::to_string(lines.number()) + " read), no particle data");
}

// The format of what `in` begins with, told as soon as what has come tells it: from a pipe the
// first frame is drawn when it has come (a frame of 22 bytes, a binary one without a line
// break), not when kilobytes more have.
ParticleFormat detect_in(GzipInput& in, const std::string& path) {
  for (;;) {
    const std::string_view head = in.head_more();
    if (head.empty() && !in.error().empty()) throw ParseError(path + ": " + in.error());
    try {
      return detect_in_head(head, path, in.head_is_whole());
    } catch (const Undecided&) {
    }
  }
}

}  // namespace

ParticleFormat detect_particle_format(std::string_view head, const std::string& path) {
  return detect_in_head(head, path, true);
}

ParticleFormat detect_particle_format(const std::string& path) {
  GzipInput in;
  if (!in.open(path)) throw ParseError(path + ": cannot open file: " + std::strerror(errno));
  return detect_in(in, path);
}

ParticleFileReader::ParticleFileReader(const std::string& path, const std::string& scalar_column,
                                       const std::string& atom_style)
    : path_(path == "-" ? "standard input" : path),
      scalar_column_(scalar_column),
      atom_style_(atom_style) {
  // The file is opened once and told by its first bytes: standard input cannot be read twice.
  if (!(path == "-" ? in_.open_stdin() : in_.open(path)))
    throw ParseError(path_ + ": cannot open file: " + std::strerror(errno));
  format_ = detect_in(in_, path_);
  source_ = md_source(format_, in_, path_);  // null for LAMMPS's formats and XYZ
  if ((format_ == ParticleFormat::lammps_data || source_) && !scalar_column_.empty())
    throw ParseError(path_ + ": `color_by " + scalar_column_ +
                     "` reads a column of a LAMMPS dump or an extended XYZ file's Properties; "
                     "this file has none to colour by");
  if (format_ == ParticleFormat::lammps_binary_dump)
    binary_ = std::make_unique<LammpsBinaryDump>(in_, path_, scalar_column_);
}

ParticleFileReader::~ParticleFileReader() = default;

bool ParticleFileReader::read_line(std::string& line) {
  // At most kMaxLineBytes: a file with no line breaks (or a huge one) must not take the
  // machine's memory before it is refused.
  constexpr std::streamsize kChunk = 1 << 16;
  line_buffer_.resize(size_t(kChunk));
  line.clear();
  for (;;) {
    in_.getline(line_buffer_.data(), kChunk);
    const std::streamsize n = in_.gcount();
    if (in_.fail() && !in_.eof() && n == kChunk - 1) {  // the chunk filled: the line goes on
      line.append(line_buffer_.data(), size_t(n));
      if (line.size() > kMaxLineBytes)
        throw ParseError(path_ + ":" + std::to_string(line_number_ + 1) + ": a line longer than " +
                         std::to_string(kMaxLineBytes >> 20) +
                         " MiB; is this a LAMMPS dump or an XYZ file?");
      in_.clear();
      continue;
    }
    if (in_.eof() && !in_.error().empty())  // a .gz that is corrupt or cut short
      throw ParseError(path_ + ":" + std::to_string(line_number_ + 1) + ": " + in_.error());
    if (n == 0 && in_.eof() && line.empty()) return false;
    // The newline was taken (and counted) unless the file ended first.
    line.append(line_buffer_.data(), size_t(n) - (in_.eof() ? 0 : 1));
    line_cut_ = in_.eof();
    break;
  }
  ++line_number_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line_number_ == 1 && starts_with(line, "\xEF\xBB\xBF")) line.erase(0, 3);
  return true;
}

void ParticleFileReader::fail(const std::string& what) const {
  throw ParseError(path_ + ":" + std::to_string(line_number_) + ": " + what);
}

std::string ParticleFileReader::cut_note() const {
  return line_cut_ ? "; the file ends inside this line, without its line break: cut short (a run "
                     "killed or still writing?)"
                   : "";
}

// A data file is one frame, step 0, its box periodic (a data file does not say; LAMMPS's
// default `boundary p p p`), its atoms wrapped into the cell as read_data stores them (a file
// may list them outside it), so that it is drawn as LAMMPS's dump of that step is.
bool ParticleFileReader::next_data(ParticleFrame& frame) {
  if (frame_index_ > 0) return false;
  LammpsData d;
  const std::array<bool, 3> periodic{true, true, true};
  try {
    d = read_lammps_data(in_, path_, atom_style_);
  } catch (const DataFileError& e) {
    throw ParseError(e.what());
  }
  wrap_into_cell(d, periodic);
  frame = ParticleFrame();
  frame.position = std::move(d.x);
  frame.type = std::move(d.type);
  frame.radius = std::move(d.radius);
  frame.id = std::move(d.id);
  frame.bonds = std::move(d.bonds);
  frame.bond_type = std::move(d.bond_type);
  frame.has_box = d.has_box;
  if (d.has_box) {
    // A data file gives the cell's own xlo xhi (LAMMPS's boxlo, boxhi) and its tilt; Box holds
    // the bounding box of a tilted cell, as a dump's header does.
    frame.box = Box::cell({d.lo[0], d.lo[1], d.lo[2]}, {d.hi[0], d.hi[1], d.hi[2]},
                          {d.tilt[0], d.tilt[1], d.tilt[2]});
    frame.box.periodic = periodic;
  }
  return true;
}

bool ParticleFileReader::next_source(ParticleFrame& frame) {
  // A .gz that is corrupt or cut short reads as a file that ends early: say which it was.
  try {
    const bool got = source_->next(frame);
    if (!got && !in_.error().empty()) throw ParseError(path_ + ": " + in_.error());
    return got;
  } catch (const ParseError&) {
    if (!in_.error().empty()) throw ParseError(path_ + ": " + in_.error());
    throw;
  }
}

bool ParticleFileReader::next(ParticleFrame& frame) {
  const bool got = source_                                  ? next_source(frame)
                   : format_ == ParticleFormat::lammps_dump ? next_dump(frame)
                   : format_ == ParticleFormat::lammps_binary_dump
                       ? binary_->next(frame, frame_index_)
                   : format_ == ParticleFormat::xyz ? next_xyz(frame)
                                                    : next_data(frame);
  // The stop flag ended a pipe's input: what was read is a frame cut short (a PDB model ends at
  // the file's end), not drawn.
  if (in_.stopped()) return false;
  if (!got && frame_index_ == 0 && source_) throw ParseError(path_ + ": no frames in the file");
  if (!got && frame_index_ == 0) fail("no frames in the file");
  if (got) ++frame_index_;
  return got;
}

}  // namespace osao
