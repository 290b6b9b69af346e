// The image comparison every picture test relies on: it must fail, and explain itself, when one
// pixel is off, and pass when the difference is within what the test allows.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "image_compare.h"
#include "test_util.h"

namespace osao {
namespace {

namespace fs = std::filesystem;
using test::compare_images;
using test::Picture;
using test::Tolerance;

// A 32x24 gradient, so no two neighbouring pixels are alike.
Picture gradient() {
  Picture p{32, 24, 3, {}};
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x)
      for (int c = 0; c < 3; ++c) p.data.push_back(uint8_t(x * 7 + y * 5 + c * 60));
  return p;
}

void write(const Picture& p, const fs::path& file) {
  ASSERT_TRUE(test::write_png(file, p)) << file;
}

std::string text_of(const fs::path& file) {
  std::ostringstream s;
  s << std::ifstream(file).rdbuf();
  return s.str();
}

struct ImageCompare : testing::Test {
  // A directory per test: ctest runs them side by side.
  fs::path dir = test::fresh_dir(std::string("image_compare_") +
                                 testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::path expected = dir / "expected.png", actual = dir / "actual.png";
  fs::path diff = dir / "actual.diff.png", report = dir / "actual.report.txt";
  Picture changed = gradient();
  void SetUp() override {
    write(gradient(), expected);
    // One pixel, at x 5, y 3, off by 40 in green.
    changed.data[(3 * 32 + 5) * 3 + 1] += 40;
    write(changed, actual);
  }
};

TEST_F(ImageCompare, TheSamePicturePassesAndWritesNothing) {
  write(gradient(), actual);
  auto r = compare_images(expected, actual, Tolerance{});
  EXPECT_TRUE(r.passed) << r.message;
  EXPECT_EQ(r.over, 0u);
  EXPECT_EQ(r.largest, 0);
  EXPECT_FALSE(fs::exists(diff));
  EXPECT_FALSE(fs::exists(report));
}

TEST_F(ImageCompare, OneChangedPixelFailsAndWritesTheDiffAndTheReport) {
  auto r = compare_images(expected, actual, Tolerance{0, 0});
  EXPECT_FALSE(r.passed);
  EXPECT_EQ(r.over, 1u);
  EXPECT_EQ(r.largest, 40);
  EXPECT_EQ(r.worst_x, 5);
  EXPECT_EQ(r.worst_y, 3);
  // The message names both files, so a failing test says where to look.
  EXPECT_NE(r.message.find(diff.string()), std::string::npos) << r.message;
  EXPECT_NE(r.message.find(report.string()), std::string::npos) << r.message;
  const std::string t = text_of(report);
  EXPECT_NE(t.find("32x24x3"), std::string::npos) << t;
  EXPECT_NE(t.find("1 of 768 pixels"), std::string::npos) << t;
  EXPECT_NE(t.find("largest:   40 at x 5, y 3"), std::string::npos) << t;
  // The diff picture has the size of the two, and only the changed pixel is red.
  Picture d = test::read_picture(diff);
  ASSERT_EQ(d.width, 32);
  ASSERT_EQ(d.height, 24);
  for (int p = 0; p < 32 * 24; ++p) {
    const uint8_t* c = &d.data[size_t(p) * d.channels];
    const bool red = c[0] > 0 && c[1] == 0 && c[2] == 0;
    EXPECT_EQ(red, p == 3 * 32 + 5) << "pixel " << p;
  }
}

TEST_F(ImageCompare, ADifferenceWithinTheToleranceOrThePixelCountPasses) {
  EXPECT_TRUE(compare_images(expected, actual, Tolerance{40, 0}).passed);
  EXPECT_TRUE(compare_images(expected, actual, Tolerance{0, 1}).passed);
  EXPECT_FALSE(fs::exists(report));
  // One unit short of the difference: over it again.
  EXPECT_FALSE(compare_images(expected, actual, Tolerance{39, 0}).passed);
  EXPECT_TRUE(fs::exists(report));
}

TEST_F(ImageCompare, PicturesOfDifferentSizesOrAMissingOneFail) {
  write(Picture{16, 24, 3, std::vector<uint8_t>(16 * 24 * 3, 7)}, actual);
  auto r = compare_images(expected, actual, Tolerance{255, 1000});
  EXPECT_FALSE(r.passed);
  EXPECT_NE(text_of(report).find("16x24x3"), std::string::npos) << text_of(report);
  EXPECT_FALSE(compare_images(expected, dir / "none.png", Tolerance{255, 1000}).passed);
}

// Pictures read back from the GPU carry alpha: only the colour is compared.
TEST_F(ImageCompare, AlphaIsNotCompared) {
  Picture a{2, 1, 4, {10, 20, 30, 255, 40, 50, 60, 255}}, b = a;
  b.data[3] = 0;
  EXPECT_TRUE(test::compare_pictures(a, b, Tolerance{}, dir / "alpha").passed);
  b.data[4] = 41;
  auto r = test::compare_pictures(a, b, Tolerance{}, dir / "alpha");
  EXPECT_FALSE(r.passed);
  EXPECT_EQ(r.worst_x, 1);
  EXPECT_TRUE(fs::exists(dir / "alpha.diff.png"));
}

}  // namespace
}  // namespace osao
