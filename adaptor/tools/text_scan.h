// What the particle-file readers share (tools/particle_file.cpp, lammps_dump.cpp, xyz_file.cpp):
// words of a line without copies, numbers parsed whole or refused, quoting for messages.
#pragma once

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

// A reader without the renderer (tools/gro_pdb.cpp, beside libosao in osao-imd) takes the words
// and numbers alone.
#ifndef OSAO_SCAN_WORDS_ONLY
#include "particle_file.h"
#endif

namespace osao::scan {

constexpr int64_t kMaxCount = std::numeric_limits<int32_t>::max();
// The longest line read: far above a dump's or an XYZ file's (an extended XYZ header included).
constexpr size_t kMaxLineBytes = size_t(16) << 20;
// Vectors are reserved up to this many particles from the count line; beyond it they grow as
// lines arrive, so a corrupt count cannot make us allocate gigabytes before the file runs out.
constexpr size_t kMaxReserve = size_t{1} << 22;

inline bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

inline std::string_view trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && is_space(s[b])) ++b;
  while (e > b && is_space(s[e - 1])) --e;
  return s.substr(b, e - b);
}

// Splits `s` on blanks into `out` (cleared first; capacity is kept, so no allocation per line).
inline void split(std::string_view s, std::vector<std::string_view>& out) {
  out.clear();
  size_t i = 0, n = s.size();
  while (true) {
    while (i < n && is_space(s[i])) ++i;
    if (i >= n) break;
    size_t b = i;
    while (i < n && !is_space(s[i])) ++i;
    out.push_back(s.substr(b, i - b));
  }
}

// The offending text for a message, cut to 40 bytes (ParseError makes it printable).
inline std::string quoted(std::string_view s) {
  s = trim(s);
  return "'" + std::string(s.substr(0, 40)) + (s.size() > 40 ? "...'" : "'");
}

inline bool parse_int(std::string_view s, int64_t& v) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// Any finite number, inf or nan (a later stage filters non-finite positions).
inline bool parse_double(std::string_view s, double& v) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  if (s.empty() || s[0] == '+') return false;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v, std::chars_format::general);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

inline bool is_integer_line(std::string_view line) {
  int64_t v;
  return parse_int(trim(line), v);
}

// "ITEM: NUMBER OF ATOMS" and the like, whatever the spacing.
inline bool is_item(const std::vector<std::string_view>& tok,
                    std::initializer_list<std::string_view> w) {
  if (tok.size() < w.size() + 1 || tok[0] != "ITEM:") return false;
  size_t i = 1;
  for (std::string_view x : w) {
    if (tok[i++] != x) return false;
  }
  return true;
}

inline bool starts_with(std::string_view s, std::string_view p) {
  return s.size() >= p.size() && s.substr(0, p.size()) == p;
}

inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = char(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = char(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

inline std::string join(const std::vector<std::string>& v, size_t max_chars = 60) {
  std::string s;
  for (const auto& x : v) {
    if (!s.empty()) s += ' ';
    s += x;
  }
  if (s.size() > max_chars) s = s.substr(0, max_chars) + "...";
  return s;
}

enum class Column { ignore, id, type, px, py, pz, radius, diameter, element };

#ifndef OSAO_SCAN_WORDS_ONLY
inline void bounds_of_positions(ParticleFrame& f) {
  Box b;
  bool any = false;
  const size_t n = f.count();
  for (size_t i = 0; i < n; ++i) {
    const double* p = &f.position[3 * i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
    for (int a = 0; a < 3; ++a) {
      if (!any || p[a] < b.lo[a]) b.lo[a] = p[a];
      if (!any || p[a] > b.hi[a]) b.hi[a] = p[a];
    }
    any = true;
  }
  f.box = b;
}

inline void clear_frame(ParticleFrame& f) {
  f.step = 0;
  f.time = std::numeric_limits<double>::quiet_NaN();
  f.position.clear();
  f.type.clear();
  f.radius.clear();
  f.scalar.clear();
  f.box = Box{};
  f.has_box = false;
  f.type_names.clear();
  f.id.clear();
  f.bonds.clear();
  f.bond_type.clear();
  f.notes.clear();
}
#endif

}  // namespace osao::scan
