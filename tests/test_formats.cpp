// The formats other than PNG, which osao writes through OpenImageIO (a module loaded when a
// frame needs it, stream/image_oiio.cpp) and these tests read back through it. Apart from the
// other tests so that those run without OpenImageIO's libraries (~400 MB with what Debian builds
// it with), as on a GPU machine that bench/gpu.sh's bundle reaches.
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "stream/image_io.h"
#include "test_util.h"

namespace osao {
namespace {

namespace fs = std::filesystem;

TEST(Formats, ExrCarriesDepthAndAmbientChannels) {
  fs::path d = test::fresh_dir("io_exr");
  FrameImage im = test::gradient(16, 8);
  ImageWriteOptions o;
  o.depth_channel = o.ambient_channel = true;
  write_image((d / "a.exr").string(), im, o);
  auto in = OIIO::ImageInput::open((d / "a.exr").string());
  ASSERT_TRUE(in);
  const auto& spec = in->spec();
  std::vector<std::string> names(spec.channelnames.begin(), spec.channelnames.end());
  // OpenEXR stores channels sorted by name.
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"A", "AO", "B", "G", "R", "Z"}));
  std::vector<float> px(size_t(16) * 8 * spec.nchannels);
  ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()));
  int z = spec.channelindex("Z"), ao = spec.channelindex("AO");
  ASSERT_GE(z, 0);
  ASSERT_GE(ao, 0);
  EXPECT_FLOAT_EQ(px[size_t(3 * 16 + 5) * spec.nchannels + z], 2.5f);
  EXPECT_FLOAT_EQ(px[size_t(3 * 16 + 5) * spec.nchannels + ao], 3.0f / 8);
}

// The float formats hold linear light, as their readers take them (OpenImageIO says "Linear"):
// the frame's sRGB bytes decoded (IEC 61966-2-1), alpha as it was (v / 255). They held the bytes
// / 255, sRGB values labelled linear, which every EXR viewer and compositor showed washed out
// (128 read as 0.502, not 0.216). The 8-bit formats keep the bytes, sRGB.
TEST(Formats, FloatFormatsHoldLinearLight) {
  fs::path d = test::fresh_dir("io_linear");
  FrameImage im = test::gradient(256, 2);  // red x, green y, blue x + y
  for (int x = 0; x < 256; ++x) im.rgba[4 * (256 + x) + 3] = uint8_t(x);  // alpha: no colour
  auto linear = [](int v) {
    const double c = v / 255.0;
    return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
  };
  EXPECT_NEAR(linear(128), 0.2158605, 1e-6);  // sRGB's table
  for (const char* name : {"a.exr", "a.hdr"}) {
    write_image((d / name).string(), im);
    auto in = OIIO::ImageInput::open((d / name).string());
    ASSERT_TRUE(in) << name;
    const auto& spec = in->spec();
    EXPECT_TRUE(OIIO::Strutil::iequals(spec.get_string_attribute("oiio:ColorSpace"), "linear"))
        << name << ": " << spec.get_string_attribute("oiio:ColorSpace");
    const int nc = spec.nchannels, a = spec.channelindex("A");
    std::vector<float> px(size_t(256) * 2 * nc);
    ASSERT_TRUE(in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, px.data())) << name;
    for (int x = 0; x < 256; ++x) {
      const float* p = &px[size_t(256 + x) * nc];  // the second row: green 1
      const double want[3] = {linear(x), linear(1), linear((x + 1) % 256)};
      // Radiance HDR keeps 8 bits of mantissa per pixel, its channels sharing one exponent.
      const double within =
          std::string(name) == "a.hdr" ? std::max({want[0], want[1], want[2]}) / 128 : 1e-6;
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(p[c], want[c], within) << name << " " << x << " " << c;
      if (a >= 0) EXPECT_FLOAT_EQ(p[a], x / 255.0f) << name << " " << x;
    }
    EXPECT_EQ(a >= 0, std::string(name) == "a.exr");
  }
  for (const char* name : {"a.tif", "a.jpg"}) {  // their bytes (Formats.JpegAndTiffAreWritten)
    write_image((d / name).string(), im);
    auto in = OIIO::ImageInput::open((d / name).string());
    ASSERT_TRUE(in) << name;
    const std::string space = in->spec().get_string_attribute("oiio:ColorSpace");
    EXPECT_TRUE(space.empty() || space == "sRGB") << name << ": " << space;
  }
}

TEST(Formats, JpegAndTiffAreWritten) {
  fs::path d = test::fresh_dir("io_other");
  FrameImage im = test::gradient(20, 10);
  write_image((d / "a.jpg").string(), im);
  // The size returned is the file's (frames are encoded in memory, then written).
  const size_t bytes = write_image((d / "a.tif").string(), im);
  EXPECT_EQ(bytes, fs::file_size(d / "a.tif"));
  EXPECT_GT(fs::file_size(d / "a.jpg"), 100u);
  // TIFF seeks back while it writes: the file read back holds the very pixels.
  auto in = OIIO::ImageInput::open((d / "a.tif").string());
  ASSERT_TRUE(in);
  ASSERT_EQ(in->spec().nchannels, 3);
  std::vector<uint8_t> px(20 * 10 * 3);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
  for (size_t i = 0; i < 200; ++i)
    for (int c = 0; c < 3; ++c) ASSERT_EQ(px[3 * i + c], im.rgba[4 * i + c]) << i;
}

// A format whose writer exists but fails on every frame (OpenImageIO 2.4's HEIF and ICO
// writers cannot encode in memory) is refused at set-up with that reason: it was set up, and
// every frame then failed with "cannot encode ...: unknown error".
TEST(Formats, AFormatThatCannotBeWrittenIsRefusedAtSetUpWithWhy) {
  // JPEG 2000 at 40 x 30 writes a broken file, and said nothing; at 64 x 48 it works.
  EXPECT_NE(image_format_problem("x.000000000.j2k", 40, 30), "");
  EXPECT_NE(image_format_problem("x.000000000.jp2", 40, 30), "");
  EXPECT_EQ(image_format_problem("x.000000000.jp2", 64, 48), "");
  for (const char* ext : {".heic", ".ico"}) {
    const std::string problem = image_format_problem(std::string("x.000000000") + ext);
    EXPECT_FALSE(problem.empty()) << ext;
    EXPECT_TRUE(problem == "no image format" ||
                problem.find("cannot encode in memory") != std::string::npos)
        << ext << ": " << problem;
  }
  for (const char* ext : {".jpg", ".tif", ".exr", ".png"})
    EXPECT_EQ(image_format_problem(std::string("x.000000000") + ext), "") << ext;
}

// osao-render writing an EXR: the ambient and depth channels come out as named channels.
TEST(Formats, TheToolWritesExrWithTheAmbientAndDepthChannels) {
  fs::path d = test::fresh_dir("formats_tool_exr");
  std::ofstream(d / "a.dump")
      << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp "
         "pp\n0 3\n0 3\n0 3\nITEM: ATOMS id type x y z\n1 1 1 1 1\n2 2 2 2 "
         "2\n";
  const std::string command = "cd '" + d.string() +
                              "' && " OSAO_RENDER_TOOL
                              " a.dump size 64 64 ao_channel yes depth yes output 'f.*.exr' "
                              ">tool.log 2>&1 </dev/null";
  if (std::system(command.c_str()) != 0) {
    std::ifstream log(d / "tool.log");
    FAIL() << std::string(std::istreambuf_iterator<char>(log), {});
  }
  auto in = OIIO::ImageInput::open((d / "f.000000000.exr").string());
  ASSERT_TRUE(in);
  EXPECT_GE(in->spec().channelindex("AO"), 0);
  EXPECT_GE(in->spec().channelindex("Z"), 0);
}

}  // namespace
}  // namespace osao
