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

ParticleFormat detect_particle_format(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError(path + ": cannot open file: " + std::strerror(errno));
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
    throw ParseError(path + ":" + std::to_string(number) +
                     ": expected 'ITEM: TIMESTEP' (LAMMPS dump) or an atom count (XYZ), got " +
                     quoted(s));
  }
  throw ParseError(path + ":" + std::to_string(std::max<int64_t>(number, 1)) +
                   ": no frames (the file is empty)");
}

ParticleFileReader::ParticleFileReader(const std::string& path, const std::string& scalar_column)
    : path_(path), scalar_column_(scalar_column) {
  format_ = detect_particle_format(path);
  if (format_ == ParticleFormat::xyz && !scalar_column_.empty())
    throw ParseError(path + ": `color_by " + scalar_column_ +
                     "` reads a column of a LAMMPS dump; XYZ files have none to colour by");
  in_.open(path, std::ios::binary);
  if (!in_) throw ParseError(path + ": cannot open file: " + std::strerror(errno));
}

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

bool ParticleFileReader::next(ParticleFrame& frame) {
  bool got = format_ == ParticleFormat::lammps_dump ? next_dump(frame) : next_xyz(frame);
  if (!got && frame_index_ == 0) fail("no frames in the file");
  if (got) ++frame_index_;
  return got;
}

}  // namespace osao
