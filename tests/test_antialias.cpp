// Anti-aliasing (`samples N`, `fsaa yes`): a silhouette gets intermediate values with it and
// none without; resolve_samples averages blocks as it says.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "supersample.h"
#include "test_util.h"

namespace osao {
namespace {

TEST(Antialias, ResolveAveragesColoursKeepsTheNearestDepthAndTheHitsAmbient) {
  FrameImage im;
  im.width = 4, im.height = 2;
  im.rgba.assign(4 * 8, 0);
  im.depth.assign(8, INFINITY);
  im.ambient.assign(8, std::nanf(""));
  // The left block: one white sample of four, at depth 2, ambient 0.5.
  for (int c = 0; c < 4; ++c) im.rgba[c] = 255;
  im.depth[0] = 2, im.ambient[0] = 0.5f;
  im.depth[5] = 3, im.ambient[5] = 1;  // the same block, lower right: a second hit
  resolve_samples(im, 2);
  ASSERT_EQ(im.width, 2);
  ASSERT_EQ(im.height, 1);
  EXPECT_EQ(im.rgba[0], 64);  // (255 + 2) / 4
  EXPECT_FLOAT_EQ(im.depth[0], 2);
  EXPECT_FLOAT_EQ(im.ambient[0], 0.75f);
  EXPECT_EQ(im.rgba[4], 0);
  EXPECT_TRUE(std::isinf(im.depth[1]));
  EXPECT_TRUE(std::isnan(im.ambient[1]));
}

// The distinct colours of one flat-shaded sphere on black, through the C API.
std::set<uint32_t> colours_of(const std::string& samples) {
  const auto dir = test::fresh_dir("antialias_" + samples.substr(0, samples.find(' ')));
  std::vector<double> xyz = {5, 5, 5};
  std::vector<int32_t> type = {1};
  osao_particles p = test::particles_of(xyz, type);
  osao_box box{{0, 0, 0}, {10, 10, 10}, {0, 0, 0}, {0, 0, 0}};
  const std::string deck = "size 60 60 log none every 1 ao off shade color radius 1 3\n" + samples +
                           "\noutput " + (dir / "f").string() + ".*.png\n";
  osao_context* c = nullptr;
  EXPECT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK)
      << osao_last_error(nullptr);
  EXPECT_EQ(osao_execute(c, 0, 0, &p, &box), OSAO_OK) << osao_last_error(c);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  const std::vector<uint8_t> px = test::pixels(dir / "f.000000000.png");
  std::set<uint32_t> colours;
  const size_t channels = px.size() / (60 * 60);
  for (size_t i = 0; i + 2 < px.size(); i += channels)
    colours.insert(px[i] | px[i + 1] << 8 | px[i + 2] << 16);
  return colours;
}

TEST(Antialias, SilhouettesGetIntermediateValuesOnlyWithSamples) {
  EXPECT_EQ(colours_of("samples 1").size(), 2u);  // the sphere's flat colour and the background
  EXPECT_GT(colours_of("fsaa yes").size(), 3u);   // and shares of both along the rim
  EXPECT_GT(colours_of("samples 9").size(), colours_of("samples 4").size());
}

}  // namespace
}  // namespace osao
