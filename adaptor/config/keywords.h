// The keyword tables that apply_settings reads (config/settings.cpp assembles them): a cursor
// over a deck's tokens with range-checked readers, and one table per topic, each keyword a
// handler that reads its values into the Settings.
#pragma once

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "palette.h"
#include "settings.h"

namespace osao {

// Reads values after a keyword, with range checks; every error names the keyword, the value and
// where it was written.
class Cursor {
 public:
  explicit Cursor(const std::vector<Token>& t) : tokens_(t) {}
  // Skips line ends between settings; true if a keyword follows.
  bool next_setting() {
    while (i_ < tokens_.size() && tokens_[i_].text == "\n") ++i_;
    return i_ < tokens_.size();
  }
  const std::string& next_keyword() {
    last_ = keyword_at_ = i_;
    return keyword_ = tokens_[i_++].text;
  }
  // A value follows on this line.
  bool has_value(size_t ahead = 0) const {
    for (size_t k = i_; k <= i_ + ahead; ++k)
      if (k >= tokens_.size() || tokens_[k].text == "\n") return false;
    return true;
  }
  const std::string& peek(size_t ahead = 0) const { return tokens_[i_ + ahead].text; }

  [[noreturn]] void fail(const std::string& message, const std::string& hint = "",
                         bool at_keyword = false) const {
    const std::string& where = tokens_[at_keyword ? keyword_at_ : last_].where;
    throw SettingsError(message + (where.empty() ? "" : " at " + where) +
                        (hint.empty() ? "" : "; did you mean '" + hint + "'?"));
  }

  std::string word(const char* what) {
    if (!has_value()) fail("keyword '" + keyword_ + "' needs " + what + " after it");
    last_ = i_;
    return tokens_[i_++].text;
  }
  // A file name: no control characters (they would reach file names, messages and the
  // manifest), not empty.
  std::string file_name(const char* what) {
    std::string w = word(what);
    if (w.empty()) fail("keyword '" + keyword_ + "' needs " + what + ", got an empty word");
    for (unsigned char ch : w)
      if (ch < 32 || ch == 127)
        fail("keyword '" + keyword_ + "': the file name holds a control character (byte " +
             std::to_string(ch) + "); write it without one");
    return w;
  }
  double number(const char* what, double lo, double hi) {
    std::string w = word(what);
    char* end = nullptr;
    errno = 0;
    double v = std::strtod(w.c_str(), &end);
    if (w.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
      fail("keyword '" + keyword_ + "': " + what + " must be a number, got '" + w + "'" +
           (w.compare(0, 2, "v_") == 0 ? " (osao takes numbers; a LAMMPS variable is not evaluated)"
                                       : ""));
    if (v < lo || v > hi)
      fail("keyword '" + keyword_ + "': " + what + " " + w + " is outside [" + trim(lo) + ", " +
           trim(hi) + "]");
    return v;
  }
  long long integer(const char* what, long long lo, long long hi) {
    std::string w = word(what);
    char* end = nullptr;
    errno = 0;
    long long v = std::strtoll(w.c_str(), &end, 10);
    if (w.empty() || *end != '\0' || errno == ERANGE)
      fail("keyword '" + keyword_ + "': " + what + " must be an integer, got '" + w + "'");
    if (v < lo || v > hi)
      fail("keyword '" + keyword_ + "': " + what + " " + w + " is outside " + std::to_string(lo) +
           ".." + std::to_string(hi));
    return v;
  }
  // One of `choices`.
  std::string choice(const std::vector<std::string>& choices) {
    std::string list;
    for (size_t k = 0; k < choices.size(); ++k)
      list += (k ? k + 1 == choices.size() ? " or " : ", " : "") + choices[k];
    std::string w = word(list.c_str());
    for (const auto& c : choices)
      if (w == c) return w;
    fail("keyword '" + keyword_ + "' takes " + list + ", got '" + w + "'",
         nearest_word(w, choices));
  }
  bool yes_no() { return choice({"yes", "no"}) == "yes"; }
  Rgb color() {
    // LAMMPS (and a deck) take an unquoted '#' as the start of a comment: the colour is gone.
    if (!has_value())
      fail("keyword '" + keyword_ +
           "' needs a colour after it (an unquoted #rrggbb starts a comment, which removes the "
           "rest of the line: write \"#rrggbb\" in quotes or 0xrrggbb)");
    std::string w = word("a colour");
    if (auto c = parse_color(w)) return *c;
    fail("keyword '" + keyword_ + "': unknown colour '" + w + "' (names like red, or #rrggbb)",
         nearest_word(w, color_names()));
  }
  // dump_modify's C1/C2/...: colours separated by '/'.
  std::vector<Rgb> color_list() {
    std::vector<Rgb> cycle;
    std::string list = word("colours"), part;
    for (std::istringstream parts(list); std::getline(parts, part, '/');) {
      auto rgb = parse_color(part);
      if (!rgb)
        fail("keyword '" + keyword_ + "': unknown colour '" + part + "' in '" + list +
                 "' (names like red, or #rrggbb, separated by /)",
             nearest_word(part, color_names()));
      cycle.push_back(*rgb);
    }
    if (cycle.empty()) fail("keyword '" + keyword_ + "': no colour in '" + list + "'");
    return cycle;
  }
  // A type or a range of types, as LAMMPS writes them: 2, *, 2*, *3, 2*4. `named`: the upper
  // end was written as a number (not `*` or `N*`).
  std::pair<int, int> type_range(int max_types, bool* named = nullptr,
                                 const char* what = "atom type") {
    std::string w = word(what);
    if (named) *named = !w.empty() && w.back() != '*';
    auto star = w.find('*');
    auto parse = [&](const std::string& s, int dflt) {
      if (s.empty()) return dflt;
      char* end = nullptr;
      long v = std::strtol(s.c_str(), &end, 10);
      if (*end != '\0' || v < 1 || v > max_types)
        fail("keyword '" + keyword_ + "': " + what + " '" + w + "' must be 1.." +
             std::to_string(max_types) + " or a range like 2*4" +
             (keyword_ == "color" && has_value(2)
                  ? " (dump_modify's `color NAME R G B` defines a colour name, which osao does "
                    "not: write the colour as #rrggbb where it is used)"
                  : ""));
      return int(v);
    };
    if (star == std::string::npos) {
      int t = parse(w, 1);
      return {t, t};
    }
    const int lo = parse(w.substr(0, star), 1), hi = parse(w.substr(star + 1), max_types);
    // As LAMMPS: `4*2` is refused (it set no type, in silence).
    if (lo > hi)
      fail("keyword '" + keyword_ + "': " + what + " range '" + w + "' runs backwards; write " +
           std::to_string(hi) + "*" + std::to_string(lo));
    return {lo, hi};
  }
  const std::string& keyword() const { return keyword_; }
  const std::string& where() const { return tokens_[last_].where; }

 private:
  // A limit as a person writes it: 0.5, 1000, 1e-09, 1e+30 (not thirty digits).
  static std::string trim(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", v);
    return text;
  }
  const std::vector<Token>& tokens_;
  size_t i_ = 0, last_ = 0, keyword_at_ = 0;
  std::string keyword_;
};

// Types the colour and radius tables may name; an open range like "2*" runs up to it.
constexpr int kMaxTypes = 1000;

template <typename T>
void set_types(std::vector<T>& table, std::pair<int, int> range, const T& value, const T& unset) {
  if (int(table.size()) <= range.second) table.resize(range.second + 1, unset);
  for (int t = range.first; t <= range.second; ++t) table[t] = value;
}

// The types of a per-type table entry; the highest one named by number is kept (Settings).
inline std::pair<int, int> table_types(Cursor& c, Settings& s) {
  bool named = false;
  auto range = c.type_range(kMaxTypes, &named);
  if (named && range.second > s.highest_type)
    s.highest_type = range.second,
    s.highest_type_at =
        "keyword '" + c.keyword() + "'" + (c.where().empty() ? "" : " at " + c.where());
  return range;
}

// View names become part of file names: a letter, then letters, digits, '_' or '-'.
inline bool valid_view_name(const std::string& name) {
  if (name.empty() || name.size() > 32 || !std::isalpha(static_cast<unsigned char>(name[0])))
    return false;
  for (char ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-') return false;
  return true;
}

using Handler = std::function<void(Cursor&, Settings&)>;
using KeywordTable = std::map<std::string, Handler>;

// One table per topic, in keywords_*.cpp.
const KeywordTable& view_keywords();        // size, view, zoom, camera, views, ...
const KeywordTable& style_keywords();       // colours, sizes, box, axes, shading
const KeywordTable& ao_keywords();          // ambient occlusion and its volume
const KeywordTable& output_keywords();      // files, movie, channels, log
const KeywordTable& run_keywords();         // schedule, queue, error policy
const KeywordTable& annotation_keywords();  // label, legend, scalebar, font
// `dump image` words: their spellings of osao's keywords, and the keywords osao reads in its
// own way or refuses.
const std::map<std::string, std::string>& keyword_aliases();
const KeywordTable& dump_image_keywords();

}  // namespace osao
