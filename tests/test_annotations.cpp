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
#include <string>
#include <utility>
#include <vector>

#include "config/label_text.h"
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
  EXPECT_EQ(label_problem("t = {time:%.2f} {step} {v_x:%e}"), "");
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
