// Labels, the legend and the scale bar: the label text's fields and formats, glyphs where
// FreeType puts them at two sizes, the legend's colours the map's, a label that follows a
// host's value from frame to frame.
#include <gtest/gtest.h>

#include <ft2build.h>
#include FT_FREETYPE_H

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "config/deck.h"
#include "config/label_text.h"
#include "config/settings.h"
#include "frame/annotations.h"
#include "frame/pipeline.h"
#include "osao/osao_query.h"
#include "palette.h"
#include "test_util.h"
#include "text.h"

namespace osao {
namespace {

TEST(LabelText, FieldsAndFormats) {
  const std::map<std::string, double> values = {{"temp", 1.23456}};
  EXPECT_EQ(format_label("step {step}", 1234567890123LL, 0, values), "step 1234567890123");
  EXPECT_EQ(format_label("t = {time:%.2f} ps", 0, 3.14159, values), "t = 3.14 ps");
  EXPECT_EQ(format_label("{step:%08d}", 42, 0, values), "00000042");
  EXPECT_EQ(format_label("T {v_temp:%.3g}, P {v_press}", 0, 0, values), "T 1.23, P ?");
  EXPECT_EQ(format_label("{time}", 0, std::nan(""), values), "?");  // osao-render: no time
  // %d of a value beyond a long long: the number, not -9223372036854775808.
  EXPECT_EQ(format_label("x={v_x:%d}", 0, 0, {{"x", 1e300}}), "x=1e+300");
  EXPECT_EQ(format_label("x={v_x:%d}", 0, 0, {{"x", -2.6}}), "x=-3");
  EXPECT_EQ(label_problem("t = {time:%.2f} {step} {v_x:%e}"), "");
  // UTF-8 is drawn; what is not (LAMMPS's input lines lose each non-ASCII character's first
  // byte) is refused, saying where and what to do, not drawn as boxes.
  EXPECT_EQ(label_problem("\xc3\x85ngstr\xc3\xb6m, \xce\xb1 \xe2\x86\x92 \xe2\x89\x88"), "");
  EXPECT_NE(label_problem("5 \x85ngstr\xb6m")
                .find("the text is not UTF-8 (byte 0x85 after '5 '): LAMMPS alters the non-ASCII "
                      "characters of its input lines before fix osao reads them; put the text in "
                      "a deck file"),
            std::string::npos)
      << label_problem("5 \x85ngstr\xb6m");
  EXPECT_NE(label_problem("{time:%s}").find("not one printf conversion"), std::string::npos);
  EXPECT_NE(label_problem("{time:%.2f%n}").find("not one printf conversion"), std::string::npos);
  EXPECT_NE(label_problem("{time:.2f}").find("must start with %"), std::string::npos);
  // printf would pad or compute every digit asked for: 10 GB and 30 s a frame for this one.
  EXPECT_NE(label_problem("{time:%.2147483647f}").find("width or precision over 99"),
            std::string::npos);
  EXPECT_NE(label_problem("{v_x:%2147483647e}").find("width or precision over 99"),
            std::string::npos);
  EXPECT_NE(label_problem("{step:%0100d}").find("width or precision over 99"), std::string::npos);
  EXPECT_EQ(label_problem("{time:%99.99f}"), "");
  EXPECT_NE(label_problem("{temp}").find("unknown field {temp}"), std::string::npos);
  EXPECT_NE(label_problem("{step").find("without its '}'"), std::string::npos);
  EXPECT_NE(label_problem("a } b").find("without its '{'"), std::string::npos);
  EXPECT_EQ(label_values("{v_b} {v_a} {v_b:%g} {step}"), (std::set<std::string>{"a", "b"}));
}

// `{{` and `}}` are literal braces, as in Python's format strings; a single one is refused
// saying so ("{{step}}" was "unknown field {{step}", "{111} facets" impossible).
TEST(LabelText, DoubledBracesAreLiteral) {
  const std::map<std::string, double> values = {{"a", 2}};
  EXPECT_EQ(label_problem("{{step}}"), "");
  EXPECT_EQ(format_label("{{step}}", 5, 0, values), "{step}");
  EXPECT_EQ(format_label("{{111}} facets", 5, 0, values), "{111} facets");
  EXPECT_EQ(format_label("{{{step}}} {v_a:%.1f}}}", 5, 0, values), "{5} 2.0}");
  EXPECT_EQ(label_values("{{v_b}} {v_a}"), (std::set<std::string>{"a"}));
  EXPECT_NE(label_problem("{111} facets").find("{{ and }} for literal braces"), std::string::npos);
  EXPECT_NE(label_problem("{{step}").find("write }} for a literal '}'"), std::string::npos);
  EXPECT_NE(label_problem("a { b").find("write {{ for a literal '{'"), std::string::npos);
}

// A FIFO as the font held set-up for ever (FreeType opens it blocking); a device, a directory
// or a socket (whose open fails: it was said as a font that cannot be read) is refused with
// the same words, naming what it is.
TEST(Text, AFontThatIsNoRegularFileIsRefusedWithoutWaiting) {
  const std::string fifo = ::testing::TempDir() + "osao_font_fifo";
  const std::string socket = ::testing::TempDir() + "osao_font_socket";
  ::unlink(fifo.c_str());
  ::unlink(socket.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const test::PlantedSocket listener(socket);
  ASSERT_TRUE(listener.bound);
  const std::pair<std::string, const char*> cases[] = {{fifo, "is a FIFO (named pipe)"},
                                                       {"/dev/zero", "is a character device"},
                                                       {"/tmp", "is a directory"},
                                                       {socket, "is a socket"}};
  for (const auto& [font, kind] : cases) {
    try {
      TextRenderer text(font);
      ADD_FAILURE() << font << " was taken as a font";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(std::string(kind) + ", not a regular file"),
                std::string::npos)
          << e.what();
    }
  }
  ::unlink(fifo.c_str());
  ::unlink(socket.c_str());
}

// Each glyph of a string drawn by TextRenderer is FreeType's own bitmap of it, at its pen
// position, at a small and a large size: the text is what the font says, sharp at both.
TEST(Text, GlyphsAreTheFontsAtTwoSizes) {
  FT_Library library;
  FT_Face face;
  ASSERT_EQ(FT_Init_FreeType(&library), 0);
  ASSERT_EQ(FT_New_Face(library, default_font_file(), 0, &face), 0) << default_font_file();
  TextRenderer text(default_font_file());
  const std::string s = "osao 0123456789 step";
  for (int pixels : {12, 40}) {
    FrameImage im;
    im.width = 40 * pixels, im.height = 3 * pixels;
    im.rgba.assign(4 * size_t(im.width) * im.height, 0);
    text.draw(im, s, pixels, 5, 5, {1, 1, 1});
    FT_Set_Pixel_Sizes(face, 0, FT_UInt(pixels));
    const int baseline = 5 + int(face->size->metrics.ascender >> 6);
    int pen = 5, checked = 0, wrong = 0;
    for (char ch : s) {
      ASSERT_EQ(FT_Load_Char(face, FT_ULong(ch), FT_LOAD_RENDER), 0);
      const FT_Bitmap& b = face->glyph->bitmap;
      for (unsigned r = 0; r < b.rows; ++r)
        for (unsigned c = 0; c < b.width; ++c) {
          const int x = pen + face->glyph->bitmap_left + int(c);
          const int y = baseline - face->glyph->bitmap_top + int(r);
          const int want = b.buffer[r * b.pitch + c];
          wrong += std::abs(int(test::pixel(im, x, y)[0]) - want) > 1;
          ++checked;
        }
      pen += int(face->glyph->advance.x >> 6);
    }
    EXPECT_GT(checked, 20 * pixels);
    EXPECT_EQ(wrong, 0) << pixels << " pixels";
    EXPECT_EQ(text.measure(s, pixels).width, pen - 5);
    write_image(test::output_path("text_" + std::to_string(pixels) + ".png"), im);
  }
  FT_Done_Face(face);
  FT_Done_FreeType(library);
}

// Two frames through the C API: one particle coloured by its scalar, the legend, and a label of
// a value the host sets.
struct Annotated {
  std::vector<uint8_t> first, second;
  size_t channels = 0;
};

// `name`: the test's own directory (ctest -j runs the tests side by side).
Annotated annotated_frames(const std::string& name, const std::string& extra) {
  const auto dir = test::fresh_dir(name);
  std::vector<double> xyz = {5, 5, 5}, scalar = {0.5};
  std::vector<int32_t> type = {1};
  osao_particles p = test::particles_of(xyz, type);
  p.scalar = scalar.data(), p.scalar_stride = 8;
  osao_box box{{0, 0, 0}, {10, 10, 10}, {0, 0, 0}, {0, 0, 0}};
  const std::string deck =
      "size 200 100 log none every 1 ao off on_error abort color_by scalar viridis 0 1 " + extra +
      "\noutput " + (dir / "f").string() + ".*.png\n";
  osao_context* c = nullptr;
  EXPECT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK)
      << osao_last_error(nullptr);
  Annotated a;
  if (!c) return a;
  EXPECT_EQ(std::string(osao_setting_label_values(c)),
            extra.find("v_e") != std::string::npos ? "e" : "");
  for (int step = 0; step < 2; ++step) {
    osao_set_value(c, "e", step ? -2.5 : 1.25);
    EXPECT_EQ(osao_execute(c, step, 0, &p, &box), OSAO_OK) << osao_last_error(c);
  }
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  a.first = test::pixels(dir / "f.000000000.png");
  a.second = test::pixels(dir / "f.000000001.png");
  a.channels = a.first.size() / (200 * 100);
  return a;
}

TEST(Annotations, TheLegendShowsTheMapsColours) {
  const Annotated a = annotated_frames("annotations_legend", "legend yes");
  ASSERT_GE(a.channels, 3u);
  // The bar: at the right, 40 % of the height, centred; its middle column.
  const int margin = 4, bar_w = std::max(4, 8 * 2 / 3), bar_h = 40, y0 = 30;
  const int x = 200 - margin - bar_w / 2 - 1;
  int checked = 0;
  for (int k = 1; k < bar_h - 1; k += 6) {
    const Rgb want = colormap_color(Colormap::viridis, 1.0f - float(k) / float(bar_h - 1));
    const uint8_t* got = &a.first[(size_t(y0 + k) * 200 + x) * a.channels];
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(got[ch], want[ch] * 255, 1.5) << k;
    ++checked;
  }
  EXPECT_GE(checked, 6);
}

TEST(Annotations, ALabelFollowsTheHostsValue) {
  const Annotated with = annotated_frames("annotations_label", "label \"E = {v_e:%.2f}\"");
  ASSERT_FALSE(with.first.empty());
  // The top-left corner holds the text: it differs between the frames (1.25, -2.50); the rest of
  // the picture (the particle) does not.
  size_t corner = 0, elsewhere = 0;
  for (size_t y = 0; y < 100; ++y)
    for (size_t x = 0; x < 200; ++x)
      for (size_t ch = 0; ch < 3; ++ch) {
        const size_t i = (y * 200 + x) * with.channels + ch;
        const bool differs = with.first[i] != with.second[i];
        (y < 20 && x < 100 ? corner : elsewhere) += differs;
      }
  EXPECT_GT(corner, 20u);
  EXPECT_EQ(elsewhere, 0u);
}

// The separate bands of rows holding ink (white on black) in columns [x0, x1), rows [y0, y1):
// two texts drawn over each other make one band, two apart two.
int ink_bands(const FrameImage& im, int x0, int x1, int y0, int y1) {
  int bands = 0;
  bool in_band = false;
  for (int y = y0; y < y1; ++y) {
    bool ink = false;
    for (int x = x0; x < x1 && !ink; ++x) ink = im.rgba[4 * (size_t(y) * im.width + x)] > 40;
    bands += ink && !in_band;
    in_band = ink;
  }
  return bands;
}

FrameImage black(int width, int height) {
  FrameImage im;
  im.width = width, im.height = height;
  im.rgba.assign(4 * size_t(width) * height, 0);
  for (size_t i = 3; i < im.rgba.size(); i += 4) im.rgba[i] = 255;
  return im;
}

// Nothing is drawn over anything else: the legend's name stands apart from its top value, a
// label at the top left moves below a wide one at the top, and one at the bottom left above
// the scale bar. What cannot be drawn (a scale bar longer than the picture, a label past its
// edge) is said once.
TEST(Annotations, NoTextIsDrawnOverAnother) {
  Settings s;
  s.color_by = "c_pe";
  s.legend = true;
  s.scalebar = 2, s.scalebar_unit = "nm";
  LabelSpec wide, corner, bottom;
  wide.text = "a centred title at the top that is long", wide.corner = "top";
  corner.text = "step {step} at the top left", corner.corner = "top_left";
  bottom.text = "a caption", bottom.corner = "bottom_left";
  s.labels = {wide, corner, bottom};
  Appearance look;
  look.color_by_scalar = true, look.scalar_min = -6.5, look.scalar_max = -1.15;
  Annotations a(s);
  FrameImage im = black(480, 360);
  a.draw(im, 100, 0, look, /*pixel_size=*/0.1);
  EXPECT_TRUE(a.take_notes().empty());
  // The legend (margin 7, bar 9 wide): its bar's top is at (360 - 144) / 2; left of the bar and
  // its ticks, between the top labels and that row, the name and the top value's upper half.
  const int bar_top = (360 - 144) / 2, bar_left = 480 - 7 - 9;
  EXPECT_GE(ink_bands(im, 400, bar_left - 4, 50, bar_top + 1), 2);  // the underscore may part
  // The top left: the wide label's line, then the corner label's.
  EXPECT_EQ(ink_bands(im, 0, 240, 0, 100), 2);
  // The bottom left: the caption, the bar's length, the bar.
  EXPECT_EQ(ink_bands(im, 0, 60, 200, 360), 3);
  write_image(test::output_path("annotations_apart.png"), im);

  s.scalebar = 1000;  // 10,000 pixels
  s.labels = {LabelSpec{"far too large", "top_left", 0, 0, 400}};
  Annotations cut(s);
  for (int frame = 0; frame < 2; ++frame) {
    FrameImage again = black(480, 360);
    cut.draw(again, frame, 0, look, 0.1);
    const std::vector<std::string> notes = cut.take_notes();
    if (frame == 1) {
      EXPECT_TRUE(notes.empty()) << "said again";
      continue;
    }
    ASSERT_EQ(notes.size(), 2u);
    EXPECT_NE(notes[0].find("would be 1e+04 pixels long"), std::string::npos) << notes[0];
    EXPECT_NE(notes[0].find("a length from 0.1 to 46.6 nm"), std::string::npos) << notes[0];
    EXPECT_NE(notes[1].find("does not fit the 480 x 360 picture"), std::string::npos) << notes[1];
  }
  // A picture narrower than its margins: no length fits (it said "give it a length from 21.9 to
  // -153 A", a range backwards).
  s.scalebar = 1, s.scalebar_unit = "A";
  s.labels.clear();
  s.legend = false;
  Annotations tiny(s);
  FrameImage one = black(1, 1);
  tiny.draw(one, 0, 0, look, 21.9);
  const std::vector<std::string> notes = tiny.take_notes();
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("this 1 x 1 picture is too small for a scale bar"), std::string::npos)
      << notes[0];
  EXPECT_EQ(notes[0].find("give it a length"), std::string::npos) << notes[0];
}

// A label's {time} where the frame has none (a file that gives no time: osao-render's PDB, .gro
// without t=, plain XYZ) is drawn '?' and said once; it was said nothing.
TEST(Annotations, ATimeTheFrameLacksIsSaidOnce) {
  Settings s;
  s.labels = {LabelSpec{"t = {time:%.2f} ps", "top_left", 0, 0, 0}};
  Annotations a(s);
  std::vector<std::string> first;
  for (int frame = 0; frame < 2; ++frame) {
    FrameImage im = black(200, 100);
    a.draw(im, frame, std::numeric_limits<double>::quiet_NaN(), Appearance(), 0.1);
    std::vector<std::string> notes = a.take_notes();
    if (frame == 0)
      first = notes;
    else
      EXPECT_TRUE(notes.empty()) << "said again";
  }
  ASSERT_EQ(first.size(), 1u);
  EXPECT_NE(first[0].find("the label's {time} is drawn '?': the frame has no time"),
            std::string::npos)
      << first[0];
  Annotations timed(s);
  FrameImage im = black(200, 100);
  timed.draw(im, 0, 2.5, Appearance(), 0.1);
  EXPECT_TRUE(timed.take_notes().empty());
}

// The legend's ticks and the scale bar's length are written in full, alike, with the digits
// that tell them apart (%.3g wrote 1000 as "1e+03", and 1234.5 .. 1237.5 as "1.24e+03" twice).
TEST(Annotations, NumbersAreWrittenInFullAndTellTheTicksApart) {
  using Texts = std::vector<std::string>;
  EXPECT_EQ(number_texts({1000}, 0), Texts{"1000"});
  EXPECT_EQ(number_texts({12.5}, 0), Texts{"12.5"});
  EXPECT_EQ(number_texts({0.1}, 0), Texts{"0.1"});
  EXPECT_EQ(number_texts({250000}, 0), Texts{"250000"});
  EXPECT_EQ(number_texts({1.0 / 3}, 0), Texts{"0.333333"});  // 6 significant digits at most
  EXPECT_EQ(number_texts({1e-30}, 0), Texts{"1e-30"});       // an exponent beyond 1e-4 .. 1e6
  EXPECT_EQ(number_texts({2e7}, 0), Texts{"2e+07"});
  EXPECT_EQ(number_texts({2000, 1000, 0}, 2000), (Texts{"2000", "1000", "0"}));
  EXPECT_EQ(number_texts({1237.5, 1236, 1234.5}, 3), (Texts{"1237.5", "1236.0", "1234.5"}));
  // The middle as precise as the ends (it read "-3.8" between "-1.13" and "-6.47").
  EXPECT_EQ(number_texts({-1.13, -3.8, -6.47}, 5.34), (Texts{"-1.13", "-3.80", "-6.47"}));
  EXPECT_EQ(number_texts({1, 0.5, 0}, 1), (Texts{"1.0", "0.5", "0.0"}));
  EXPECT_EQ(number_texts({3e7, 2e7, 1e7}, 2e7), (Texts{"3e+07", "2e+07", "1e+07"}));
  // Zero beside exponents is 0 (it read "0e+00", "0.0e+00").
  EXPECT_EQ(number_texts({1e6, 5e5, 0}, 1e6), (Texts{"1e+06", "5e+05", "0"}));
  EXPECT_EQ(number_texts({1e-9, 0, -1e-9}, 2e-9), (Texts{"1e-09", "0", "-1e-09"}));
  EXPECT_EQ(number_texts({9e-5, 4.5e-5, 0}, 9e-5), (Texts{"9.0e-05", "4.5e-05", "0"}));
  EXPECT_EQ(number_texts({2e-3, 1e-3 - 1e-4, -2e-4}, 2.2e-3),
            (Texts{"0.0020", "0.0009", "-0.0002"}));
  // Ticks a hundred-millionth apart still differ.
  const Texts close = number_texts({1.00000002, 1.00000001, 1}, 2e-8);
  EXPECT_TRUE(close[0] != close[1] && close[1] != close[2]) << close[0] << " " << close[1];
}

// A label at the bottom that grows into the scale bar moves above it, and stays there when its
// text is short again: it does not jump up and down frame to frame as its digits come and go.
TEST(Annotations, ALabelWhoseTextGrowsAndShrinksMovesOnce) {
  Settings s;
  s.scalebar = 15, s.scalebar_unit = "sigma";
  s.labels = {LabelSpec{"time {time} tau", "bottom", 0, 0, 0}};
  const int width = 480, height = 360, margin = 7, pixels = 14;
  TextRenderer text(default_font_file());
  const int short_w = text.measure("time 1 tau", pixels).width;
  const int long_w = text.measure("time 1234.57 tau", pixels).width;
  const int h = text.measure("t", pixels).ascent + text.measure("t", pixels).descent;
  // The bar ends between the long text's left edge and the short one's.
  const int bar = width / 2 - (short_w + long_w) / 4 - margin;
  Annotations a(s);
  std::vector<bool> at_bottom;
  for (double time : {1.0, 1234.567, 1.0}) {
    FrameImage im = black(width, height);
    a.draw(im, 0, time, Appearance(), 15.0 / bar);
    EXPECT_TRUE(a.take_notes().empty());
    // Ink in the bottom line's rows, in the middle columns (right of the bar).
    at_bottom.push_back(
        ink_bands(im, width / 2 - 20, width / 2 + 20, height - margin - h, height - margin) > 0);
  }
  EXPECT_TRUE(at_bottom[0]) << "the short text should stand at the bottom";
  EXPECT_FALSE(at_bottom[1]) << "the long text should move above the scale bar";
  EXPECT_FALSE(at_bottom[2]) << "the short text again jumped back down";
}

// A label over particles of its own colour stays readable: it is outlined in the contrasting
// colour (white text over white atoms was lost).
TEST(Annotations, ALabelOverItsOwnColourIsOutlined) {
  Settings s;
  s.labels = {LabelSpec{"readable", "top_left", 0, 0, 24}};
  Annotations a(s);
  FrameImage im = black(200, 100);
  for (size_t i = 0; i < im.rgba.size(); ++i) im.rgba[i] = 255;  // white atoms everywhere
  a.draw(im, 0, 0, Appearance(), 0.1);
  size_t dark = 0;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 120; ++x) dark += im.rgba[4 * (size_t(y) * 200 + x)] < 64;
  EXPECT_GT(dark, 150u) << "the white label is not outlined over white";
  write_image(test::output_path("annotations_outlined.png"), im);
}

// The scale bar and its length over particles of its own colour stay readable: both are outlined
// in the contrasting colour, as the labels are (white on white atoms was lost).
TEST(Annotations, TheScaleBarOverItsOwnColourIsOutlined) {
  Settings s;
  s.scalebar = 2, s.scalebar_unit = "sigma";
  Annotations a(s);
  FrameImage im = black(700, 500);
  std::fill(im.rgba.begin(), im.rgba.end(), 255);  // white atoms everywhere
  a.draw(im, 0, 0, Appearance(), 0.01);            // a bar of 200 pixels
  EXPECT_TRUE(a.take_notes().empty());
  // The bottom left (margin 10, text 20 pixels high): the bar in rows 487 to 489, its text
  // above it from row 459.
  size_t text_dark = 0, bar_dark = 0;
  for (int y = 440; y < 500; ++y)
    for (int x = 0; x < 250; ++x) (y < 485 ? text_dark : bar_dark) += test::pixel(im, x, y)[0] < 64;
  EXPECT_GT(text_dark, 100u) << "the scale bar's text is not outlined over white";
  EXPECT_GT(bar_dark, 300u) << "the scale bar is not outlined over white";
  write_image(test::output_path("annotations_scalebar_outlined.png"), im);
}

// Overlays are sized by the picture's shorter side: in a 300 x 1200 picture a label's text is
// 12 pixels high (a 25th of 300), not 48, and the legend keeps to the right edge.
TEST(Annotations, ATallPicturesOverlaysFollowItsWidth) {
  Settings s;
  s.color_by = "c_pe";
  s.legend = true;
  s.labels = {LabelSpec{"Tg", "top_left", 0, 0, 0}};
  Appearance look;
  look.color_by_scalar = true, look.scalar_min = -6.5, look.scalar_max = -1.15;
  Annotations a(s);
  FrameImage im = black(300, 1200);
  a.draw(im, 0, 0, look, 0.1);
  int rows = 0;
  for (int y = 0; y < 100; ++y) rows += ink_bands(im, 0, 100, y, y + 1);
  EXPECT_GE(rows, 8);
  EXPECT_LE(rows, 16) << "the label's text is not 12 pixels high";
  // The legend (its values, the bar, its name) in the rightmost quarter.
  int leftmost = 300;
  for (int y = 200; y < 1000; ++y)
    for (int x = 0; x < 300; ++x)
      if (test::pixel(im, x, y)[0] > 40) leftmost = std::min(leftmost, x);
  EXPECT_GT(leftmost, 225) << "the legend reaches " << 300 - leftmost << " pixels in";
  write_image(test::output_path("annotations_tall.png"), im);
}

// The settings a deck's text gives, or its error's message.
Settings deck_settings(const std::string& text, std::string* error = nullptr) {
  Settings s;
  try {
    apply_settings(tokenize_deck(text, "test.deck"), s);
  } catch (const std::exception& e) {
    if (error) *error = e.what();
  }
  return s;
}

// The leftmost column holding ink (white on black) in rows [y0, y1); the width if none.
int leftmost_ink(const FrameImage& im, int y0, int y1) {
  int leftmost = im.width;
  for (int y = y0; y < y1; ++y)
    for (int x = 0; x < im.width; ++x)
      if (test::pixel(im, x, y)[0] > 40) leftmost = std::min(leftmost, x);
  return leftmost;
}

// `legend yes title "TEXT"` names the legend TEXT instead of the color_by name; `title ""`
// leaves the name out; a title missing or misspelt is refused saying what to write.
TEST(Annotations, TheLegendTakesATitle) {
  std::string error;
  const std::string map = "color_by scalar viridis 0 1 ";  // what a legend shows
  Settings s = deck_settings(map + "legend yes title \"E_pot (eV)\" size 100 80\n", &error);
  EXPECT_EQ(error, "");
  EXPECT_TRUE(s.legend);
  EXPECT_EQ(s.legend_title.value_or("(none)"), "E_pot (eV)");
  EXPECT_EQ(s.width, 100);  // the next keyword is not taken as the title's
  EXPECT_TRUE(deck_settings(map + "legend yes\n").legend);
  EXPECT_FALSE(deck_settings(map + "legend yes\n").legend_title.has_value());
  EXPECT_FALSE(deck_settings("legend no\n").legend);
  deck_settings("legend yes title\n", &error);
  EXPECT_NE(error.find("keyword 'legend' needs the title, in quotes"), std::string::npos) << error;
  deck_settings("legend yes titel E\n", &error);
  EXPECT_NE(error.find("did you mean 'title'"), std::string::npos) << error;
  deck_settings("legend yes title \"a\tb\"\n", &error);
  EXPECT_NE(error.find("the title holds a control character (byte 9)"), std::string::npos) << error;

  // Drawn: the name's line above the bar (480 x 360: the bar's top at row 108) reaches further
  // left for a long title than for "c_pe", and holds nothing for "".
  s = Settings();
  s.color_by = "c_pe";
  s.legend = true;
  Appearance look;
  look.color_by_scalar = true, look.scalar_min = 0, look.scalar_max = 1;
  auto name_left = [&](const std::optional<std::string>& title) {
    s.legend_title = title;
    Annotations a(s);
    FrameImage im = black(480, 360);
    a.draw(im, 0, 0, look, 0.1);
    return leftmost_ink(im, 60, 98);
  };
  const int plain = name_left(std::nullopt), titled = name_left("potential energy (eV)");
  EXPECT_LT(plain, 470);
  EXPECT_LT(titled, plain - 60) << "the title is not drawn";
  EXPECT_EQ(name_left(""), 480) << "title \"\" drew a name";
  // A title wider than the picture is cut, and said once, as a label is (it was cut in silence).
  s.legend_title = "potential energy per atom, averaged over the last hundred steps of the run";
  Annotations wide(s);
  FrameImage small = black(200, 150);
  for (int frame = 0; frame < 2; ++frame) wide.draw(small, frame, 0, look, 0.1);
  const std::vector<std::string> notes = wide.take_notes();
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("the legend's title \"potential energy per atom, averaged over"),
            std::string::npos)
      << notes[0];
}

// A label with no text and a scale bar with no unit are refused at set-up, saying what to give
// (both were accepted, drawing nothing and a bare "5").
TEST(Annotations, AnEmptyLabelOrUnitIsRefused) {
  std::string error;
  deck_settings("label \"\"\n", &error);
  EXPECT_NE(error.find("keyword 'label': the text \"\" is empty and would draw nothing"),
            std::string::npos)
      << error;
  deck_settings("label \"   \" at top\n", &error);
  EXPECT_NE(error.find("is empty and would draw nothing"), std::string::npos) << error;
  deck_settings("scalebar 5 \"\"\n", &error);
  EXPECT_NE(error.find("keyword 'scalebar': the unit \"\" is empty; give the unit's name"),
            std::string::npos)
      << error;
  deck_settings("scalebar 5 \"n\tm\"\n", &error);
  EXPECT_NE(error.find("the unit holds a control character (byte 9)"), std::string::npos) << error;
  error.clear();
  const Settings s = deck_settings("scalebar 5 nm label \" a \"\n", &error);
  EXPECT_EQ(error, "");
  EXPECT_EQ(s.scalebar_unit, "nm");
  ASSERT_EQ(s.labels.size(), 1u);
  EXPECT_EQ(s.labels[0].text, " a ");
}

// In a large picture the legend's ticks are as thick as its values' strokes (they were 1-pixel
// hairlines at 4000 x 3000), and the bar has an outline of the text's colour (grey's black end
// was lost on a black background).
TEST(Annotations, TheLegendsTicksScaleAndItsBarIsOutlined) {
  Settings s;
  s.color_by = "c_pe";
  s.legend = true;
  Appearance look;
  look.color_by_scalar = true, look.scalar_min = 0, look.scalar_max = 1;
  look.colormap = Colormap::grey;
  Annotations a(s);
  FrameImage im = black(1600, 1200);
  a.draw(im, 0, 0, look, 0.1);
  // 1600 x 1200: text 38 pixels high, margin 24; the bar 32 wide at x 1544, rows 360 to 839.
  const int x0 = 1544, y0 = 360, bar_h = 480;
  ASSERT_LT(colormap_color(Colormap::grey, 0)[0], 0.05f);
  int tick_rows = 0;
  for (int y = y0 - 10; y < y0 + 10; ++y) tick_rows += test::pixel(im, x0 - 6, y)[0] > 200;
  EXPECT_GE(tick_rows, 3) << "the top tick is a hairline";
  EXPECT_GT(test::pixel(im, x0 + 16, y0 + bar_h)[0], 200) << "no outline below the black end";
  EXPECT_GT(test::pixel(im, x0 - 1, y0 + bar_h / 4)[0], 200) << "no outline left of the bar";
  EXPECT_GT(test::pixel(im, x0 + 32, y0 + bar_h / 4)[0], 200) << "no outline right of the bar";
  write_image(test::output_path("annotations_legend_large.png"), im);
}

// What two frames drawn by `a` say: the first's notes (the second must say nothing again).
std::vector<std::string> first_of_two_frames_notes(Annotations& a) {
  std::vector<std::string> first;
  for (int frame = 0; frame < 2; ++frame) {
    FrameImage im = black(200, 100);
    a.draw(im, frame, 0, Appearance(), 0.1);
    std::vector<std::string> notes = a.take_notes();
    if (frame == 0)
      first = std::move(notes);
    else
      EXPECT_TRUE(notes.empty()) << "said again: " << notes[0];
  }
  return first;
}

// Characters the font has no glyph for are drawn as its box, and said once with what to do.
TEST(Annotations, CharactersTheFontLacksAreSaidOnce) {
  Settings s;
  s.labels = {LabelSpec{"\xe4\xb8\xad A \xe4\xb8\xad \xc3\xa9", "top_left", 0, 0, 0}};
  Annotations a(s);
  const std::vector<std::string> notes = first_of_two_frames_notes(a);
  ASSERT_EQ(notes.size(), 1u);
  // The CJK character once; A and the accented e are in DejaVu Sans.
  EXPECT_NE(notes[0].find("has no glyph for '\xe4\xb8\xad' and draws a box"), std::string::npos)
      << notes[0];
}

// A label's value the host never set is drawn '?' and said once, naming how each host sets it;
// a value set under the label's spelling with its v_ ("v_e" for {v_e}) is refused, saying the
// name to give.
TEST(Annotations, ALabelValueNeverSetIsSaidOnceAndAVPrefixIsRefused) {
  Settings s;
  s.labels = {LabelSpec{"E = {v_e} T = {v_temp:%.1f}", "top_left", 0, 0, 0}};
  Annotations a(s);
  a.set_value("e", 1.0);
  const std::vector<std::string> notes = first_of_two_frames_notes(a);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("the label's {v_temp} has no value and is drawn '?'"), std::string::npos)
      << notes[0];
  EXPECT_NE(notes[0].find("osao_set_value(context, \"temp\", value)"), std::string::npos)
      << notes[0];

  const auto dir = test::fresh_dir("annotations_v_prefix");
  const std::string deck = "size 64 64 log none label \"E = {v_e}\" on_error abort\noutput " +
                           (dir / "f").string() + ".*.png\n";
  osao_context* c = nullptr;
  ASSERT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK)
      << osao_last_error(nullptr);
  EXPECT_EQ(osao_set_value(c, "v_e", 1.0), OSAO_ERROR_ARGUMENT);
  EXPECT_NE(std::string(osao_last_error(c)).find("give the name without v_, 'e'"),
            std::string::npos)
      << osao_last_error(c);
  EXPECT_EQ(osao_set_value(c, "e", 1.0), OSAO_OK);
  EXPECT_EQ(osao_set_value(c, "v_unused", 1.0), OSAO_OK);  // no label's: kept, unused
  EXPECT_EQ(osao_set_value(c, nullptr, 1.0), OSAO_ERROR_ARGUMENT);
  EXPECT_NE(std::string(osao_last_error(c)).find("the name is NULL"), std::string::npos);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
}

// A frame left with the renderer (`queue 2`) is annotated when it is fetched, at the next step,
// after the host set that step's values: it shows its own step's, as with `queue 0`.
TEST(Annotations, AQueuedFrameShowsItsOwnStepsValues) {
  const test::ScopedEnv gl_passes("OSAO_CPU_PASSES", "no");  // the CPU's are handed over at once
  const std::string label = "label \"E = {v_e:%.2f}\" ";
  const Annotated now = annotated_frames("annotations_queue0", label + "queue 0");
  const Annotated later = annotated_frames("annotations_queue2", label + "queue 2");
  ASSERT_FALSE(now.first.empty());
  EXPECT_TRUE(now.first == later.first) << "step 0 shows another step's value";
  EXPECT_TRUE(now.second == later.second) << "step 1 shows another step's value";
  EXPECT_FALSE(now.first == now.second);
}

// A box filled with particles, seen from above: `zoom box` and `zoom fit` frame it beside the
// legend, the corner labels and the scale bar, which then cover no particle (they were drawn
// over them). `zoom Z` keeps the user's scale, and with no overlay on the picture is as it was.
TEST(Annotations, ZoomBoxAndFitFrameTheParticlesBesideTheOverlays) {
  Box box;
  box.hi = {30, 20, 4};
  box.periodic = {true, true, true};  // no room for what crosses a side
  std::vector<double> xyz, vx;
  for (double x = 0.5; x < 30; x += 1)
    for (double y = 0.5; y < 20; y += 1)
      for (double z = 0.5; z < 4; z += 1) xyz.insert(xyz.end(), {x, y, z}), vx.push_back(x / 30);
  ParticleView view;
  view.count = vx.size();
  view.x = &xyz[0], view.y = &xyz[1], view.z = &xyz[2];
  view.position_stride = 24;
  view.scalar = vx.data(), view.scalar_stride = 8;
  Settings s;
  s.width = 480, s.height = 300;
  s.view.theta = 0, s.view.phi = 0, s.view.up = {0, 1, 0};
  s.style.ao = AoMode::off;
  s.color_by = "vx";
  s.appearance.color_by_scalar = true, s.appearance.scalar_min = 0, s.appearance.scalar_max = 1;
  s.appearance.colormap = Colormap::viridis;
  s.legend = true, s.legend_title = "vx (A/fs)";
  s.scalebar = 5, s.scalebar_unit = "A";
  s.labels = {LabelSpec{"step {step}", "top_left", 0, 0, 0},
              LabelSpec{"a slab seen from above", "top", 0, 0, 0},
              LabelSpec{"osao", "bottom_right", 0, 0, 0}};
  // The picture drawn with room for the overlays left (or not), and what the overlays change.
  struct Drawn {
    FrameImage particles, annotated;
  };
  auto draw = [&](const Settings& settings, bool room) {
    Annotations overlays(settings);
    FramePipeline pipeline(settings);
    if (room) pipeline.leave_room_for(&overlays);
    Drawn d;
    d.particles = pipeline.render(view, &box);
    d.annotated = d.particles;
    overlays.draw(d.annotated, 0, 0, pipeline.appearance(), pipeline.pixel_size());
    return d;
  };
  auto lit = [](const FrameImage& im, size_t i) {
    return im.rgba[i] || im.rgba[i + 1] || im.rgba[i + 2];
  };
  // Also labels that draw() moves past another corner's item of their edge: a wide `top` one
  // below `top_left`'s, a wide `bottom` one above the scale bar (the bands were each corner's
  // tallest stack, and these were drawn over the particles).
  Settings crossing = s;
  crossing.legend = false;
  crossing.labels = {LabelSpec{"short", "top_left", 0, 0, 0},
                     LabelSpec{"A TITLE THAT IS VERY WIDE INDEED, WIDER STILL", "top", 0, 0, 20},
                     LabelSpec{"A BOTTOM LABEL, RATHER WIDE, AND WIDER", "bottom", 0, 0, 20}};
  for (const Settings* labelled : {&s, &crossing})
    for (Framing framing : {Framing::box, Framing::fit}) {
      Settings framed = *labelled;
      framed.view.framing = framing;
      const Drawn d = draw(framed, true);
      SCOPED_TRACE(std::string(framing == Framing::box ? "zoom box" : "zoom fit") +
                   (labelled == &crossing ? ", labels across corners" : ""));
      size_t particles = 0, covered = 0, changed = 0;
      for (size_t i = 0; i < d.particles.rgba.size(); i += 4) {
        const bool differs =
            !std::equal(&d.particles.rgba[i], &d.particles.rgba[i] + 3, &d.annotated.rgba[i]);
        particles += lit(d.particles, i), changed += differs;
        covered += differs && lit(d.particles, i);
      }
      EXPECT_EQ(covered, 0u) << "of " << particles << " particle pixels";
      EXPECT_GT(changed, 2000u) << "no overlays drawn";
      // Each band stacks every item of its edge (annotations.cpp, room()): more room than the
      // labels that do not meet need, so a quarter of the picture, not 0.4 as when each corner's
      // stack was its own.
      EXPECT_GT(particles, size_t(0.25 * 480 * 300)) << "the particles do not fill what is left";
      write_image(test::output_path(std::string("annotations_room_") +
                                    (framing == Framing::box ? "box" : "fit") +
                                    (labelled == &crossing ? "_crossing" : "") + ".png"),
                  d.annotated);
    }
  // Where the user gives the scale (`zoom 1.5`), or nothing is drawn over the picture, leaving
  // room changes no pixel.
  Settings zoomed = s;
  zoomed.view.zoom = 1.5;
  Settings bare = s;
  bare.view.framing = Framing::box;
  bare.legend = false, bare.scalebar = 0, bare.labels.clear();
  for (const Settings& same : {zoomed, bare})
    EXPECT_EQ(draw(same, true).particles.rgba, draw(same, false).particles.rgba);
}

// A label at the top right that would cover the legend moves below it, to the picture's lower
// half: that is said once (it was moved there without a word), and `zoom box` and `fit` keep no
// band at the top for it.
TEST(Annotations, ALabelMovedPastTheLegendIsSaidOnce) {
  Settings s;
  s.color_by = "c_pe";
  s.legend = true;
  s.labels = {LabelSpec{"Tg", "top_right", 0, 0, 80}};
  Appearance look;
  look.color_by_scalar = true, look.scalar_min = -6.5, look.scalar_max = -1.15;
  Annotations a(s);
  const Inset room = a.room(400, 400, look, true);
  EXPECT_GT(room.right, 0.1);
  EXPECT_EQ(room.top, 0);
  Settings small = s;  // one that stays in its corner has its band
  small.labels[0].size = 0;
  EXPECT_GT(Annotations(small).room(400, 400, look, true).top, 0.03);
  for (int frame = 0; frame < 2; ++frame) {
    FrameImage im = black(400, 400);
    a.draw(im, frame, 0, look, 0.1);
    const std::vector<std::string> notes = a.take_notes();
    if (frame == 1) {
      EXPECT_TRUE(notes.empty()) << "said again";
      continue;
    }
    ASSERT_EQ(notes.size(), 1u);
    EXPECT_NE(notes[0].find("the label \"Tg\" at top_right would cover the legend and is drawn "
                            "below it"),
              std::string::npos)
        << notes[0];
    EXPECT_GT(ink_bands(im, 300, 390, 200, 400), 0) << "not below the legend";
  }
}

TEST(Annotations, AMissingFontIsRefusedAtInitialize) {
  osao_context* c = nullptr;
  const std::string deck = "label hello font /nonexistent/font.ttf\noutput " +
                           (test::fresh_dir("annotations_font") / "f").string() + ".*.png\n";
  EXPECT_NE(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK);
  EXPECT_NE(
      std::string(osao_last_error(nullptr)).find("cannot read the font '/nonexistent/font.ttf'"),
      std::string::npos)
      << osao_last_error(nullptr);
  osao_finalize(c);
}

}  // namespace
}  // namespace osao
