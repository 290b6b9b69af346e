// The keyword vocabulary: values, ranges, aliases and messages that say what to do.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "config/keywords.h"
#include "config/settings.h"
#include "palette.h"

namespace osao {
namespace {

Settings parse(const std::vector<std::string>& tokens) {
  Settings s;
  apply_settings(tokens, s);
  return s;
}

std::string error_of(const std::vector<std::string>& tokens) {
  try {
    parse(tokens);
  } catch (const SettingsError& e) {
    return e.what();
  }
  return "";
}

TEST(Settings, DefaultsAreThoseOfDumpImage) {
  Settings s;
  EXPECT_EQ(s.width, 512);
  EXPECT_EQ(s.height, 512);
  EXPECT_EQ(s.view.theta, 60);
  EXPECT_EQ(s.view.phi, 30);
  EXPECT_EQ(s.view.zoom, 1);
  EXPECT_EQ(s.view.projection, Projection::orthographic);
}

TEST(Settings, KeywordsSetTheirValues) {
  Settings s = parse(
      {"size",  "1280",   "720", "view",   "80",         "-30",   "zoom", "1.5",    "up",
       "0",     "1",      "0",   "center", "s",          "0.5",   "0.25", "0.5",    "background",
       "white", "box",    "yes", "0.01",   "projection", "persp", "40",   "color",  "2*3",
       "blue",  "radius", "1",   "0.7",    "adiam",      "3",     "1.0",  "output", "f/img.*.png"});
  EXPECT_EQ(s.width, 1280);
  EXPECT_EQ(s.height, 720);
  EXPECT_EQ(s.view.theta, 80);
  EXPECT_EQ(s.view.phi, -30);
  EXPECT_EQ(s.view.zoom, 1.5);
  EXPECT_EQ(s.view.up[1], 1);
  EXPECT_EQ(s.view.center[1], 0.25);
  EXPECT_EQ(s.style.background[0], 1);
  EXPECT_TRUE(s.style.box_outline);
  EXPECT_EQ(s.style.box_diameter, 0.01);
  EXPECT_EQ(s.view.projection, Projection::perspective);
  EXPECT_EQ(s.view.fov, 40);
  ASSERT_GE(s.appearance.type_color.size(), 4u);
  EXPECT_EQ(s.appearance.type_color[2][2], 1);
  EXPECT_EQ(s.appearance.type_color[3][2], 1);
  EXPECT_LT(s.appearance.type_color[1][0], 0);  // type 1 keeps its default
  EXPECT_FLOAT_EQ(s.appearance.type_radius[1], 0.7f);
  EXPECT_FLOAT_EQ(s.appearance.type_radius[3], 0.5f);  // adiam is a diameter
  EXPECT_EQ(s.output, "f/img.*.png");
}

// dump image's 140 colour names (its decks' `acolor 1 wheat`), with CSS's values.
TEST(Settings, TheColourNamesOfDumpImage) {
  for (const char* name :
       {"aliceblue", "wheat", "yellowgreen", "darkslategray", "lightgoldenrodyellow"})
    EXPECT_TRUE(parse_color(name)) << name;
  EXPECT_GE(color_names().size(), 140u);
  const Rgb wheat = *parse_color("Wheat");
  EXPECT_FLOAT_EQ(wheat[0] * 255, 245);
  EXPECT_FLOAT_EQ(wheat[1] * 255, 222);
  EXPECT_FLOAT_EQ(wheat[2] * 255, 179);
  EXPECT_FLOAT_EQ((*parse_color("green"))[1] * 255, 128);  // CSS's, as dump image's
  EXPECT_FALSE(parse_color("wheet"));
}

// The maps' colours at seven places, read from matplotlib 3.6.3's 256-entry tables (entry i at
// t = i / 255). Eleven control points at the wrong places had drawn viridis's middle as its 0.4.
TEST(Settings, MapsFollowThePublishedTables) {
  struct Entry {
    Colormap map;
    int i, r, g, b;
  };
  const Entry entries[] = {
      {Colormap::viridis, 0, 68, 1, 84},        {Colormap::viridis, 51, 65, 68, 135},
      {Colormap::viridis, 102, 42, 120, 142},   {Colormap::viridis, 128, 33, 145, 140},
      {Colormap::viridis, 153, 34, 168, 132},   {Colormap::viridis, 204, 122, 209, 81},
      {Colormap::viridis, 255, 253, 231, 37},   {Colormap::plasma, 0, 13, 8, 135},
      {Colormap::plasma, 51, 106, 0, 168},      {Colormap::plasma, 102, 177, 42, 144},
      {Colormap::plasma, 128, 204, 71, 120},    {Colormap::plasma, 153, 225, 100, 98},
      {Colormap::plasma, 204, 252, 166, 54},    {Colormap::plasma, 255, 240, 249, 33},
      {Colormap::coolwarm, 0, 59, 76, 192},     {Colormap::coolwarm, 51, 123, 159, 249},
      {Colormap::coolwarm, 102, 192, 212, 245}, {Colormap::coolwarm, 128, 221, 220, 220},
      {Colormap::coolwarm, 153, 242, 203, 183}, {Colormap::coolwarm, 204, 238, 132, 104},
      {Colormap::coolwarm, 255, 180, 4, 38},    {Colormap::grey, 128, 128, 128, 128}};
  for (const Entry& e : entries) {
    const Rgb c = colormap_color(e.map, e.i / 255.0f);
    const int want[3] = {e.r, e.g, e.b};
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(c[k] * 255, want[k], 2.0) << int(e.map) << " at " << e.i << ", channel " << k;
  }
}

// A particle without a value is drawn in a colour no value takes: mid grey was the grey map's
// middle.
TEST(Settings, NoValueIsAColourOfNoValue) {
  for (Colormap map : {Colormap::viridis, Colormap::plasma, Colormap::coolwarm, Colormap::grey}) {
    const Rgb none = colormap_no_value(map).rgb;
    double nearest = 1e9;
    for (int i = 0; i <= 1000; ++i) {
      const Rgb c = colormap_color(map, i / 1000.0f);
      double d = 0;
      for (int k = 0; k < 3; ++k) d = std::max(d, std::fabs(double(c[k]) - none[k]));
      nearest = std::min(nearest, d);
    }
    EXPECT_GT(nearest * 255, 60) << int(map);
  }
  // The grey map in both spellings (the colour names have both; `gray` was refused).
  for (const char* name : {"grey", "gray"})
    EXPECT_EQ(parse({"color_by", "scalar", name, "0", "1"}).appearance.colormap, Colormap::grey);
}

TEST(Settings, FramingKeywords) {
  EXPECT_EQ(parse({}).view.framing, Framing::zoom);
  for (const char* fit : {"fit", "auto"}) {
    Settings s = parse({"zoom", fit});
    EXPECT_EQ(s.view.framing, Framing::fit);
    EXPECT_FALSE(s.view.follow);
  }
  Settings s = parse({"zoom", "fit", "follow", "size", "64", "64"});
  EXPECT_EQ(s.view.framing, Framing::fit);
  EXPECT_TRUE(s.view.follow);
  EXPECT_EQ(s.width, 64);
  s = parse({"zoom", "box", "follow"});
  EXPECT_EQ(s.view.framing, Framing::box);
  EXPECT_TRUE(s.view.follow);
  // A later number goes back to dump image's scale, kept from the first frame.
  s = parse({"zoom", "fit", "follow", "zoom", "2"});
  EXPECT_EQ(s.view.framing, Framing::zoom);
  EXPECT_FALSE(s.view.follow);
  EXPECT_EQ(s.view.zoom, 2);
  // `center d` follows the box, as in dump image.
  EXPECT_FALSE(parse({"center", "s", "0.5", "0.5", "0.5"}).view.center_follows);
  EXPECT_TRUE(parse({"center", "d", "0.5", "0.5", "0.5"}).view.center_follows);
  EXPECT_EQ(error_of({"zoom", "fits"}),
            "keyword 'zoom' takes a factor, fit, auto or box, got 'fits'; did you mean 'fit'?");
}

TEST(Settings, AxesAsDumpImageSpellsThem) {
  Settings s = parse({"axes", "yes", "0.5", "0.05"});
  EXPECT_TRUE(s.style.axes);
  EXPECT_EQ(s.style.axes_length, 0.5);
  EXPECT_EQ(s.style.axes_diameter, 0.05);
  s = parse({"axes", "no", "0.0", "0.0"});  // as the granregion decks write it
  EXPECT_FALSE(s.style.axes);
  s = parse({"axes", "yes"});
  EXPECT_EQ(s.style.axes_length, 0.8);
  EXPECT_NE(error_of({"axes", "yes", "0.5"}).find("needs the axes diameter"), std::string::npos);
  EXPECT_NE(error_of({"axes", "maybe"}).find("takes yes or no"), std::string::npos);
}

TEST(Settings, ExplicitCamera) {
  Settings s = parse(
      {"camera", "1", "2", "3", "look_at", "0", "0", "0", "up", "0", "0", "1", "ortho", "25"});
  EXPECT_TRUE(s.view.explicit_camera);
  EXPECT_EQ(s.view.position[2], 3);
  EXPECT_EQ(s.view.ortho_width, 25);
  EXPECT_NE(error_of({"camera", "1", "2", "3", "lookat"}).find("expected 'look_at'"),
            std::string::npos);
}

TEST(Settings, UnknownKeywordSuggestsTheNearestOne) {
  EXPECT_EQ(error_of({"zom", "2"}), "unknown keyword 'zom'; did you mean 'zoom'?");
  EXPECT_NE(error_of({"backgrund", "red"}).find("did you mean 'background'"), std::string::npos);
  EXPECT_EQ(error_of({"qqqqqqqq"}), "unknown keyword 'qqqqqqqq'");
}

TEST(Settings, ValuesAreRangeChecked) {
  EXPECT_NE(error_of({"size", "100000", "100000"}).find("outside 1..16384"), std::string::npos);
  EXPECT_NE(error_of({"size", "640"}).find("needs the height"), std::string::npos);
  EXPECT_NE(error_of({"zoom", "abc"}).find("must be a number, got 'abc'"), std::string::npos);
  EXPECT_NE(error_of({"zoom", "0"}).find("outside"), std::string::npos);
  EXPECT_NE(error_of({"zoom", "nan"}).find("must be a number"), std::string::npos);
  EXPECT_NE(error_of({"up", "0", "0", "0"}).find("must not be zero"), std::string::npos);
  EXPECT_NE(error_of({"box", "maybe"}).find("yes or no"), std::string::npos);
  EXPECT_NE(error_of({"color", "1", "redd"}).find("did you mean 'red'"), std::string::npos);
  EXPECT_NE(error_of({"color", "0", "red"}).find("atom type '0'"), std::string::npos);
  EXPECT_NE(error_of({"projection", "fisheye"}).find("ortho or persp"), std::string::npos);
  EXPECT_NE(error_of({"compression", "13"}).find("outside 0..12"), std::string::npos);
  EXPECT_EQ(parse({"compression", "0"}).compression, 0);
  EXPECT_EQ(Settings{}.compression, 1);
}

TEST(Settings, OutputPatternNeedsOneStarAndAKnownFormat) {
  EXPECT_NE(error_of({"output", "img.png"}).find("exactly one '*'"), std::string::npos);
  EXPECT_NE(error_of({"output", "a*b*.png"}).find("exactly one '*'"), std::string::npos);
  EXPECT_NE(error_of({"output", "img.*.xyz123"}).find("no image format"), std::string::npos);
  EXPECT_EQ(output_name("run/img.*.png", 4200), "run/img.000004200.png");
  // A printf directive in the pattern is text, never a format string.
  EXPECT_EQ(output_name("%n%s.*.png", 1), "%n%s.000000001.png");
}

TEST(Settings, ViewsNameCamerasAndEndAtTheNextKeyword) {
  // As on a LAMMPS fix line: the list stops at `size`.
  Settings s = parse({"views", "front", "90", "0", "top", "0", "0", "size", "64", "32"});
  ASSERT_EQ(s.views.size(), 2u);
  EXPECT_EQ(s.width, 64);
  std::vector<NamedView> v = frame_views(s);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].name, "front");
  EXPECT_EQ(v[0].view.theta, 90);
  EXPECT_EQ(v[0].view.phi, 0);
  EXPECT_EQ(v[1].name, "top");
  EXPECT_EQ(v[1].view.theta, 0);
  // Each view keeps the other camera settings.
  EXPECT_EQ(v[1].view.zoom, s.view.zoom);
  EXPECT_EQ(output_name("f/melt.*.png", 100, "front"), "f/melt.front.000000100.png");
  EXPECT_EQ(output_name("f/*.png", 100, "top"), "f/top.000000100.png");
  // Without `views`, the one unnamed camera of `view`.
  std::vector<NamedView> one = frame_views(parse({"view", "10", "20"}));
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].name, "");
  EXPECT_EQ(one[0].view.theta, 10);
}

TEST(Settings, AnOrbitTurnsTheViewAboutUp) {
  std::vector<NamedView> v = frame_views(parse({"view", "90", "0", "views", "orbit", "4"}));
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0].name, "orbit00");
  EXPECT_EQ(v[3].name, "orbit03");
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(v[k].view.theta, 90, 1e-9);
    EXPECT_NEAR(std::remainder(v[k].view.phi - 90 * k, 360), 0, 1e-9) << k;
  }
  // About y, from the direction +z: the camera runs through +x, -z, -x (theta 90, 180, 90).
  std::vector<NamedView> y =
      frame_views(parse({"up", "0", "1", "0", "view", "0", "0", "views", "orbit", "4"}));
  EXPECT_NEAR(y[1].view.theta, 90, 1e-9);
  EXPECT_NEAR(y[1].view.phi, 0, 1e-9);
  EXPECT_NEAR(y[2].view.theta, 180, 1e-9);
  EXPECT_NEAR(std::abs(y[3].view.phi), 180, 1e-9);
  // Twelve views are named orbit00..orbit11; 120 views orbit000..orbit119.
  EXPECT_EQ(frame_views(parse({"views", "orbit", "12"}))[11].name, "orbit11");
  EXPECT_EQ(frame_views(parse({"views", "orbit", "120"}))[7].name, "orbit007");
}

TEST(Settings, BadViewsSayWhatToWrite) {
  EXPECT_NE(error_of({"views"}).find("needs NAME THETA PHI or orbit K"), std::string::npos);
  EXPECT_NE(error_of({"views", "front", "90"}).find("needs phi"), std::string::npos);
  EXPECT_NE(error_of({"views", "front", "90", "x"}).find("must be a number, got 'x'"),
            std::string::npos);
  EXPECT_NE(error_of({"views", "a.b", "0", "0"}).find("'a.b' is not a view name"),
            std::string::npos);
  EXPECT_NE(error_of({"views", "9a", "0", "0"}).find("not a view name"), std::string::npos);
  EXPECT_NE(error_of({"views", "orbit", "1"}).find("outside 2..360"), std::string::npos);
  EXPECT_NE(error_of({"views", "a", "0", "0", "a", "90", "0"}).find("two views are named 'a'"),
            std::string::npos);
  EXPECT_NE(error_of({"camera", "0", "0", "9", "look_at", "0", "0", "0", "up", "0", "1", "0", "fov",
                      "30", "views", "orbit", "4"})
                .find("cannot be used with `camera`"),
            std::string::npos);
}

TEST(Settings, MovieAndOutputNone) {
  Settings s = parse({"movie", "run.mp4", "fps", "12", "output", "none"});
  EXPECT_EQ(s.movie, "run.mp4");
  EXPECT_EQ(s.movie_fps, 12);
  EXPECT_FALSE(s.write_images);
  s = parse({"views", "a", "0", "0", "b", "90", "0", "movie", "m.mp4", "fps", "24", "view", "b"});
  EXPECT_EQ(s.movie_view, "b");
  EXPECT_TRUE(s.write_images);
  EXPECT_NE(error_of({"movie", "m.mp4", "24"}).find("movie FILE fps N"), std::string::npos);
  EXPECT_NE(error_of({"movie", "m.mp4", "fps", "0"}).find("outside 1..1000"), std::string::npos);
  EXPECT_NE(error_of({"movie", "m.mp4", "fps", "24", "view", "side"}).find("no view named 'side'"),
            std::string::npos);
  EXPECT_NE(error_of({"output", "none"}).find("add `movie FILE fps N`"), std::string::npos);
}

// What passes the settings must give a camera for every frame: a camera that make_camera would
// refuse is refused here, with what to write instead.
TEST(Settings, CamerasThatCannotBeMadeAreRefusedAtSetUp) {
  const std::vector<std::vector<std::string>> refused = {
      {"camera", "1", "2", "3", "look_at", "1", "2", "3", "up", "0", "0", "1", "fov", "30"},
      {"camera", "0", "0", "5", "look_at", "0", "0", "0", "up", "0", "0", "-3", "fov", "30"},
      {"camera", "0", "0", "5", "look_at", "0", "0", "0", "up", "0", "0", "0", "ortho", "4"},
      {"camera", "0", "0", "5", "look_at", "0", "0", "0", "up", "1e-300", "0", "0", "fov", "30"},
      {"camera", "0", "0", "1e-300", "look_at", "0", "0", "0", "up", "0", "1", "0", "fov", "30"},
      {"up", "1e-300", "0", "0"},
      {"up", "1e-200", "1e-200", "1e-200", "views", "orbit", "4"},
      {"camera", "5", "0", "0", "look_at", "0", "0", "0", "up", "0", "0", "1", "fov", "30", "up",
       "-2", "0", "0"}};
  for (const auto& words : refused) {
    const std::string e = error_of(words);
    EXPECT_TRUE(e.find("instead") != std::string::npos ||
                e.find("move the camera") != std::string::npos)
        << words[0] << " " << words[4] << ": " << e;
  }
  // Nearly along the line of sight is still a direction; `view` along up is nudged, not refused.
  EXPECT_EQ(error_of({"camera", "0", "0", "5", "look_at", "0", "0", "0", "up", "0", "1e-3", "1",
                      "fov", "30"}),
            "");
  EXPECT_EQ(error_of({"view", "0", "0", "up", "0", "0", "1e-8"}), "");
}

TEST(Settings, FileNamesHoldNoControlCharactersAndTheMovieIsNoOption) {
  EXPECT_EQ(error_of({"output", "a\nb.*.png"}),
            "keyword 'output': the file name holds a control character (byte 10); write it "
            "without one");
  EXPECT_NE(error_of({"log", "x\x7f"}).find("control character (byte 127)"), std::string::npos);
  EXPECT_NE(error_of({"movie", "m\r.mp4", "fps", "2"}).find("byte 13"), std::string::npos);
  EXPECT_NE(error_of({"output", ""}).find("got an empty word"), std::string::npos);
  EXPECT_EQ(error_of({"movie", "-x.mp4", "fps", "24"}),
            "keyword 'movie': the file name '-x.mp4' starts with '-', which ffmpeg would take as "
            "an option; write ./-x.mp4");
  EXPECT_EQ(parse({"movie", "./-x.mp4", "fps", "24"}).movie, "./-x.mp4");
}

// A pattern that is not UTF-8 wrote a manifest whose "file" entries held U+FFFD in its place:
// names of no file. Refused at set-up, as is such a movie; UTF-8 names stay as they are.
TEST(Settings, OutputAndMovieNamesAreUtf8) {
  EXPECT_EQ(error_of({"output", "d/\xe9.*.png"}),
            "keyword 'output': the file name is not UTF-8 (byte 0xE9 after 'd/'), and the "
            "manifest and the viewer page name files in UTF-8; give a UTF-8 name");
  EXPECT_NE(error_of({"movie", "\xff.mp4", "fps", "24"}).find("(byte 0xFF at its start)"),
            std::string::npos);
  EXPECT_NE(error_of({"output", "f\xc3.*.png"}).find("not UTF-8"), std::string::npos);  // cut
  EXPECT_NE(error_of({"output", "\xc0\xaf.*.png"}).find("not UTF-8"), std::string::npos);
  EXPECT_EQ(parse({"output", "d/\xc3\xa9t\xc3\xa9.*.png"}).output, "d/\xc3\xa9t\xc3\xa9.*.png");
  EXPECT_EQ(parse({"movie", "\xe6\x98\xa0.mp4", "fps", "24"}).movie, "\xe6\x98\xa0.mp4");
}

}  // namespace
}  // namespace osao

namespace osao {
namespace {

// Issue 14: what `dump image` users type.
TEST(Settings, DumpImageKeywordsReadAsOsaos) {
  Settings e = parse({"element", "Cu", "O", "size", "64", "64"});
  ASSERT_GE(e.appearance.type_color.size(), 3u);
  EXPECT_NEAR(e.appearance.type_color[1][0], 200 / 255.0, 1e-6);  // copper
  EXPECT_NEAR(e.appearance.type_radius[2], 0.33f, 1e-6);          // O: diameter 0.66
  EXPECT_EQ(e.width, 64);
  EXPECT_EQ(e.highest_type, 2);
  EXPECT_EQ(e.highest_type_at, "keyword 'element'");
  EXPECT_EQ(error_of({"element", "Cx"}),
            "keyword 'element': unknown element 'Cx' (symbols like C, Fe, Cu); did you mean 'C'?");
  // Symbols in any case, as the one element they name ("element c o h" was refused with "did
  // you mean 'H'?", CL with 'C'); a two-letter one read so is said.
  Settings lower = parse({"element", "c", "CL", "h", "size", "64", "64"});
  Settings table = parse({"element", "C", "Cl", "H", "size", "64", "64"});
  EXPECT_EQ(lower.appearance.type_color, table.appearance.type_color);
  EXPECT_EQ(lower.appearance.type_radius, table.appearance.type_radius);
  ASSERT_FALSE(lower.notes.empty());
  EXPECT_NE(lower.notes.back().find("element: read CL as Cl"), std::string::npos)
      << lower.notes.back();
  // The lanthanides and actinides too (gadolinium oxides, thorium, plutonium fuels).
  Settings f = parse({"element", "Gd", "Pu", "O"});
  EXPECT_NEAR(f.appearance.type_color[1][0], 0x45 / 255.0, 1e-6);
  EXPECT_NEAR(f.appearance.type_radius[1], 0.98f, 1e-6);  // Gd: diameter 1.96
  EXPECT_NEAR(f.appearance.type_radius[2], 0.935f, 1e-6);
  // The table runs by atomic number without a gap (the Python bridges' types are its places).
  const std::vector<std::string>& symbols = element_symbols();
  ASSERT_EQ(symbols.size(), 95u);
  EXPECT_EQ(symbols[0], "H");
  EXPECT_EQ(symbols[63], "Gd");
  EXPECT_EQ(symbols[71], "Hf");
  EXPECT_EQ(symbols[91], "U");
  EXPECT_EQ(symbols[94], "Am");
  // adiam D alone sizes every type, as dump image's adiam.
  Settings a = parse({"adiam", "3", "size", "8", "8"});
  EXPECT_FLOAT_EQ(a.appearance.type_radius[1], 1.5f);
  EXPECT_FLOAT_EQ(a.appearance.type_radius[1000], 1.5f);
  EXPECT_EQ(a.highest_type, 0);  // no type named by number
  EXPECT_FLOAT_EQ(parse({"adiam", "2", "3"}).appearance.type_radius[2], 1.5f);
  Settings off = parse({"ssao", "no"});
  EXPECT_EQ(off.style.ao, AoMode::off);
  ASSERT_EQ(off.notes.size(), 1u);
  EXPECT_EQ(parse({"ssao", "yes", "4539", "0.6"}).style.ao, AoMode::vertex_cones);
  EXPECT_EQ(output_name("f/m.*.png", 25, "", parse({"pad", "4"}).pad), "f/m.0025.png");
  EXPECT_EQ(output_name("f/m.*.png", 25, "", 0), "f/m.25.png");
  EXPECT_EQ(parse({"backcolor", "white"}).style.background, (Rgb{1, 1, 1}));
  // dump_modify acolor * red/blue: the types cycle through the colours.
  Settings cycle = parse({"acolor", "1*3", "red/blue"});
  EXPECT_EQ(cycle.appearance.type_color[1], (Rgb{1, 0, 0}));
  EXPECT_EQ(cycle.appearance.type_color[2], (Rgb{0, 0, 1}));
  EXPECT_EQ(cycle.appearance.type_color[3], (Rgb{1, 0, 0}));
  EXPECT_NE(error_of({"acolor", "*", "red/blu"}).find("unknown colour 'blu' in 'red/blu'"),
            std::string::npos);
}

TEST(Settings, DumpImageKeywordsWithoutAMeaningSayWhatToWrite) {
  // A typo after a one-value adiam is named as the typo it is, not as a bad atom type.
  EXPECT_EQ(error_of({"zoom", "1.8", "adiam", "1.0", "zom", "2"}),
            "unknown keyword 'zom'; did you mean 'zoom'?");
  EXPECT_NO_THROW(parse({"adiam", "2*3", "1.5", "zoom", "2"}));
  // dump image's positional arguments pasted: what they are here.
  EXPECT_NE(error_of({"v_p", "type"})
                .find("unknown keyword 'v_p': dump image's colour and "
                      "diameter arguments are keywords here: color_by v_p"),
            std::string::npos)
      << error_of({"v_p", "type"});
  const Settings automatic = parse({"color_by", "scalar", "grey", "auto"});  // range found later
  EXPECT_TRUE(automatic.appearance.scalar_auto);
  EXPECT_TRUE(automatic.appearance.color_by_scalar);
  EXPECT_EQ(error_of({"framerate", "24"}),
            "keyword 'framerate' (dump image) is not supported by osao: write movie FILE fps N");
  EXPECT_NO_THROW(parse({"bond", "none", "subbox", "no", "atom", "yes"}));
  // dump image's bond words, with their meaning.
  const Settings atom = parse({"bond", "atom", "0.4"});
  EXPECT_TRUE(atom.appearance.bonds.draw);
  EXPECT_FALSE(atom.appearance.bonds.by_type);
  EXPECT_DOUBLE_EQ(atom.appearance.bonds.diameter, 0.4);
  const Settings typed = parse({"bond", "type", "type", "bcolor", "2", "red", "bdiam", "*", "0.2"});
  EXPECT_TRUE(typed.appearance.bonds.by_type);
  EXPECT_EQ(typed.appearance.bonds.width, BondLooks::Width::type);
  ASSERT_GE(typed.appearance.bonds.type_color.size(), 3u);
  EXPECT_EQ(typed.appearance.bonds.type_color[2], (Rgb{1, 0, 0}));
  EXPECT_FALSE(parse({"bond", "atom", "none"}).appearance.bonds.draw);
  EXPECT_EQ(parse({"bond", "atom", "atom"}).appearance.bonds.width, BondLooks::Width::atom);
  EXPECT_EQ(error_of({"bond", "atom"}),
            "keyword 'bond atom' needs a width after it: a diameter, atom or type (bond atom 0.5)");
  EXPECT_NE(error_of({"bond", "thick", "0.5"}).find("keyword 'bond' takes atom, type or none"),
            std::string::npos)
      << error_of({"bond", "thick", "0.5"});
  EXPECT_NE(error_of({"bcolor", "0", "red"}).find("bond type '0' must be 1..1000"),
            std::string::npos)
      << error_of({"bcolor", "0", "red"});
  EXPECT_NE(error_of({"bond", "atom", "-1"}).find("is outside"), std::string::npos);
  EXPECT_EQ(error_of({"view", "v_theta", "30"}),
            "keyword 'view': theta (degrees) must be a number, got 'v_theta' (osao takes numbers; "
            "a LAMMPS variable is not evaluated)");
  EXPECT_NE(error_of({"color", "orange2", "1", "0.5", "0"}).find("defines a colour name"),
            std::string::npos);
}

TEST(Settings, KeepWhatTheHostChecks) {
  Settings s = parse({"every", "25", "view", "0", "0", "adiam", "2", "3", "color", "4*", "red"});
  EXPECT_EQ(s.every, 25);
  EXPECT_EQ(s.view.theta, 0);
  EXPECT_EQ(s.view.phi, 0);
  ASSERT_EQ(s.appearance.type_radius.size(), 3u);
  EXPECT_EQ(s.appearance.type_radius[1], 0.f);
  EXPECT_EQ(s.appearance.type_radius[2], 1.5f);
  EXPECT_EQ(s.highest_type, 2);  // 4* names no upper type
  EXPECT_EQ(s.highest_type_at, "keyword 'adiam'");
  EXPECT_TRUE(parse({"size", "8", "8"}).appearance.type_radius.empty());
  EXPECT_TRUE(parse({"schedule", "caller"}).caller_schedule);
}

}  // namespace
}  // namespace osao

// The topic tables (config/keywords_*.cpp) share no keyword, so that assembling them loses none,
// and every keyword of each is one apply_settings knows.
TEST(Settings, TopicTablesShareNoKeyword) {
  std::set<std::string> seen;
  size_t entries = 0;
  for (const osao::KeywordTable* table :
       {&osao::view_keywords(), &osao::style_keywords(), &osao::ao_keywords(),
        &osao::output_keywords(), &osao::run_keywords(), &osao::annotation_keywords(),
        &osao::dump_image_keywords()})
    for (const auto& [keyword, handler] : *table) {
      ++entries;
      seen.insert(keyword);
      EXPECT_TRUE(osao::is_setting_keyword(keyword)) << keyword;
    }
  EXPECT_EQ(seen.size(), entries);
  EXPECT_EQ(seen.size() + osao::keyword_aliases().size(), osao::setting_keywords().size());
}
