// Transparency (`opacity TYPE A`, render/transparency.h): the blend of the sums, and pictures:
// opacity 1 is today's picture, opacity 0 the picture without the type, the same picture in any
// particle order, nothing of a transparent sphere behind an opaque one, per-particle opacity as
// the type's. The same on 1, 2 and 3 ranks: mpi_image_*_transparent, *_tmixed. Slices (`slice`),
// which leave out what they cut as opacity 0 does: the picture without it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "config/settings.h"
#include "frame/pipeline.h"
#include "osao/osao_query.h"
#include "particles.h"
#include "test_util.h"
#include "transparency.h"

namespace osao {
namespace {

TEST(Transparency, OneFragmentBlendsByItsAlpha) {
  FrameImage im;
  im.width = 2, im.height = 1;
  im.rgba = {100, 0, 255, 255, 100, 0, 255, 255};
  TransparentSums sums;
  sums.width = 2, sums.height = 1;
  sums.planes.assign(TransparentSums::kPlanes * 2, 0);
  // Pixel 0: one fragment of alpha 0.25 and colour (200, 40, 0), at weight 0.25 x 0.5.
  const double alpha = 0.25;
  const uint32_t q = uint32_t(alpha * 0.5 * kWeightUnit + 0.5);
  const uint32_t c[3] = {200, 40, 0};
  for (int k = 0; k < 3; ++k) sums.planes[k * 2] = q * c[k];
  sums.planes[3 * 2] = q;
  sums.planes[4 * 2] = uint32_t(-std::log2(1 - alpha) * kRevealUnit + 0.5);
  blend_transparent(sums, im);
  const int expected[3] = {int(std::lround(200 * alpha + 100 * (1 - alpha))),
                           int(std::lround(40 * alpha)), int(std::lround(255 * (1 - alpha)))};
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(im.rgba[k], expected[k], 1) << k;
  // Pixel 1: no fragment, left alone.
  EXPECT_EQ(im.rgba[4], 100);
  EXPECT_EQ(im.rgba[6], 255);
}

// A cluster of 400 spheres of types 1 and 2 (every other), both radius 0.6, in a box of 12.
struct Scene {
  std::vector<double> xyz;
  std::vector<int32_t> type;
  std::vector<float> opacity;  // per particle, used where given
  Box box;
  Scene() {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(2, 10);
    for (int i = 0; i < 400; ++i) {
      for (int a = 0; a < 3; ++a) xyz.push_back(u(rng));
      type.push_back(1 + i % 2);
    }
    box.hi = {12, 12, 12};
  }
  ParticleView view() const {
    ParticleView p = test::view_of(xyz, type);
    if (!opacity.empty()) p.opacity = opacity.data();
    return p;
  }
  // Only the particles of `keep`'s types.
  Scene only(int32_t keep) const {
    return where([&](size_t i) { return type[i] == keep; });
  }
  // Only the particles i for which kept(i).
  template <typename Kept>
  Scene where(Kept kept) const {
    Scene s = *this;
    s.xyz.clear(), s.type.clear();
    for (size_t i = 0; i < type.size(); ++i)
      if (kept(i)) {
        for (int a = 0; a < 3; ++a) s.xyz.push_back(xyz[3 * i + a]);
        s.type.push_back(type[i]);
      }
    return s;
  }
};

// The picture of `scene` under the deck's words, its transparent spheres blended in as the
// adaptor and osao-render do.
FrameImage picture(const Scene& scene, const std::string& words, bool* transparent = nullptr,
                   bool gl_only = false) {
  Settings s;
  std::vector<std::string> w;
  std::string word;
  for (std::istringstream in("size 160 120 radius * 0.6 " + words); in >> word;) w.push_back(word);
  apply_settings(w, s);
  FramePipeline pipeline(s);
  if (gl_only) pipeline.renderer().set_cpu_shading(false);
  FrameImage im = pipeline.render(scene.view(), &scene.box);
  if (transparent) *transparent = pipeline.transparent();
  if (pipeline.transparent()) {
    TransparentSums sums;
    pipeline.transparent_sums(s.view, im.depth, sums);
    blend_transparent(sums, im);
  }
  return im;
}

size_t differing(const FrameImage& a, const FrameImage& b) {
  EXPECT_EQ(a.rgba.size(), b.rgba.size());
  size_t n = 0;
  for (size_t i = 0; i + 3 < std::min(a.rgba.size(), b.rgba.size()); i += 4)
    n += a.rgba[i] != b.rgba[i] || a.rgba[i + 1] != b.rgba[i + 1] || a.rgba[i + 2] != b.rgba[i + 2];
  return n;
}

TEST(Transparency, OpacityOneIsTodaysPicture) {
  const Scene scene;
  for (const char* ao : {"ao vertex_cones", "ao fragment", "ao off"}) {
    bool transparent = true;
    const FrameImage today = picture(scene, ao);
    EXPECT_EQ(differing(today, picture(scene, std::string(ao) + " opacity * 1", &transparent)), 0u)
        << ao;
    EXPECT_FALSE(transparent);
  }
}

TEST(Transparency, OpacityZeroIsThePictureWithoutTheType) {
  const Scene scene;
  for (const char* ao : {"ao vertex_cones", "ao fragment"}) {
    const FrameImage without = picture(scene.only(1), ao);
    EXPECT_EQ(differing(without, picture(scene, std::string(ao) + " opacity 2 0")), 0u) << ao;
  }
}

TEST(Transparency, SeeThroughShowsWhatIsBehindAndDoesNotDependOnOrder) {
  const Scene scene;
  bool transparent = false;
  const FrameImage opaque = picture(scene, "ao vertex_cones");
  const FrameImage half = picture(scene, "ao vertex_cones opacity 2 0.5", &transparent);
  EXPECT_TRUE(transparent);
  // Most covered pixels change: a type-2 sphere in front now lets the one behind show.
  size_t covered = 0;
  for (size_t i = 0; i + 3 < opaque.rgba.size(); i += 4)
    covered += opaque.rgba[i] || opaque.rgba[i + 1] || opaque.rgba[i + 2];
  EXPECT_GT(differing(opaque, half), covered / 2);
  // The particles in reverse order: the same picture, byte for byte.
  Scene reversed = scene;
  std::vector<size_t> order(scene.type.size());
  std::iota(order.rbegin(), order.rend(), size_t(0));
  for (size_t k = 0; k < order.size(); ++k) {
    reversed.type[k] = scene.type[order[k]];
    for (int a = 0; a < 3; ++a) reversed.xyz[3 * k + a] = scene.xyz[3 * order[k] + a];
  }
  EXPECT_EQ(differing(half, picture(reversed, "ao vertex_cones opacity 2 0.5")), 0u);
  // Perspective too.
  EXPECT_EQ(differing(picture(scene, "projection persp opacity 2 0.5"),
                      picture(reversed, "projection persp opacity 2 0.5")),
            0u);
}

// On a software rasterizer the CPU adds the spheres of orthographic views (cpu/shading.h):
// its sums are the GL program's but for float rounding.
TEST(Transparency, TheCpuPassIsTheGlPass) {
  if (!test::renderer().context().is_software()) GTEST_SKIP() << "a GPU: GL draws them all";
  const Scene scene;
  for (const char* ao : {"ao vertex_cones", "ao off"}) {
    const std::string deck = std::string(ao) + " opacity 2 0.5 opacity 1 0.8";
    const FrameImage cpu = picture(scene, deck), gl = picture(scene, deck, nullptr, true);
    int largest = 0;
    size_t over = 0;
    for (size_t i = 0; i < cpu.rgba.size(); ++i) {
      const int d = std::abs(int(cpu.rgba[i]) - int(gl.rgba[i]));
      largest = std::max(largest, d), over += d > 1;
    }
    EXPECT_LE(largest, 3) << ao;
    EXPECT_LT(over, cpu.rgba.size() / 200) << ao;
  }
}

// The mean of the see-through picture's levels less the opaque one's, and of their absolute
// differences, over the pixels that either covers (not the background).
struct Lighter {
  double mean = 0, mean_abs = 0;
};
Lighter lighter(const FrameImage& opaque, const FrameImage& see_through) {
  Lighter d;
  size_t n = 0;
  for (size_t i = 0; i + 3 < opaque.rgba.size(); i += 4) {
    if (!(opaque.rgba[i] | opaque.rgba[i + 1] | opaque.rgba[i + 2])) continue;  // black: none
    for (int k = 0; k < 3; ++k) {
      const int v = int(see_through.rgba[i + k]) - int(opaque.rgba[i + k]);
      d.mean += v, d.mean_abs += std::abs(v), ++n;
    }
  }
  if (n) d.mean /= double(n), d.mean_abs /= double(n);
  return d;
}

// Opacity 0.99 is all but the opaque picture, with vertex_cones' contact term (from the CPU's
// lists, or the GL grid of a frame the CPU does not cull) or its near sample (contact 0, and
// perspective frames on a software rasterizer): see-through spheres once took neither, and a
// touching crystal at 0.99 came out lighter by 1.8 levels on the mean, 2.4 on the mean absolute
// difference (a flat look: no dark rings where spheres meet); the opaque spheres beside
// see-through ones did not take them as occluders either (the mixed case, half at 0.99).
TEST(Transparency, OpacityNearOneIsAllButTheOpaquePicture) {
  Scene crystal;  // fcc, nearest neighbours 1.2 apart: radius 0.6 spheres touch
  crystal.xyz.clear(), crystal.type.clear();
  static const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  const double a = 1.2 * std::sqrt(2.0);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k)
        for (const auto& b : basis) {
          for (int c = 0; c < 3; ++c)
            crystal.xyz.push_back(a * ((c == 0 ? i : c == 1 ? j : k) + b[c]));
          crystal.type.push_back(1 + int(crystal.type.size() % 2));
        }
  crystal.box.hi = {5 * a, 5 * a, 5 * a};
  struct Mode {
    const char* words;
    bool culling;
  };
  for (const Mode m :
       {Mode{"", true}, Mode{"", false}, Mode{"contact 0", true}, Mode{"projection persp", true}}) {
    test::renderer();  // the shared context first: culling is a renderer's switch
    auto drawn = [&](const std::string& opacity) {
      Settings s;
      std::vector<std::string> w;
      std::string word;
      for (std::istringstream in("size 240 200 zoom 1.6 ao vertex_cones " + std::string(m.words) +
                                 " " + opacity);
           in >> word;)
        w.push_back(word);
      apply_settings(w, s);
      FramePipeline pipeline(s);
      pipeline.renderer().set_culling(m.culling);
      FrameImage im = pipeline.render(crystal.view(), &crystal.box);
      if (pipeline.transparent()) {
        TransparentSums sums;
        pipeline.transparent_sums(s.view, im.depth, sums);
        blend_transparent(sums, im);
      }
      return im;
    };
    const FrameImage opaque = drawn("");
    for (const char* opacity : {"opacity * 0.99", "opacity 2 0.99"}) {
      const Lighter d = lighter(opaque, drawn(opacity));
      SCOPED_TRACE(testing::Message()
                   << "'" << m.words << "' culling " << m.culling << " " << opacity);
      EXPECT_LT(std::abs(d.mean), 0.5);
      EXPECT_LT(d.mean_abs, 1.2);
    }
  }
}

// A stack of see-through spheres along the view axis, a diameter apart: the front one type 1
// (red, alpha `front`), the eight behind it type 2 (blue, alpha `behind`). The centre pixel must
// be the sorted blend's ("over", front to back) within a few levels, on the CPU's pass and on
// GL's: the weights once ran over the frame's whole depth, and ten layers at 0.99 came out a
// near-even mean of red and blue instead of red.
void expect_sorted_blend(double front, double behind, bool gl_only) {
  Scene stack;
  stack.xyz.clear(), stack.type.clear();
  for (int k = 0; k < 9; ++k) {
    for (const double v : {6.0, 6.0, 10.0 - k}) stack.xyz.push_back(v);
    stack.type.push_back(k == 0 ? 1 : 2);
  }
  const std::string base = "view 0 0 ao off background white color 2 blue radius * 0.5 ";
  // Each layer's lit colour at the centre pixel, from its opaque picture (the lighting of an
  // orthographic view depends on the normal alone), and the background.
  const FrameImage red = picture(stack.only(1), base, nullptr, gl_only);
  const FrameImage blue = picture(stack.only(2), base, nullptr, gl_only);
  const std::string deck =
      base + "opacity 1 " + std::to_string(front) + " opacity 2 " + std::to_string(behind);
  const FrameImage blended = picture(stack, deck, nullptr, gl_only);
  // The centre pixel: the middle of the pixels the front sphere covers.
  double sx = 0, sy = 0, n = 0;
  for (int y = 0; y < red.height; ++y)
    for (int x = 0; x < red.width; ++x) {
      const uint8_t* c = &red.rgba[4 * (size_t(y) * red.width + x)];
      if (c[0] != 255 || c[1] != 255 || c[2] != 255) sx += x, sy += y, n += 1;
    }
  ASSERT_GT(n, 20);
  const size_t at = 4 * (size_t(std::lround(sy / n)) * red.width + size_t(std::lround(sx / n)));
  for (int k = 0; k < 3; ++k) {
    double expected = 0, left = 1;  // the light that reaches past the layers in front
    for (int layer = 0; layer < 9; ++layer) {
      const double alpha = layer == 0 ? front : behind;
      expected += left * alpha * (layer == 0 ? red : blue).rgba[at + k];
      left *= 1 - alpha;
    }
    expected += left * 255;  // the white background
    EXPECT_NEAR(blended.rgba[at + k], expected, 3)
        << "alphas " << front << ", " << behind << (gl_only ? " GL" : " CPU where it shades")
        << " channel " << k;
  }
}

TEST(Transparency, AStackOfLayersIsTheSortedBlend) {
  for (const double alpha : {0.99, 0.5, 0.2})
    for (const bool gl_only : {false, true}) expect_sorted_blend(alpha, alpha, gl_only);
}

// A faint layer in front of strong ones (a see-through solvent over a see-through solute): the
// layers behind must not count as if they lay in front of the second.
TEST(Transparency, AFaintLayerInFrontOfStrongOnesIsTheSortedBlend) {
  for (const bool gl_only : {false, true}) {
    expect_sorted_blend(0.2, 0.9, gl_only);
    expect_sorted_blend(0.9, 0.2, gl_only);
  }
}

TEST(Transparency, PerParticleOpacityIsTheTypes) {
  Scene scene;
  const FrameImage by_type = picture(scene, "opacity 2 0.5");
  for (size_t i = 0; i < scene.type.size(); ++i)
    scene.opacity.push_back(scene.type[i] == 2 ? 0.5f : -1.0f);  // -1: the type's (opaque)
  EXPECT_EQ(differing(by_type, picture(scene, "")), 0u);
}

TEST(Transparency, TheCApiTakesOpacitiesPerParticle) {
  const auto dir = test::fresh_dir("transparency_c_api");
  std::vector<double> xyz = {5, 5, 5, 6, 5, 5};
  std::vector<int32_t> type = {1, 1};
  osao_particles p = test::particles_of(xyz, type);
  osao_box box{{0, 0, 0}, {10, 10, 10}, {0, 0, 0}, {0, 0, 0}};
  const std::string deck =
      "size 40 40 log none every 1 output " + (dir / "f").string() + ".*.png\n";
  osao_context* c = nullptr;
  ASSERT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK)
      << osao_last_error(nullptr);
  EXPECT_EQ(osao_set_opacity(nullptr, nullptr, 4), OSAO_ERROR_ARGUMENT);
  const float opacity[2] = {0.0f, 0.5f};
  EXPECT_EQ(osao_set_opacity(c, opacity, 2), OSAO_ERROR_ARGUMENT);  // below one float
  ASSERT_EQ(osao_set_opacity(c, opacity, sizeof(float)), OSAO_OK);
  EXPECT_EQ(osao_execute(c, 0, 0, &p, &box), OSAO_OK) << osao_last_error(c);
  osao_frame_report report{};
  ASSERT_EQ(osao_last_report(c, &report), OSAO_OK);
  EXPECT_EQ(report.particles, 1u);  // the one at opacity 0 is not drawn
  ASSERT_EQ(osao_set_opacity(c, nullptr, sizeof(float)), OSAO_OK);  // by type again
  EXPECT_EQ(osao_execute(c, 1, 0, &p, &box), OSAO_OK) << osao_last_error(c);
  ASSERT_EQ(osao_last_report(c, &report), OSAO_OK);
  EXPECT_EQ(report.particles, 2u);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
}

TEST(Transparency, NothingOfASphereBehindAnOpaqueOne) {
  // A large opaque sphere in front of (nearer the camera than) a small see-through one.
  Scene scene;
  scene.xyz = {6, 6, 6, 6, 6, 3};
  scene.type = {1, 2};
  const std::string deck = "view 0 0 ao off radius 1 3 radius 2 1 opacity 2 0.5";
  const FrameImage both = picture(scene, deck);
  EXPECT_EQ(differing(picture(scene.only(1), deck), both), 0u);
  // In front of it, it shows.
  scene.xyz[5] = 9.5;
  EXPECT_GT(differing(picture(scene.only(1), deck), picture(scene, deck)), 50u);
}

TEST(Transparency, DeckErrorsSayWhatIsWrong) {
  Settings s;
  try {
    apply_settings(std::vector<std::string>{"opacity", "2", "1.5"}, s);
    FAIL() << "opacity 1.5 accepted";
  } catch (const SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("opacity"), std::string::npos) << e.what();
  }
  try {
    apply_settings(std::vector<std::string>{"opacity", "0", "0.5"}, s);
    FAIL() << "type 0 accepted";
  } catch (const SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("1..1000"), std::string::npos) << e.what();
  }
}

// ---- slices -------------------------------------------------------------------------------

TEST(Slice, WhatASliceCutsIsThePictureWithoutIt) {
  const Scene scene;
  // The half x >= 6 (the normal points to the side kept), a slab of width 3 across y = 6 along
  // (0, 1, 1), and both.
  const double r = 1 / std::sqrt(2.0);
  auto half = [&](size_t i) { return scene.xyz[3 * i] >= 6; };
  auto slab = [&](size_t i) {
    return std::abs((scene.xyz[3 * i + 1] - 6) * r + (scene.xyz[3 * i + 2] - 6) * r) <= 1.5;
  };
  const std::string cut_half = " slice 6 0 0 2 0 0", cut_slab = " slice 0 6 6 0 1 1 width 3";
  for (const char* ao : {"ao vertex_cones", "ao fragment", "ao off"}) {
    const FrameImage all = picture(scene, ao);
    const FrameImage halved = picture(scene, ao + cut_half);
    EXPECT_EQ(differing(picture(scene.where(half), ao), halved), 0u) << ao;
    EXPECT_GT(differing(all, halved), 300u) << ao;  // it does cut (the far half, mostly hidden)
    EXPECT_EQ(differing(picture(scene.where(slab), ao), picture(scene, ao + cut_slab)), 0u) << ao;
    EXPECT_EQ(differing(picture(scene.where([&](size_t i) { return half(i) && slab(i); }), ao),
                        picture(scene, ao + cut_half + cut_slab)),
              0u)
        << ao;
  }
  // The GL passes (as a GPU draws) and the GPU's volume: the same.
  const FrameImage gl = picture(scene, "ao vertex_cones volume_gen gpu" + cut_half, nullptr, true);
  EXPECT_EQ(
      differing(picture(scene.where(half), "ao vertex_cones volume_gen gpu", nullptr, true), gl),
      0u);
  // `slice none` takes the slices back.
  EXPECT_EQ(differing(picture(scene, "ao vertex_cones"),
                      picture(scene, "ao vertex_cones" + cut_half + " slice none")),
            0u);
}

TEST(Slice, EllipsoidsAndBondsAreCutByTheirAtoms) {
  Appearance a;
  a.bonds.draw = true;
  Slice keep_right;
  keep_right.normal[0] = 1, keep_right.normal[2] = 0;  // keeps x >= 0
  a.slices = {keep_right};
  // Two atoms each side of x = 0, bonded across it and on the right; each an ellipsoid.
  const std::vector<double> xyz = {-2, 0, 0, 1, 0, 0, 2, 0, 0, -1, 0, 0};
  const std::vector<int32_t> type = {1, 1, 1, 1}, pairs = {0, 1, 1, 2, 3, 0};
  ParticleView p = test::view_of(xyz, type);
  p.bonds.count = 3, p.bonds.atoms = pairs.data();
  std::vector<Sphere> spheres;
  pack_spheres(p, a, spheres);
  ASSERT_EQ(spheres.size(), 2u);
  EXPECT_GT(spheres[0].x, 0);
  EXPECT_GT(spheres[1].x, 0);
  BondSet bonds;
  pack_bonds(p, a, bonds, nullptr);
  EXPECT_EQ(bonds.halves.size(), 2u);  // the bond 1-2 alone, both of whose atoms are kept
  const std::vector<double> shape = {0.5, 0.5, 0.4, 0.5, 0.5, 0.4, 0.5, 0.5, 0.4, 0.5, 0.5, 0.4},
                            quat = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  p.shape = shape.data(), p.shape_stride = 3 * sizeof(double);
  p.orientation = quat.data(), p.orientation_stride = 4 * sizeof(double);
  std::vector<Ellipsoid> ellipsoids;
  PackCounts counts;
  pack_ellipsoids(p, a, ellipsoids, nullptr, 1, nullptr, &counts);
  ASSERT_EQ(ellipsoids.size(), 2u);
  EXPECT_GT(ellipsoids[0].sphere.x, 0);
  EXPECT_GT(ellipsoids[1].sphere.x, 0);
  EXPECT_EQ(counts.skipped(), 0u);  // cut away is not left out for a fault
}

// A periodic image is cut as its atom is: a ghost past the face (another rank's copy of a bond's
// partner, as LAMMPS maps it) is tested where its atom lies in the cell, so that a bond is drawn
// alike on 1 and on N ranks.
TEST(Slice, AnAtomsPeriodicImageIsCutAsTheAtomIs) {
  Appearance a;
  a.bonds.draw = true;
  Slice keep_right;
  keep_right.point[0] = 5, keep_right.normal[0] = 1, keep_right.normal[2] = 0;  // keeps x >= 5
  a.slices = {keep_right};
  Box box;
  box.hi = {10, 10, 10};
  box.periodic = {true, true, true};
  // Own atom A at x 9.5, bonded to B at 0.5 (cut), whose image at 10.5 is the ghost this rank
  // holds; and the other way round: own C at 0.5 (cut) with D's image at -0.5 (D at 9.5, kept).
  const std::vector<double> xyz = {9.5, 2, 2, 0.5, 6, 6, 10.5, 2, 2, -0.5, 6, 6};
  const std::vector<int32_t> type = {1, 1, 1, 1}, pairs = {0, 2, 1, 3};
  ParticleView p = test::view_of(xyz, type);
  p.count = 2;
  p.bonds.count = 2, p.bonds.ghost_count = 2, p.bonds.atoms = pairs.data();
  BondSet bonds;
  pack_bonds(p, a, bonds, &box);
  EXPECT_EQ(bonds.halves.size(), 0u);  // neither bond: one of its atoms is cut
  // Triclinic: the image one cell along b = (3, 10, 0) wraps back through the tilt (taken
  // straight down in y it would lie at x 7.5, kept).
  box.tilt = {3, 0, 0};
  box.hi[0] = 13;  // the cell's bounds grow by the tilt
  const std::vector<double> tilted = {9.5, 2, 2, 4.5 + 3, 2 + 10, 2};
  const std::vector<int32_t> two = {1, 1}, pair = {0, 1};
  ParticleView q = test::view_of(tilted, two);
  q.count = 1;
  q.bonds.count = 1, q.bonds.ghost_count = 1, q.bonds.atoms = pair.data();
  pack_bonds(q, a, bonds, &box);
  EXPECT_EQ(bonds.halves.size(), 0u);  // the ghost is B at 4.5 2 2, one cell up: cut
}

TEST(Slice, TheDeckSaysWhatIsWrong) {
  Settings s;
  apply_settings(std::vector<std::string>{"slice", "1", "2", "3", "0", "0", "-4", "slice", "0", "0",
                                          "0", "1", "1", "0", "width", "2"},
                 s);
  ASSERT_EQ(s.appearance.slices.size(), 2u);
  EXPECT_DOUBLE_EQ(s.appearance.slices[0].normal[2], -1);  // made a unit vector
  EXPECT_DOUBLE_EQ(s.appearance.slices[0].point[1], 2);
  EXPECT_DOUBLE_EQ(s.appearance.slices[1].width, 2);
  EXPECT_NEAR(s.appearance.slices[1].normal[0], 1 / std::sqrt(2.0), 1e-15);
  apply_settings(std::vector<std::string>{"slice", "none"}, s);
  EXPECT_TRUE(s.appearance.slices.empty());
  auto refused = [](std::vector<std::string> words, const std::string& expected) {
    Settings t;
    try {
      apply_settings(words, t);
      ADD_FAILURE() << "accepted: " << expected;
    } catch (const SettingsError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  refused({"slice", "0", "0", "0", "0", "0", "0"}, "the normal 0 0 0 has no direction");
  refused({"slice", "0", "0", "0", "0", "0", "1", "width", "0"}, "width 0 keeps nothing");
  refused({"slice", "0", "0", "0", "0", "1"}, "needs the plane's normal");
  refused({"slice", "0", "0", "z", "0", "0", "1"}, "must be a number, got 'z'");
}

}  // namespace
}  // namespace osao
