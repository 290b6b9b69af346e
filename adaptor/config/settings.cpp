#include "settings.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <sstream>

#include <glm/glm.hpp>

#include "image_io.h"
#include "palette.h"

namespace osao {

namespace {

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
  // A type or a range of types, as LAMMPS writes them: 2, *, 2*, *3, 2*4. `named`: the upper
  // end was written as a number (not `*` or `N*`).
  std::pair<int, int> type_range(int max_types, bool* named = nullptr) {
    std::string w = word("an atom type");
    if (named) *named = !w.empty() && w.back() != '*';
    auto star = w.find('*');
    auto parse = [&](const std::string& s, int dflt) {
      if (s.empty()) return dflt;
      char* end = nullptr;
      long v = std::strtol(s.c_str(), &end, 10);
      if (*end != '\0' || v < 1 || v > max_types)
        fail("keyword '" + keyword_ + "': atom type '" + w + "' must be 1.." +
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
    return {parse(w.substr(0, star), 1), parse(w.substr(star + 1), max_types)};
  }
  const std::string& keyword() const { return keyword_; }
  const std::string& where() const { return tokens_[last_].where; }

 private:
  static std::string trim(double v) {
    std::string s = std::to_string(v);
    s.erase(s.find_last_not_of('0') + 1);
    if (!s.empty() && s.back() == '.') s.pop_back();
    return s;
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
std::pair<int, int> table_types(Cursor& c, Settings& s) {
  bool named = false;
  auto range = c.type_range(kMaxTypes, &named);
  if (named && range.second > s.highest_type)
    s.highest_type = range.second,
    s.highest_type_at =
        "keyword '" + c.keyword() + "'" + (c.where().empty() ? "" : " at " + c.where());
  return range;
}

// View names become part of file names: a letter, then letters, digits, '_' or '-'.
bool valid_view_name(const std::string& name) {
  if (name.empty() || name.size() > 32 || !std::isalpha(static_cast<unsigned char>(name[0])))
    return false;
  for (char ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-') return false;
  return true;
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
       [](Cursor& c, Settings& s) {
         // `zoom Z` as dump image, or `zoom fit|auto|box [follow]`.
         s.view.framing = Framing::zoom, s.view.follow = false;
         const std::string w = c.has_value() ? c.peek() : "";
         if (w != "fit" && w != "auto" && w != "box") {
           const std::string hint = nearest_word(w, {"fit", "auto", "box"});
           if (!hint.empty() && !std::isdigit(static_cast<unsigned char>(w[0])))
             c.word("a factor"),
                 c.fail("keyword 'zoom' takes a factor, fit, auto or box, got '" + w + "'", hint);
           s.view.zoom = c.number("the zoom factor", 1e-3, 1e3);
           return;
         }
         c.word("fit, auto or box");
         s.view.framing = w == "box" ? Framing::box : Framing::fit;
         if (c.has_value() && c.peek() == "follow") s.view.follow = true, c.word("follow");
       }},
      {"up",
       [](Cursor& c, Settings& s) {
         for (auto& v : s.view.up) v = c.number("an up-vector component", -1e6, 1e6);
         if (s.view.up[0] == 0 && s.view.up[1] == 0 && s.view.up[2] == 0)
           c.fail("keyword 'up': the up vector must not be zero");
         // Also against a `camera` given before it, whose up this replaces.
         if (std::string why = camera_problem(s.view); !why.empty())
           c.fail("keyword 'up': " + why, "", true);
       }},
      {"center",
       [](Cursor& c, Settings& s) {
         std::string flag = c.word("s or d, then three box fractions");
         if (flag != "s" && flag != "d")
           c.fail("keyword 'center' takes s or d, then cx cy cz, got '" + flag + "'");
         for (auto& v : s.view.center) v = c.number("a box fraction", -10, 10);
         s.view.center_follows = flag == "d";  // dump image: the centre follows the box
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
           c.fail("keyword 'projection' takes ortho or persp, got '" + p + "'");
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
             c.fail(std::string("keyword 'camera': expected '") + word + "', got '" + w +
                    "' (camera X Y Z look_at X Y Z up X Y Z fov DEG|ortho W)");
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
           c.fail("keyword 'camera': expected fov or ortho, got '" + kind + "'");
         }
         s.view.explicit_camera = true;
         if (std::string why = camera_problem(s.view); !why.empty())
           c.fail("keyword 'camera': " + why, "", true);
       }},
      {"background", [](Cursor& c, Settings& s) { s.style.background = c.color(); }},
      {"color",
       [](Cursor& c, Settings& s) {
         auto range = table_types(c, s);
         // dump_modify acolor's C1/C2/...: the types of the range cycle through the colours.
         if (c.has_value() && c.peek().find('/') != std::string::npos) {
           std::vector<Rgb> cycle;
           std::string list = c.word("colours"), part;
           for (std::istringstream parts(list); std::getline(parts, part, '/');) {
             auto rgb = parse_color(part);
             if (!rgb)
               c.fail("keyword '" + c.keyword() + "': unknown colour '" + part + "' in '" + list +
                          "' (names like red, or #rrggbb, separated by /)",
                      nearest_word(part, color_names()));
             cycle.push_back(*rgb);
           }
           for (int t = range.first; t <= range.second; ++t)
             set_types(s.appearance.type_color, {t, t},
                       cycle[size_t(t - range.first) % cycle.size()], Rgb{-1, -1, -1});
           return;
         }
         set_types(s.appearance.type_color, range, c.color(), Rgb{-1, -1, -1});
       }},
      {"radius",
       [](Cursor& c, Settings& s) {
         auto range = table_types(c, s);
         set_types(s.appearance.type_radius, range, float(c.number("a radius", 1e-9, 1e9)), 0.f);
       }},
      {"diameter",
       [](Cursor& c, Settings& s) {
         // `dump image`'s `adiam D` (one value, every type) or dump_modify's `adiam TYPE D`:
         // two values only where the second is a number (`adiam 1.0 zom 2` is a typo of zoom).
         auto number = [](const std::string& w) {
           char* end = nullptr;
           std::strtod(w.c_str(), &end);
           return !w.empty() && end && *end == '\0';
         };
         const bool one_value = !c.has_value(1) || !number(c.peek(1));
         auto range = one_value ? std::pair{1, kMaxTypes} : table_types(c, s);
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
      {"axes",
       [](Cursor& c, Settings& s) {
         // dump image: axes yes|no LENGTH DIAM (both optional here).
         s.style.axes = c.yes_no();
         if (c.has_value() &&
             (std::isdigit(static_cast<unsigned char>(c.peek()[0])) || c.peek()[0] == '.')) {
           s.style.axes_length = c.number("the axes length (fraction of the box edges)", 0, 10);
           s.style.axes_diameter = c.number("the axes diameter (fraction of the box)", 0, 1);
         }
       }},
      {"output",
       [](Cursor& c, Settings& s) {
         std::string p = c.file_name("a file pattern like frames/img.*.png, or none");
         s.write_images = p != "none";
         s.output_where = c.where();
         if (!s.write_images) {
           s.output.clear();
           return;
         }
         if (std::count(p.begin(), p.end(), '*') != 1)
           c.fail("keyword 'output': the pattern '" + p +
                  "' needs exactly one '*', which becomes the step number (on a command line, "
                  "quote the pattern so that the shell does not expand the '*')");
         if (p.find('/', p.find('*')) != std::string::npos)
           c.fail("keyword 'output': the '*' of '" + p +
                  "' is in a directory name; put it in the file name, like frames/img.*.png");
         s.output = p;
       }},
      {"views",
       [](Cursor& c, Settings& s) {
         // The list ends at the line end or at the next keyword, so that it also reads on a
         // LAMMPS fix line: views front 90 0 top 0 0 size 512 512.
         s.views.clear();
         while (c.has_value() && !is_setting_keyword(c.peek())) {
           ViewSpec v;
           std::string w = c.word("a view name or orbit");
           if (w == "orbit") {
             v.orbit = int(c.integer("the number of views in the orbit", 2, 360));
           } else {
             if (!valid_view_name(w) || is_setting_keyword(w))
               c.fail("keyword 'views': '" + w +
                      "' is not a view name (a letter, then letters, digits, '_' or '-', at most "
                      "32, not a keyword): write views NAME THETA PHI ... or views orbit K");
             v.name = w;
             v.theta = c.number("theta (degrees)", -360, 360);
             v.phi = c.number("phi (degrees)", -360, 360);
           }
           s.views.push_back(v);
         }
         if (s.views.empty())
           c.fail(
               "keyword 'views' needs NAME THETA PHI or orbit K after it (views front 90 0 "
               "top 0 0, or views orbit 12)");
       }},
      {"movie",
       [](Cursor& c, Settings& s) {
         // movie FILE fps N [view NAME]
         s.movie = c.file_name("a movie file like run.mp4");
         if (s.movie[0] == '-')
           c.fail("keyword 'movie': the file name '" + s.movie +
                  "' starts with '-', which ffmpeg would take as an option; write ./" + s.movie);
         if (c.word("fps N") != "fps")
           c.fail("keyword 'movie': write movie FILE fps N [view NAME]");
         s.movie_fps = int(c.integer("the frame rate (frames per second)", 1, 1000));
         s.movie_view.clear();
         if (c.has_value() && c.peek() == "view") {
           c.word("view");
           s.movie_view = c.word("the name of a view in `views`");
         }
       }},
      {"depth", [](Cursor& c, Settings& s) { s.depth_channel = c.yes_no(); }},
      {"every",
       [](Cursor& c, Settings& s) {
         s.every = c.integer("the interval in steps", 1, 1000000000000LL);
       }},
      {"schedule",
       [](Cursor& c, Settings& s) {
         s.caller_schedule = c.choice({"every", "caller"}) == "caller";
       }},
      {"format",
       [](Cursor& c, Settings& s) {
         s.format = c.choice({"png", "jpg", "tif", "exr"});
       }},
      {"compression",
       [](Cursor& c, Settings& s) {
         s.compression = int(c.integer("the PNG deflate level (0 fastest to 12 smallest)", 0, 12));
       }},
      {"on_error",
       [](Cursor& c, Settings& s) {
         s.on_error =
             c.choice({"warn", "abort"}) == "warn" ? ErrorPolicy::warn : ErrorPolicy::abort;
       }},
      {"queue",
       [](Cursor& c, Settings& s) {
         s.queue = int(c.integer("the number of frames written behind the simulation", 0, 64));
       }},
      {"max_failures",
       [](Cursor& c, Settings& s) {
         s.max_failures = int(c.integer("the number of consecutive failed frames", 1, 1000000));
       }},
      {"log", [](Cursor& c, Settings& s) { s.log = c.file_name("screen, none or a file name"); }},
      {"color_by",
       [](Cursor& c, Settings& s) {
         // The C API takes any name (the values are osao_particles.scalar); fix osao reads
         // it as a LAMMPS per-atom quantity (vx, c_ID, v_name...).
         s.color_by = c.word("the name of the per-particle value, e.g. scalar");
         std::string map = c.choice(colormap_names());
         s.appearance.color_by_scalar = true;
         s.appearance.colormap = *parse_colormap(map);
         s.appearance.scalar_auto = c.has_value() && c.peek() == "auto";
         if (s.appearance.scalar_auto) {  // the range from the first frame
           c.word("auto");
           s.appearance.scalar_min = 0, s.appearance.scalar_max = 1;
           return;
         }
         double lo = c.number("the scalar at the low end of the map", -1e300, 1e300);
         double hi = c.number("the scalar at the high end of the map", -1e300, 1e300);
         if (!(hi > lo)) c.fail("keyword 'color_by': the range must have max > min");
         s.appearance.scalar_min = lo, s.appearance.scalar_max = hi;
       }},
      {"ao_channel", [](Cursor& c, Settings& s) { s.ambient_channel = c.yes_no(); }},
      {"ao",
       [](Cursor& c, Settings& s) {
         std::string m = c.choice({"vertex_cones", "fragment_cones", "fragment", "vertex", "off"});
         s.style.ao = m == "vertex_cones"     ? AoMode::vertex_cones
                      : m == "fragment_cones" ? AoMode::fragment_cones
                      : m == "fragment"       ? AoMode::fragment
                      : m == "vertex"         ? AoMode::vertex
                                              : AoMode::off;
       }},
      {"ao_periodic", [](Cursor& c, Settings& s) { s.ao_periodic = c.yes_no(); }},
      {"cone_levels",
       [](Cursor& c, Settings& s) {
         s.style.cone_levels = c.integer("the mip levels a cone steps through", 1, kMaxLevels);
       }},
      {"cone_start",
       [](Cursor& c, Settings& s) {
         s.style.cone_start =
             float(c.number("the first cone sample's distance in voxel edges", 0, 10));
       }},
      {"cone_spread",
       [](Cursor& c, Settings& s) {
         s.style.cone_spread = float(
             c.number("the distance from which a cone reads level 0, in voxel edges", 0.1, 10));
       }},
      {"cone_near",
       [](Cursor& c, Settings& s) {
         s.style.cone_near = float(c.number(
             "the distance of vertex_cones' per-pixel near sample in voxel edges (0: none)", 0,
             10));
       }},
      {"cones",
       [](Cursor& c, Settings& s) {
         s.style.cone_count = c.integer("the tilted cones around the normal", 0, 16);
       }},
      {"cone_tilt",
       [](Cursor& c, Settings& s) {
         s.style.cone_tilt =
             float(c.number("the tilted cones' angle from the normal in degrees", 0, 89));
       }},
      {"cone_weight",
       [](Cursor& c, Settings& s) {
         s.style.cone_tilt_weight = float(c.number("the weight of each tilted cone", 0, 100));
       }},
      {"strength",
       [](Cursor& c, Settings& s) {
         s.style.ao_strength = float(c.number("the occlusion strength", 0, 100));
       }},
      {"ao_gain",
       [](Cursor& c, Settings& s) {
         s.style.ao_gain = float(c.number("the gain of the ambient factor on the light", 0.1, 10));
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
      {"voxel",
       [](Cursor& c, Settings& s) {
         if (c.has_value() && c.peek() == "auto") {
           c.word("auto");
           s.voxel_diameters = 0;
           return;
         }
         s.voxel_diameters =
             c.number("auto, or the voxel edge in mean particle diameters", 0.25, 16);
       }},
      {"volume_gen",
       [](Cursor& c, Settings& s) {
         s.volume_gen =
             c.choice({"cpu", "gpu"}) == "cpu" ? VolumeGenerator::cpu : VolumeGenerator::gpu;
       }},
      {"splat",
       [](Cursor& c, Settings& s) {
         s.splat = c.choice({"trilinear", "voxel"}) == "voxel" ? Splat::voxel : Splat::trilinear;
       }},
      {"shiny",
       [](Cursor& c, Settings& s) {
         s.style.shiny = float(c.number("the highlight (dump image's shiny: 0 matte to 1)", 0, 1));
       }},
      {"shade",
       [](Cursor& c, Settings& s) {
         std::string m = c.choice({"lit", "color", "ao"});
         s.style.shade = m == "lit"     ? ShadeMode::lit
                         : m == "color" ? ShadeMode::color
                                        : ShadeMode::ao;
       }},
  };
  return h;
}

// `dump image` spellings, so a LAMMPS user's line works unchanged.
const std::map<std::string, std::string>& aliases() {
  static const std::map<std::string, std::string> a = {{"acolor", "color"},
                                                       {"adiam", "diameter"},
                                                       {"bgcolor", "background"},
                                                       {"backcolor", "background"}};
  return a;
}

// The values of a refused keyword up to the next keyword, so that the message names the keyword
// and not a value after it.
void skip_values(Cursor& c) {
  while (c.has_value() && !is_setting_keyword(c.peek())) c.word("");
}

// `dump image` and `dump_modify` keywords that osao reads in its own way, or refuses with what to
// write instead (docs/lammps.md has the table).
const std::map<std::string, Handler>& dump_image_handlers() {
  auto refuse = [](const char* instead) {
    return [instead](Cursor& c, Settings&) {
      c.fail("keyword '" + c.keyword() + "' (dump image) is not supported by osao: " + instead, "",
             true);
    };
  };
  // yes/no keywords whose `no` is what osao does anyway.
  auto only_no = [](const char* why) {
    return [why](Cursor& c, Settings&) {
      if (c.yes_no()) c.fail("keyword '" + c.keyword() + " yes': " + why, "", true);
    };
  };
  static const std::map<std::string, Handler> h = {
      {"ssao",
       [](Cursor& c, Settings& s) {
         // ssao yes SEED DFACTOR: dump image's screen-space AO; osao's own AO stands for it.
         const bool on = c.yes_no();
         for (int k = 0; k < 2 && c.has_value() && !is_setting_keyword(c.peek()); ++k)
           c.number(k ? "the darkening factor" : "the random seed", -1e18, 1e18);
         if (!on) s.style.ao = AoMode::off;
         s.notes.push_back(on ? "ssao yes: osao's object-space ambient occlusion (keyword ao) "
                                "stands for dump image's screen-space one; its seed and factor "
                                "are not used"
                              : "ssao no: ambient occlusion off (ao off); remove it for osao's "
                                "ambient occlusion");
       }},
      {"element",
       [](Cursor& c, Settings& s) {
         // dump_modify element E1 E2 ...: type N is drawn in the colour and size of element EN.
         int type = 0;
         while (c.has_value() && !is_setting_keyword(c.peek())) {
           std::string name = c.word("an element symbol");
           auto e = element_style(name);
           if (!e)
             c.fail("keyword 'element': unknown element '" + name + "' (symbols like C, Fe, Cu)",
                    nearest_word(name, element_symbols()));
           ++type;
           set_types(s.appearance.type_color, {type, type}, e->color, Rgb{-1, -1, -1});
           set_types(s.appearance.type_radius, {type, type}, float(0.5 * e->diameter), 0.f);
         }
         if (type == 0)
           c.fail("keyword 'element' needs an element symbol per atom type: element C H O");
         if (type > s.highest_type)
           s.highest_type = type,
           s.highest_type_at = "keyword 'element'" + (c.where().empty() ? "" : " at " + c.where());
       }},
      {"pad",
       [](Cursor& c, Settings& s) {
         s.pad = int(c.integer("the digits of the step in file names (0: not padded)", 0, 20));
       }},
      {"atom",
       [](Cursor& c, Settings&) {
         if (!c.yes_no())
           c.fail("keyword 'atom no': osao draws atoms; without them there is no picture", "",
                  true);
       }},
      {"bond",
       [](Cursor& c, Settings&) {
         if (c.word("none, atom or type") != "none")
           c.fail(
               "keyword 'bond': osao draws atoms only, no bonds; remove it (dump image draws "
               "bonds)",
               "", true);
         skip_values(c);
       }},
      {"subbox", only_no("osao does not draw the processors' sub-domains; remove it")},
      {"amap", refuse("on the fix osao line it sets the range of color_by; elsewhere write "
                      "color_by NAME MAP MIN MAX (MAP viridis, plasma, coolwarm or grey)")},
      {"bcolor", refuse("osao draws no bonds; remove it")},
      {"bdiam", refuse("osao draws no bonds; remove it")},
      {"line", refuse("osao draws atoms as spheres; use dump image for line particles")},
      {"tri", refuse("osao draws atoms as spheres; use dump image for triangles")},
      {"body", refuse("osao draws atoms as spheres; use dump image for bodies")},
      {"fix", refuse("osao does not draw a fix's objects; use dump image for them")},
      {"persp", refuse("write projection persp FOV (a vertical field of view in degrees)")},
      {"framerate", refuse("write movie FILE fps N")},
      {"bitrate", refuse("write movie FILE fps N (ffmpeg picks the bit rate)")},
      {"gmap", refuse("osao draws atoms, not grids")},
      {"region", refuse("draw a group: `group NAME region REGION`, then fix ID NAME osao ...")},
      {"thresh",
       refuse("draw a dynamic group: `group NAME dynamic all var V`, then fix ID NAME osao ...")},
      {"first", refuse("the fix renders at each run's set-up (see docs/lammps.md)")},
      {"every/time", refuse("N on the fix line is the interval in steps")},
      {"sort", refuse("the order of atoms does not change the picture; remove it")},
      {"unwrap", refuse("osao draws atoms where the simulation has them; remove it")},
  };
  return h;
}

}  // namespace

bool is_setting_keyword(const std::string& word) {
  const auto& k = setting_keywords();
  return std::find(k.begin(), k.end(), word) != k.end();
}

const std::vector<std::string>& setting_keywords() {
  static const std::vector<std::string> k = [] {
    std::vector<std::string> v;
    for (const auto& [name, h] : handlers()) v.push_back(name);
    for (const auto& [name, target] : aliases()) v.push_back(name);
    for (const auto& [name, h] : dump_image_handlers()) v.push_back(name);
    return v;
  }();
  return k;
}

std::string nearest_word(const std::string& word, const std::vector<std::string>& known) {
  std::string best;
  size_t best_d = std::max<size_t>(2, word.size() / 3) + 1;
  for (const auto& k : known) {
    // The distance is at least the difference in length: long garbage is not compared.
    if (std::max(word.size(), k.size()) - std::min(word.size(), k.size()) >= best_d) continue;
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

namespace {

// Settings::told, the values osao_setting gives a host.
void tell(Settings& s) {
  s.told["every"] = std::to_string(s.every);
  char view[64];
  std::snprintf(view, sizeof view, "%g %g", s.view.theta, s.view.phi);
  s.told["view"] = view;
  s.told["ao_periodic"] = s.ao_periodic ? "yes" : "no";
  std::string sizes;
  for (size_t t = 1; t < s.appearance.type_radius.size(); ++t)
    if (s.appearance.type_radius[t] > 0)
      sizes += (sizes.empty() ? "" : " ") + std::to_string(t) + ":" +
               std::to_string(s.appearance.type_radius[t]);
  s.told["radius"] = sizes;
  std::string notes;
  for (const std::string& n : s.notes) notes += n + "\n";
  s.told["notes"] = notes;
  s.told["highest_type"] =
      s.highest_type ? std::to_string(s.highest_type) + " " + s.highest_type_at : "";
}

}  // namespace

void apply_settings(const std::vector<Token>& tokens, Settings& s) {
  Cursor c(tokens);
  while (c.next_setting()) {
    std::string keyword = c.next_keyword();
    if (auto a = aliases().find(keyword); a != aliases().end()) keyword = a->second;
    auto h = handlers().find(keyword);
    if (h == handlers().end()) h = dump_image_handlers().find(keyword);
    if (h == dump_image_handlers().end()) {
      // dump image's positional colour and diameter arguments (`v_p type`, `c_pe element`)
      // pasted after its file name: what osao writes for them helps more than a near keyword.
      const bool quantity = keyword.size() > 2 && keyword[1] == '_' &&
                            std::string("cfvid").find(keyword[0]) != std::string::npos;
      if (quantity || keyword == "type" || keyword == "element")
        c.fail("unknown keyword '" + keyword + "': dump image's colour and diameter arguments " +
                   "are keywords here: color_by " + (quantity ? keyword : "QUANTITY") +
                   " MAP MIN MAX (MAP viridis, plasma, coolwarm or grey; MIN MAX or auto) colours "
                   "by a "
                   "per-atom value, type colours are the default, and adiam sets the diameters",
               "");
      c.fail("unknown keyword '" + keyword + "'", nearest_word(keyword, setting_keywords()));
    }
    h->second(c, s);
  }
  tell(s);
  // Checked once all keywords are in: `format` may come after `output`, `up` after `views`.
  if (!s.views.empty() && s.view.explicit_camera)
    throw SettingsError(
        "keyword 'views' turns the camera of view/zoom/center and cannot be used with `camera`; "
        "remove one of them");
  std::vector<NamedView> views = frame_views(s);
  for (const NamedView& v : views)
    if (std::string why = camera_problem(v.view); !why.empty())
      throw SettingsError("the camera" + (v.name.empty() ? "" : " of view '" + v.name + "'") +
                          " cannot be made: " + why);
  for (size_t i = 0; i < views.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (views[i].name == views[j].name)
        throw SettingsError("keyword 'views': two views are named '" + views[i].name +
                            "'; give each its own name");
  if (!s.movie_view.empty() && std::none_of(views.begin(), views.end(), [&](const NamedView& v) {
        return v.name == s.movie_view;
      }))
    throw SettingsError("keyword 'movie': there is no view named '" + s.movie_view +
                        "' in `views`");
  if (!s.write_images && s.movie.empty())
    throw SettingsError(
        "`output none` writes no images: add `movie FILE fps N`, or give `output` "
        "a file pattern" +
        (s.output_where.empty() ? "" : " (at " + s.output_where + ")"));
  std::string pattern = output_pattern(s);
  const std::string problem = pattern.empty() ? "" : image_format_problem(output_name(pattern, 0));
  const std::string at = s.output_where.empty() ? "" : " at " + s.output_where;
  if (problem == "no image format")
    throw SettingsError("keyword 'output': no image format for '" + pattern + "'" + at +
                        "; end it in .png, .jpg, .tif or .exr, or add `format png`");
  if (!problem.empty())
    throw SettingsError("keyword 'output': cannot write '" + pattern + "'" + at + ": " + problem);
}

void apply_settings(const std::vector<std::string>& words, Settings& s) {
  std::vector<Token> tokens;
  for (const auto& w : words) tokens.push_back({w, ""});
  apply_settings(tokens, s);
}

std::string output_pattern(const Settings& s) {
  if (s.format.empty() || s.output.empty()) return s.output;
  std::string p = s.output;
  auto slash = p.find_last_of('/');
  auto dot = p.find_last_of('.');
  // The extension is what follows the last dot of the file name, if that is not the '*' part.
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash) &&
      p.find('*', dot) == std::string::npos)
    p.erase(dot);
  return p + "." + s.format;
}

std::vector<NamedView> frame_views(const Settings& s) {
  if (s.views.empty()) return {{"", s.view}};
  constexpr double kDeg = 3.14159265358979323846 / 180;
  std::vector<NamedView> out;
  for (const ViewSpec& v : s.views) {
    NamedView named{v.name, s.view};
    if (v.orbit == 0) {
      named.view.theta = v.theta, named.view.phi = v.phi;
      out.push_back(named);
      continue;
    }
    // The `view` direction (as make_camera builds it) turned about `up` (Rodrigues' formula).
    const double t = s.view.theta * kDeg, p = s.view.phi * kDeg;
    const glm::dvec3 d(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t));
    const glm::dvec3 up = glm::normalize(glm::dvec3(s.view.up[0], s.view.up[1], s.view.up[2]));
    const std::string last = std::to_string(v.orbit - 1);
    for (int k = 0; k < v.orbit; ++k) {
      const double a = 2 * 3.14159265358979323846 * k / v.orbit;
      glm::dvec3 r = d * std::cos(a) + glm::cross(up, d) * std::sin(a) +
                     up * glm::dot(up, d) * (1 - std::cos(a));
      named.view.theta = std::acos(std::clamp(r.z, -1.0, 1.0)) / kDeg;
      named.view.phi = std::atan2(r.y, r.x) / kDeg;
      std::string index = std::to_string(k);
      index.insert(0, std::max<size_t>(2, last.size()) - index.size(), '0');
      named.name = "orbit" + index;
      out.push_back(named);
    }
  }
  return out;
}

std::string output_name(const std::string& pattern, long long step, const std::string& view,
                        int pad) {
  // The magnitude without negating (which overflows for the most negative step).
  std::string digits = std::to_string(step < 0 ? 0ull - static_cast<unsigned long long>(step)
                                               : static_cast<unsigned long long>(step));
  if (digits.size() < size_t(pad)) digits.insert(0, size_t(pad) - digits.size(), '0');
  if (step < 0) digits.insert(0, 1, '-');
  std::string name = pattern;
  auto star = name.find('*');
  if (star != std::string::npos) name.replace(star, 1, view.empty() ? digits : view + "." + digits);
  return name;
}

}  // namespace osao
