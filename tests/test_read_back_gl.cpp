// Issue 17: pictures left on the GPU (SphereRenderer::render_later, through pixel pack buffers
// behind a fence, several pending at once) equal those read back at once, colour, depth and
// ambient factor, bit for bit. The renderer overlaps the GPU's drawing here as it does on a GPU
// (set_overlap), although llvmpipe would not gain from it.
#include <gtest/gtest.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "frame/pipeline.h"
#include "scenes.h"

namespace {

using namespace osao;

template <typename T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void expect_same(const FrameImage& a, const FrameImage& b, const std::string& what) {
  EXPECT_EQ(a.width, b.width) << what;
  EXPECT_EQ(a.height, b.height) << what;
  EXPECT_TRUE(same_bits(a.rgba, b.rgba)) << what << ": colour";
  EXPECT_TRUE(same_bits(a.depth, b.depth)) << what << ": depth";
  EXPECT_TRUE(same_bits(a.ambient, b.ambient)) << what << ": ambient factor";
}

TEST(ReadBack, PicturesLeftOnTheGpuEqualThoseReadAtOnce) {
  Settings settings;
  apply_settings(std::vector<std::string>{"size", "160", "120", "depth", "yes", "ao_channel", "yes",
                                          "views", "a", "70", "20", "b", "0", "0"},
                 settings);
  const std::vector<NamedView> views = frame_views(settings);
  ASSERT_EQ(views.size(), 2u);
  FramePipeline pipeline(settings);
  SphereRenderer& renderer = pipeline.renderer();
  renderer.set_overlap(true);
  const scenes::Scene scene = scenes::fcc_block(4000);
  pipeline.prepare(scene.view(), &scene.box);
  std::vector<FrameImage> now;
  for (const NamedView& v : views) now.push_back(pipeline.draw(v.view));
  ASSERT_EQ(now[0].depth.size(), size_t(160) * 120);
  ASSERT_EQ(now[0].ambient.size(), size_t(160) * 120);
  EXPECT_FALSE(same_bits(now[0].rgba, now[1].rgba)) << "the two views should differ";

  // Both views pending at once, fetched oldest first.
  for (const NamedView& v : views) pipeline.draw_later(v.view);
  EXPECT_EQ(renderer.pending(), 2u);
  expect_same(pipeline.fetch(), now[0], "view a");
  expect_same(pipeline.fetch(), now[1], "view b");
  EXPECT_EQ(renderer.pending(), 0u);
  EXPECT_THROW(pipeline.fetch(), std::logic_error);

  // A picture read at once in between leaves the pending one alone.
  pipeline.draw_later(views[0].view);
  expect_same(pipeline.draw(views[1].view), now[1], "view b read at once");
  expect_same(pipeline.fetch(), now[0], "view a left pending across it");

  // The next frame's pending picture is its own (another step's particles).
  const scenes::Scene more = scenes::fcc_block(2000);
  pipeline.draw_later(views[0].view);
  pipeline.prepare(more.view(), &more.box);
  const FrameImage other = pipeline.draw(views[0].view);
  expect_same(pipeline.fetch(), now[0], "view a, drawn before the next prepare");
  EXPECT_FALSE(same_bits(other.rgba, now[0].rgba));

  pipeline.draw_later(views[0].view);
  renderer.drop_pending();
  EXPECT_EQ(renderer.pending(), 0u);
}

}  // namespace
