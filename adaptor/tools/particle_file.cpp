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
#include "tools/gzip_input.h"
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
  return view;
}

namespace {

// A PDB file's first record, as programs write them.
bool is_pdb_record(std::string_view word) {
  for (const char* r : {"HEADER", "TITLE", "COMPND", "REMARK", "CRYST1", "MODEL", "ATOM", "HETATM",
                        "AUTHOR", "EXPDTA", "SOURCE", "KEYWDS"})
    if (word == r) return true;
  return false;
}

}  // namespace

ParticleFormat detect_particle_format(const std::string& path) {
  GzipInput in;
  if (!in.open(path)) throw ParseError(path + ": cannot open file: " + std::strerror(errno));
  {
    GzipInput binary;  // the binary formats by their first bytes (md_files.h)
    unsigned char head[96];
    ParticleFormat format;
    if (binary.open(path)) binary.read(reinterpret_cast<char*>(head), sizeof head);
    if (detect_binary_format(head, size_t(binary.gcount()), format)) return format;
  }
  std::string line;
  int64_t number = 0;
  // Reads at most 4 KiB of a line, so a binary file without newlines is not slurped whole.
  auto get_line = [&]() {
    line.clear();
    int c;
    bool got = false;
    while ((c = in.get()) != EOF) {
      got = true;
      if (c == '\n') break;
      if (line.size() < 4096) line.push_back(char(c));
    }
    if (got) ++number;
    return got;
  };
  while (get_line()) {
    std::string_view s = line;
    if (number == 1 && starts_with(s, "\xEF\xBB\xBF")) s.remove_prefix(3);
    s = trim(s);
    if (s.empty()) continue;
    std::vector<std::string_view> tok;
    split(s, tok);
    if (is_item(tok, {"TIMESTEP"}) || is_item(tok, {"UNITS"}) || is_item(tok, {"TIME"})) {
      return ParticleFormat::lammps_dump;
    }
    if (is_integer_line(s)) return ParticleFormat::xyz;
    if (tok[0] == "CRYST1" || tok[0] == "ATOM" || tok[0] == "HETATM" || tok[0] == "MODEL")
      return ParticleFormat::pdb;
    // A LAMMPS data file: a title line, then its header ("N atoms" among the first lines). The
    // lines below are read into `line`: what is said of this one is kept first.
    const int64_t title = number;
    const std::string first = quoted(s), first_word(tok[0]);
    while (number < title + 40 && get_line()) {
      std::vector<std::string_view> header;
      split(trim(line), header);
      if (header.size() == 2 && header[1] == "atoms" && is_integer_line(header[0]))
        return ParticleFormat::lammps_data;
      if (number == title + 1 && header.size() == 1 && is_integer_line(header[0]))
        return ParticleFormat::gro;  // a title, then the atom count
    }
    if (is_pdb_record(first_word)) return ParticleFormat::pdb;
    throw ParseError(path + ":" + std::to_string(title) +
                     ": expected 'ITEM: TIMESTEP' (LAMMPS dump), an atom count (XYZ), a LAMMPS "
                     "data file's title and header ('N atoms'), a title and an atom count (.gro), "
                     "a PDB record, or an .xtc, .trr or .dcd file, got " +
                     first);
  }
  if (!in.error().empty()) throw ParseError(path + ": " + in.error());
  throw ParseError(path + ":" + std::to_string(std::max<int64_t>(number, 1)) +
                   ": no frames (the file is empty)");
}

ParticleFileReader::ParticleFileReader(const std::string& path, const std::string& scalar_column)
    : path_(path), scalar_column_(scalar_column) {
  format_ = detect_particle_format(path);
  if (format_ != ParticleFormat::lammps_dump && !scalar_column_.empty())
    throw ParseError(
        path + ": `color_by " + scalar_column_ +
        "` reads a column of a LAMMPS dump; XYZ and data files have none to colour by");
  if (!in_.open(path)) throw ParseError(path + ": cannot open file: " + std::strerror(errno));
  source_ = md_source(format_, in_, path);  // null for LAMMPS's formats and XYZ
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

// A data file is one frame, step 0, its box periodic (a data file does not say; LAMMPS's
// default `boundary p p p`).
bool ParticleFileReader::next_data(ParticleFrame& frame) {
  if (frame_index_ > 0) return false;
  LammpsData d;
  try {
    d = read_lammps_data(in_, path_);
  } catch (const DataFileError& e) {
    throw ParseError(e.what());
  }
  frame = ParticleFrame();
  frame.position = std::move(d.x);
  frame.type = std::move(d.type);
  frame.radius = std::move(d.radius);
  frame.has_box = d.has_box;
  for (int a = 0; a < 3 && d.has_box; ++a) {
    frame.box.lo[a] = d.lo[a], frame.box.hi[a] = d.hi[a];
    frame.box.periodic[a] = true;
  }
  frame.box.tilt = {d.tilt[0], d.tilt[1], d.tilt[2]};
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
                   : format_ == ParticleFormat::xyz         ? next_xyz(frame)
                                                            : next_data(frame);
  if (!got && frame_index_ == 0 && source_) throw ParseError(path_ + ": no frames in the file");
  if (!got && frame_index_ == 0) fail("no frames in the file");
  if (got) ++frame_index_;
  return got;
}

}  // namespace osao
