// Image files: formats, channels, and atomic writes that leave no partial or temporary file.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "stream/image_io.h"
#include "stream/image_stream.h"
#include "stream/png_encode.h"
#include "test_util.h"

namespace osao {
namespace {

namespace fs = std::filesystem;

int entries(const fs::path& d) {
  return int(std::distance(fs::directory_iterator(d), fs::directory_iterator()));
}

TEST(ImageIo, PngRoundTripsExactly) {
  fs::path d = test::fresh_dir("io_png");
  FrameImage im = test::gradient(37, 21);
  write_image((d / "a.png").string(), im);
  const test::Picture p = test::read_picture(d / "a.png");
  ASSERT_EQ(p.width, 37);
  ASSERT_EQ(p.height, 21);
  for (size_t i = 0; i < size_t(37) * 21; ++i)
    for (int c = 0; c < 3; ++c) ASSERT_EQ(p.data[i * p.channels + c], im.rgba[i * 4 + c]);
  EXPECT_EQ(entries(d), 1);  // no temporary file left behind
}

// osao's PNG encoder (png_encode.cpp) at every deflate level it writes: the same pixels,
// read back by libpng, and smaller files at higher levels.
TEST(ImageIo, PngIsLosslessAtEveryLevelAndFilter) {
  fs::path d = test::fresh_dir("io_png_levels");
  FrameImage im = test::gradient(301, 77);  // odd sizes: rows that are not a multiple of anything
  for (size_t i = 0; i < im.rgba.size(); i += 4 * 7) im.rgba[i] = uint8_t(i * 31);  // some noise
  size_t stored = 0, smallest = 0;
  for (int level : {0, 1, 6, 12}) {
    ImageWriteOptions o;
    o.compression = level;
    const size_t bytes = write_image((d / "a.png").string(), im, o);
    if (level == 0) stored = bytes;
    if (level == 12) smallest = bytes;
    auto px = test::pixels(d / "a.png");
    ASSERT_EQ(px.size(), size_t(301) * 77 * 3);
    for (size_t p = 0; p < size_t(301) * 77; ++p)
      for (int c = 0; c < 3; ++c) ASSERT_EQ(px[3 * p + c], im.rgba[4 * p + c]) << level << " " << p;
  }
  EXPECT_LT(smallest, stored);
  try {
    ImageWriteOptions o;
    o.compression = 13;
    write_image((d / "b.png").string(), im, o);
    FAIL() << "no error for level 13";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("b.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("0 to 12"), std::string::npos) << e.what();
  }
}

// Level 1's own deflate (png_encode.cpp: matches against the left and upper pixel only) on what
// frames hold: a black background, flat discs, rows equal to the one above, runs longer than a
// match (86 pixels), noise, alpha that must be dropped before comparing; and a 1x1 frame, and one
// too wide for matches against the row above (a row beyond deflate's 32 KiB window). Decoded by
// libpng, every pixel must come back; it must beat storing by far on the frame,
// and stay within 1.5x of libdeflate's level 1.
TEST(ImageIo, PngRunLengthIsLossless) {
  fs::path d = test::fresh_dir("io_png_runs");
  auto frame = [](int w, int h) {
    FrameImage im;
    im.width = w, im.height = h;
    im.rgba.assign(size_t(w) * h * 4, 0);
    uint32_t noise = 1;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        uint8_t* p = &im.rgba[(size_t(y) * w + x) * 4];
        p[3] = uint8_t(x * 7);  // alpha: not written
        const int dx = x % 40 - 20, dy = y % 40 - 20;
        if (dx * dx + dy * dy < 200) p[0] = 200, p[1] = uint8_t(x / 40 * 10), p[2] = 90;  // flat
        if (x > w / 2 && (y / 3) % 2) {  // shaded: no runs
          noise = noise * 1664525u + 1013904223u;
          p[0] = uint8_t(noise >> 24), p[1] = uint8_t(x + y), p[2] = uint8_t(noise >> 16);
        }
      }
    return im;
  };
  for (auto [w, h] : {std::pair{301, 177}, {1, 1}, {11000, 4}}) {
    const FrameImage im = frame(w, h);
    std::vector<unsigned char> runs, deflate;
    encode_png_rgb(im.rgba.data(), w, h, {}, runs);
    encode_png_rgb(im.rgba.data(), w, h, {1, false}, deflate);
    FILE* file = std::fopen((d / "r.png").c_str(), "wb");
    ASSERT_TRUE(file);
    ASSERT_EQ(std::fwrite(runs.data(), 1, runs.size(), file), runs.size());
    std::fclose(file);
    auto px = test::pixels(d / "r.png");
    ASSERT_EQ(px.size(), size_t(w) * h * 3) << w;
    for (size_t p = 0; p < size_t(w) * h; ++p)
      for (int c = 0; c < 3; ++c) ASSERT_EQ(px[3 * p + c], im.rgba[4 * p + c]) << w << " " << p;
    if (w == 301) {
      EXPECT_LT(runs.size(), size_t(w) * h * 3 / 3) << "hardly compressed";
      EXPECT_LT(runs.size(), deflate.size() * 3 / 2);
    }
  }
}

// osao's PNGs say that their pixels are sRGB: an sRGB chunk, and for readers that know only the
// older chunks gAMA and cHRM with the values the PNG specification gives for sRGB, all before
// the pixels. They had none (IHDR, tEXt, IDAT, IEND), and a colour-managed viewer had to guess.
TEST(ImageIo, PngSaysItsPixelsAreSrgb) {
  const FrameImage im = test::gradient(8, 4);
  for (bool run_length : {true, false}) {
    std::vector<unsigned char> png;
    encode_png_rgb(im.rgba.data(), im.width, im.height, {1, run_length}, png);
    std::vector<std::string> types;
    std::map<std::string, std::vector<unsigned char>> data;
    for (size_t at = 8; at + 12 <= png.size();) {
      const size_t n = size_t(png[at]) << 24 | size_t(png[at + 1]) << 16 |
                       size_t(png[at + 2]) << 8 | png[at + 3];
      const std::string type(png.begin() + at + 4, png.begin() + at + 8);
      types.push_back(type);
      data[type].assign(png.begin() + at + 8, png.begin() + at + 8 + n);
      at += 12 + n;
    }
    EXPECT_EQ(types,
              (std::vector<std::string>{"IHDR", "sRGB", "gAMA", "cHRM", "tEXt", "IDAT", "IEND"}));
    EXPECT_EQ(data["sRGB"], std::vector<unsigned char>{0});                   // perceptual
    EXPECT_EQ(data["gAMA"], (std::vector<unsigned char>{0, 0, 0xb1, 0x8f}));  // 45455
    std::vector<unsigned char> chrm;
    for (uint32_t v : {31270, 32900, 64000, 33000, 30000, 60000, 15000, 6000})
      for (int b = 3; b >= 0; --b) chrm.push_back(uint8_t(v >> (8 * b)));
    EXPECT_EQ(data["cHRM"], chrm);
  }
}

TEST(ImageIo, FailuresSayWhyAndLeaveNothing) {
  fs::path d = test::fresh_dir("io_fail");
  FrameImage im = test::gradient(8, 8);
  try {
    write_image((d / "missing_dir" / "a.png").string(), im);
    FAIL() << "no error for a missing directory";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing_dir/a.png"), std::string::npos) << e.what();
  }
  try {
    write_image((d / "a.nosuchformat").string(), im);
    FAIL() << "no error for an unknown extension";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(".png"), std::string::npos) << e.what();
  }
  EXPECT_EQ(entries(d), 0);
}

}  // namespace
}  // namespace osao
