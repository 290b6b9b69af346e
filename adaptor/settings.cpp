#include "settings.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <map>

#include "image_io.h"

namespace osao {

namespace {

// Reads values after a keyword, with range checks that name the keyword.
class Cursor {
 public:
  Cursor(const std::vector<std::string>& t) : tokens_(t) {}
  bool done() const { return i_ >= tokens_.size(); }
  const std::string& next_keyword() { return keyword_ = tokens_[i_++]; }
  bool has_value() const { return i_ < tokens_.size(); }
  const std::string& peek() const { return tokens_[i_]; }

  std::string word(const char* what) {
    if (i_ >= tokens_.size())
      throw SettingsError("keyword '" + keyword_ + "' needs " + what + " after it");
    return tokens_[i_++];
  }
  double number(const char* what, double lo, double hi) {
    std::string w = word(what);
    char* end = nullptr;
    errno = 0;
    double v = std::strtod(w.c_str(), &end);
    if (w.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
      throw SettingsError("keyword '" + keyword_ + "': " + what + " must be a number, got '" + w +
                          "'");
    if (v < lo || v > hi)
      throw SettingsError("keyword '" + keyword_ + "': " + what + " " + w + " is outside [" +
                          trim(lo) + ", " + trim(hi) + "]");
    return v;
  }
  int integer(const char* what, int lo, int hi) {
    std::string w = word(what);
    char* end = nullptr;
    errno = 0;
    long v = std::strtol(w.c_str(), &end, 10);
    if (w.empty() || *end != '\0' || errno == ERANGE)
      throw SettingsError("keyword '" + keyword_ + "': " + what + " must be an integer, got '" + w +
                          "'");
    if (v < lo || v > hi)
      throw SettingsError("keyword '" + keyword_ + "': " + what + " " + w + " is outside " +
                          std::to_string(lo) + ".." + std::to_string(hi));
    return int(v);
  }
  bool yes_no() {
    std::string w = word("yes or no");
    if (w == "yes") return true;
    if (w == "no") return false;
    throw SettingsError("keyword '" + keyword_ + "' takes yes or no, got '" + w + "'");
  }
  Rgb color() {
    std::string w = word("a colour");
    if (auto c = parse_color(w)) return *c;
    std::string hint = nearest_word(w, color_names());
    throw SettingsError("keyword '" + keyword_ + "': unknown colour '" + w + "'" +
                        (hint.empty() ? "" : "; did you mean '" + hint + "'?") +
                        " (names like red, or #rrggbb)");
  }
  // A type or a range of types, as LAMMPS writes them: 2, *, 2*, *3, 2*4.
  std::pair<int, int> type_range(int max_types) {
    std::string w = word("an atom type");
    auto star = w.find('*');
    auto parse = [&](const std::string& s, int dflt) {
      if (s.empty()) return dflt;
      char* end = nullptr;
      long v = std::strtol(s.c_str(), &end, 10);
      if (*end != '\0' || v < 1 || v > max_types)
        throw SettingsError("keyword '" + keyword_ + "': atom type '" + w + "' must be 1.." +
                            std::to_string(max_types) + " or a range like 2*4");
      return int(v);
    };
    if (star == std::string::npos) {
      int t = parse(w, 1);
      return {t, t};
    }
    return {parse(w.substr(0, star), 1), parse(w.substr(star + 1), max_types)};
  }
  const std::string& keyword() const { return keyword_; }

 private:
  static std::string trim(double v) {
    std::string s = std::to_string(v);
    s.erase(s.find_last_not_of('0') + 1);
    if (!s.empty() && s.back() == '.') s.pop_back();
    return s;
  }
  const std::vector<std::string>& tokens_;
  size_t i_ = 0;
  std::string keyword_;
};

// Types the colour and radius tables may name; an open range like "2*" runs up to it.
constexpr int kMaxTypes = 1000;

template <typename T>
void set_types(std::vector<T>& table, std::pair<int, int> range, const T& value, const T& unset) {
  if (int(table.size()) <= range.second) table.resize(range.second + 1, unset);
  for (int t = range.first; t <= range.second; ++t) table[t] = value;
}

using Handler = std::function<void(Cursor&, Settings&)>;

const std::map<std::string, Handler>& handlers() {
  static const std::map<std::string, Handler> h = {
      {"size",
       [](Cursor& c, Settings& s) {
         s.width = c.integer("the width in pixels", 1, kMaxImageSize);
         s.height = c.integer("the height in pixels", 1, kMaxImageSize);
       }},
      {"view",
       [](Cursor& c, Settings& s) {
         s.view.theta = c.number("theta (degrees)", -360, 360);
         s.view.phi = c.number("phi (degrees)", -360, 360);
         s.view.explicit_camera = false;
       }},
      {"zoom",
       [](Cursor& c, Settings& s) { s.view.zoom = c.number("the zoom factor", 1e-3, 1e3); }},
      {"up",
       [](Cursor& c, Settings& s) {
         for (auto& v : s.view.up) v = c.number("an up-vector component", -1e6, 1e6);
         if (s.view.up[0] == 0 && s.view.up[1] == 0 && s.view.up[2] == 0)
           throw SettingsError("keyword 'up': the up vector must not be zero");
       }},
      {"center",
       [](Cursor& c, Settings& s) {
         std::string flag = c.word("s or d, then three box fractions");
         if (flag != "s" && flag != "d")
           throw SettingsError("keyword 'center' takes s or d, then cx cy cz, got '" + flag + "'");
         for (auto& v : s.view.center) v = c.number("a box fraction", -10, 10);
       }},
      {"projection",
       [](Cursor& c, Settings& s) {
         std::string p = c.word("ortho or persp");
         if (p == "ortho") {
           s.view.projection = Projection::orthographic;
         } else if (p == "persp") {
           s.view.projection = Projection::perspective;
           if (c.has_value() && std::isdigit(static_cast<unsigned char>(c.peek()[0])))
             s.view.fov = c.number("the field of view (degrees)", 1, 170);
         } else {
           throw SettingsError("keyword 'projection' takes ortho or persp, got '" + p + "'");
         }
       }},
      {"camera",
       [](Cursor& c, Settings& s) {
         // camera X Y Z look_at X Y Z up X Y Z (fov DEG | ortho WIDTH)
         auto triple = [&](std::array<double, 3>& v, const char* what) {
           for (auto& x : v) x = c.number(what, -1e12, 1e12);
         };
         triple(s.view.position, "a camera position coordinate");
         auto expect = [&](const char* word) {
           std::string w = c.word(word);
           if (w != word)
             throw SettingsError(std::string("keyword 'camera': expected '") + word + "', got '" +
                                 w + "' (camera X Y Z look_at X Y Z up X Y Z fov DEG|ortho W)");
         };
         expect("look_at");
         triple(s.view.look_at, "a look-at coordinate");
         expect("up");
         triple(s.view.up, "an up-vector component");
         std::string kind = c.word("fov DEG or ortho WIDTH");
         if (kind == "fov") {
           s.view.fov = c.number("the field of view (degrees)", 1, 170);
           s.view.ortho_width = 0;
         } else if (kind == "ortho") {
           s.view.ortho_width = c.number("the image width in world units", 1e-12, 1e12);
         } else {
           throw SettingsError("keyword 'camera': expected fov or ortho, got '" + kind + "'");
         }
         s.view.explicit_camera = true;
       }},
      {"background", [](Cursor& c, Settings& s) { s.style.background = c.color(); }},
      {"color",
       [](Cursor& c, Settings& s) {
         auto range = c.type_range(kMaxTypes);
         set_types(s.appearance.type_color, range, c.color(), Rgb{-1, -1, -1});
       }},
      {"radius",
       [](Cursor& c, Settings& s) {
         auto range = c.type_range(kMaxTypes);
         set_types(s.appearance.type_radius, range, float(c.number("a radius", 1e-9, 1e9)), 0.f);
       }},
      {"diameter",
       [](Cursor& c, Settings& s) {
         auto range = c.type_range(kMaxTypes);
         set_types(s.appearance.type_radius, range, float(0.5 * c.number("a diameter", 1e-9, 1e9)),
                   0.f);
       }},
      {"box",
       [](Cursor& c, Settings& s) {
         s.style.box_outline = c.yes_no();
         if (c.has_value() &&
             (std::isdigit(static_cast<unsigned char>(c.peek()[0])) || c.peek()[0] == '.'))
           s.style.box_diameter = c.number("the box line diameter (fraction of the box)", 0, 1);
       }},
      {"boxcolor", [](Cursor& c, Settings& s) { s.style.box_color = c.color(); }},
      {"output",
       [](Cursor& c, Settings& s) {
         std::string p = c.word("a file pattern like frames/img.*.png");
         if (std::count(p.begin(), p.end(), '*') != 1)
           throw SettingsError(
               "keyword 'output': the pattern '" + p +
               "' needs exactly one '*', which becomes the step number (on a command line, "
               "quote the pattern so that the shell does not expand the '*')");
         if (!image_format_supported(p))
           throw SettingsError("keyword 'output': no image format for '" + p +
                               "'; end it in .png, .jpg, .tif or .exr");
         s.output = p;
       }},
      {"depth", [](Cursor& c, Settings& s) { s.depth_channel = c.yes_no(); }},
      {"ao_channel", [](Cursor& c, Settings& s) { s.ambient_channel = c.yes_no(); }},
      {"ao",
       [](Cursor& c, Settings& s) {
         std::string m = c.word("fragment, vertex or off");
         if (m == "fragment")
           s.style.ao = AoMode::fragment;
         else if (m == "vertex")
           s.style.ao = AoMode::vertex;
         else if (m == "off")
           s.style.ao = AoMode::off;
         else
           throw SettingsError("keyword 'ao' takes fragment, vertex or off, got '" + m + "'");
       }},
      {"strength",
       [](Cursor& c, Settings& s) {
         s.style.ao_strength = float(c.number("the occlusion strength", 0, 100));
       }},
      {"offset",
       [](Cursor& c, Settings& s) {
         s.style.ao_offset = float(c.number("the fetch offset in voxel edges", 0, 10));
       }},
      {"volume",
       [](Cursor& c, Settings& s) {
         if (c.has_value() && c.peek() == "auto") {
           c.word("auto");
           s.volume_cells = {0, 0, 0};
           return;
         }
         for (int& n : s.volume_cells) n = c.integer("auto, or voxels per axis nx ny nz", 1, 1024);
       }},
      {"volume_gen",
       [](Cursor& c, Settings& s) {
         std::string g = c.word("cpu or gpu");
         if (g == "cpu")
           s.volume_gen = VolumeGenerator::cpu;
         else if (g == "gpu")
           s.volume_gen = VolumeGenerator::gpu;
         else
           throw SettingsError("keyword 'volume_gen' takes cpu or gpu, got '" + g + "'");
       }},
      {"splat",
       [](Cursor& c, Settings& s) {
         std::string m = c.word("voxel or trilinear");
         if (m == "voxel")
           s.splat = Splat::voxel;
         else if (m == "trilinear")
           s.splat = Splat::trilinear;
         else
           throw SettingsError("keyword 'splat' takes voxel or trilinear, got '" + m + "'");
       }},
      {"shade",
       [](Cursor& c, Settings& s) {
         std::string m = c.word("lit, color or ao");
         if (m == "lit")
           s.style.shade = ShadeMode::lit;
         else if (m == "color")
           s.style.shade = ShadeMode::color;
         else if (m == "ao")
           s.style.shade = ShadeMode::ao;
         else
           throw SettingsError("keyword 'shade' takes lit, color or ao, got '" + m + "'");
       }},
  };
  return h;
}

// `dump image` spellings, so a LAMMPS user's line works unchanged.
const std::map<std::string, std::string>& aliases() {
  static const std::map<std::string, std::string> a = {
      {"acolor", "color"}, {"adiam", "diameter"}, {"bgcolor", "background"}};
  return a;
}

}  // namespace

const std::vector<std::string>& setting_keywords() {
  static const std::vector<std::string> k = [] {
    std::vector<std::string> v;
    for (const auto& [name, h] : handlers()) v.push_back(name);
    for (const auto& [name, target] : aliases()) v.push_back(name);
    return v;
  }();
  return k;
}

std::string nearest_word(const std::string& word, const std::vector<std::string>& known) {
  std::string best;
  size_t best_d = std::max<size_t>(2, word.size() / 3) + 1;
  for (const auto& k : known) {
    // Levenshtein distance, one row at a time.
    std::vector<size_t> row(k.size() + 1);
    for (size_t j = 0; j <= k.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= word.size(); ++i) {
      size_t diag = row[0];
      row[0] = i;
      for (size_t j = 1; j <= k.size(); ++j) {
        size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (word[i - 1] != k[j - 1])});
        diag = up;
      }
    }
    if (row[k.size()] < best_d) best_d = row[k.size()], best = k;
  }
  return best;
}

void apply_settings(const std::vector<std::string>& tokens, Settings& s) {
  Cursor c(tokens);
  while (!c.done()) {
    std::string keyword = c.next_keyword();
    if (auto a = aliases().find(keyword); a != aliases().end()) keyword = a->second;
    auto h = handlers().find(keyword);
    if (h == handlers().end()) {
      std::string hint = nearest_word(keyword, setting_keywords());
      throw SettingsError("unknown keyword '" + keyword + "'" +
                          (hint.empty() ? "" : "; did you mean '" + hint + "'?"));
    }
    h->second(c, s);
  }
}

std::string output_name(const std::string& pattern, long long step) {
  std::string digits = std::to_string(step < 0 ? -step : step);
  if (digits.size() < 9) digits.insert(0, 9 - digits.size(), '0');
  if (step < 0) digits.insert(0, 1, '-');
  std::string name = pattern;
  auto star = name.find('*');
  if (star != std::string::npos) name.replace(star, 1, digits);
  return name;
}

}  // namespace osao
