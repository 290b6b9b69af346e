// The keyword vocabulary shared by input decks, the LAMMPS fix line and osao-render's
// command line: `keyword value...`, each setting with a default that gives a good picture.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "deck.h"
#include "particles.h"
#include "stream/image_stream.h"
#include "style.h"

namespace osao {

struct SettingsError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class VolumeGenerator { cpu, gpu };  // `volume_gen`
enum class ErrorPolicy { warn, abort };   // `on_error`
// `renderers`: which ranks of a node draw: one for the node, one per GPU, or every rank.
enum class Renderers { per_node, per_gpu, every_rank };

// One item of `views`: a named camera direction, or (orbit > 0) an orbit of that many views.
struct ViewSpec {
  std::string name;
  double theta = 0, phi = 0;
  int orbit = 0;
};

// A camera the frame is drawn from; `name` is empty for the single view of a deck without
// `views`.
struct NamedView {
  std::string name;
  ViewSettings view;
};

// `label "TEXT" [at CORNER | at X Y] [fontsize PIXELS] [fontcolor C]`: a line of text in the
// picture.
struct LabelSpec {
  std::string text;                 // {step}, {time}, {v_NAME}, each with an optional :FORMAT
  std::string corner = "top_left";  // top_left ... bottom_right, top, bottom; "" for x, y
  double x = 0, y = 0;              // `at X Y`: its top-left corner, fractions from the top left
  int size = 0;                     // pixels of the font's em; 0: a 25th of the height
  std::array<float, 3> color{-1, 0, 0};  // r < 0: white or black, whichever the background is not
};

struct Settings {
  int width = 512, height = 512;  // `size`, as `dump image`
  int samples = 1;  // `samples N`, `fsaa`: drawn at sqrt(N) times the size, averaged down
  ViewSettings view;
  RenderStyle style;
  Appearance appearance;
  std::string output;           // `output`: file pattern, `*` becomes the zero-padded step
  std::string output_where;     // where `output` was written, for later messages
  bool write_images = true;     // false for `output none` (a movie only)
  std::vector<ViewSpec> views;  // `views`: empty draws the one camera of view/zoom/center
  std::string movie;            // `movie FILE fps N [view NAME]`: frames piped to ffmpeg
  int movie_fps = 24;
  std::string movie_view;        // the view the movie shows; empty: the first
  bool depth_channel = false;    // `depth yes`: Z channel in EXR output
  bool ambient_channel = false;  // `ao_channel yes`: the ambient factor as an EXR channel
  std::array<int, 3> volume_cells{0, 0, 0};  // `volume nx ny nz`; zeros: `volume auto`
  double voxel_diameters = 0;  // `voxel D`: automatic edge in diameters; 0: by mode (auto_voxel)
  VolumeGenerator volume_gen = VolumeGenerator::cpu;  // `volume_gen cpu|gpu`
  Splat splat = Splat::trilinear;                     // `splat voxel|trilinear`
  bool bond_ao = false;          // `bond_ao yes`: the half bonds count in the density volume (CPU)
  bool ao_periodic = false;      // `ao_periodic yes`: the volume wraps on the box's periodic axes
  long long every = 100;         // `every N`: render steps that are multiples of N
  bool caller_schedule = false;  // `schedule caller`: every step osao_execute is given renders
  std::string color_by;          // `color_by NAME MAP MIN MAX`: the value's name; "" when off
  std::string format;            // `format EXT`: replaces the output's extension
  std::string format_where;      // where `format` was written
  int compression = 1;           // `compression N`: PNG deflate level, 0 (stored) to 12 (smallest)
  ErrorPolicy on_error = ErrorPolicy::warn;
  int max_failures = 5;  // `max_failures N`: consecutive failed frames switch off
  int queue = -1;        // `queue K`: frames written behind (0: in execute); -1: Run picks 2 or 0
  Renderers renderers = Renderers::per_node;  // `renderers`: the others hand their particles over
  std::string log = "screen";                 // `log screen|host|none|FILE`: where lines go
  int pad = 9;                              // `pad N`: digits of the zero-padded step in file names
  std::vector<LabelSpec> labels;            // `label`, in the order written
  bool legend = false;                      // `legend yes`: the color_by map, its name and range
  std::optional<std::string> legend_title;  // `legend yes title "TEXT"`: the name; "": none
  double scalebar = 0;  // `scalebar LENGTH UNIT`: a bar LENGTH long (world units)
  std::string scalebar_unit;
  std::string font;  // `font FILE`: the labels' TrueType font; "" for DejaVu Sans
  // `dump image` keywords read as osao's (ssao, element, ...): one line each, logged at the start.
  std::vector<std::string> notes;
  // The highest atom type `color`, `radius` or `diameter` names by number (not by `*` or `N*`),
  // and where: a host that knows its number of types refuses one beyond it (fix osao).
  int highest_type = 0;
  std::string highest_type_at;
};

// The automatic voxel edge in mean diameters: the paper's modes use kAutoVoxelDiameters; the cone
// modes, whose coarse levels reach far, resolve the near field with finer voxels
// (bench/RESULTS.md, AO suite).
constexpr double kConeVoxelDiameters = 0.75;
inline double auto_voxel(const Settings& s) {
  return s.voxel_diameters > 0    ? s.voxel_diameters
         : uses_cones(s.style.ao) ? kConeVoxelDiameters
                                  : kAutoVoxelDiameters;
}

// The supersampling factor: the picture is drawn at factor x its size (`samples` = factor^2).
inline int sample_factor(const Settings& s) {
  return s.samples >= 16 ? 4 : s.samples >= 9 ? 3 : s.samples >= 4 ? 2 : 1;
}

// Largest image edge accepted, so a typo cannot ask for gigabytes.
constexpr int kMaxImageSize = 16384;

// Applies `keyword value...` tokens in order. Throws SettingsError naming the keyword and value
// that are wrong and where they were written, with the nearest valid keyword when the keyword
// is unknown: "unknown keyword 'zom' at run.deck:7:1; did you mean 'zoom'?".
void apply_settings(const std::vector<Token>& tokens, Settings& settings);
// The same for words without a place (messages then name none).
void apply_settings(const std::vector<std::string>& words, Settings& settings);

// Every keyword apply_settings knows.
const std::vector<std::string>& setting_keywords();
bool is_setting_keyword(const std::string& word);

// The known word closest to `word` by edit distance, or "" if none is close.
std::string nearest_word(const std::string& word, const std::vector<std::string>& known);

// The cameras of every frame, in the order of `views`: an orbit of K views turns the `view`
// direction about the `up` axis in steps of 360/K degrees and names them orbit00, orbit01, ...
// Without `views`, the one unnamed camera of view/zoom/center.
std::vector<NamedView> frame_views(const Settings& settings);

// What of the settings the image stream takes (the view names from frame_views).
StreamSettings stream_settings(const Settings& settings);

// The output pattern with `format` applied (its extension replaced), or "" if none was set.
std::string output_pattern(const Settings& settings);

}  // namespace osao
