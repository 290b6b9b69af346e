// Half bonds (render/frame.h Bond): their packing from a bond list (two halves per bond, the
// minimum image across periodic faces) and their pictures: silhouette, exact depth where they
// meet the spheres, colours per half, the same picture with and without occlusion culling.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "camera.h"
#include "frame/pipeline.h"
#include "particles.h"
#include "test_util.h"

namespace osao {
namespace {

using test::is_background;
using test::pixel;
using test::renderer;

// Particles at `xyz` (type 1 then 2 alternating) and bonds between the pairs given.
struct Molecule {
  std::vector<double> xyz;
  std::vector<int32_t> type;
  std::vector<int32_t> pairs;
  ParticleView view() const {
    ParticleView p = test::view_of(xyz, type);
    p.bonds.count = pairs.size() / 2;
    p.bonds.atoms = pairs.data();
    return p;
  }
};

Appearance with_bonds(double diameter = 0.6) {
  Appearance a;
  a.type_color = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  a.bonds.draw = true;
  a.bonds.diameter = diameter;
  return a;
}

TEST(BondPacking, TwoHalvesMeetAtTheMidpoint) {
  Molecule m{{-3, 0, 0, 3, 1, 0}, {1, 2}, {0, 1}};
  std::vector<Sphere> s;
  Bounds b = pack_spheres(m.view(), with_bonds(), s);
  BondSet bonds;
  PackCounts counts;
  b.add(pack_bonds(m.view(), with_bonds(), bonds, nullptr, &counts));
  EXPECT_EQ(counts.bad_bonds, 0u);
  ASSERT_EQ(bonds.halves.size(), 2u);
  ASSERT_EQ(bonds.atoms.size(), 2u);
  for (const Bond& h : bonds.halves) {
    EXPECT_FLOAT_EQ(h.end[0], 0);
    EXPECT_FLOAT_EQ(h.end[1], 0.5f);
    EXPECT_FLOAT_EQ(h.radius, 0.3f);
  }
  // Each half its atom's colour (`bond atom`).
  EXPECT_EQ(bonds.halves[0].rgba, pack_rgba(1, 0, 0));
  EXPECT_EQ(bonds.halves[1].rgba, pack_rgba(0, 1, 0));
  EXPECT_EQ(bonds.atoms[bonds.halves[0].atom].x, -3.0f);
}

TEST(BondPacking, AcrossAPeriodicFaceEachAtomGetsItsHalfInsideItsImage) {
  // Atoms 0.5 from either x face of a periodic box of 10: the bond is 1 long across the face.
  Molecule m{{0.5, 5, 5, 9.5, 5, 5}, {1, 1}, {0, 1}};
  Box box;
  box.hi = {10, 10, 10};
  box.periodic = {true, true, true};
  BondSet bonds;
  pack_bonds(m.view(), with_bonds(), bonds, &box);
  ASSERT_EQ(bonds.halves.size(), 2u);
  EXPECT_FLOAT_EQ(bonds.halves[0].end[0], 0);   // from 0.5 out through the face at 0
  EXPECT_FLOAT_EQ(bonds.halves[1].end[0], 10);  // from 9.5 out through the face at 10
  // Without periodic x the bond spans the box.
  box.periodic[0] = false;
  pack_bonds(m.view(), with_bonds(), bonds, &box);
  EXPECT_FLOAT_EQ(bonds.halves[0].end[0], 5);
  EXPECT_FLOAT_EQ(bonds.halves[1].end[0], 5);
}

TEST(BondPacking, TriclinicMinimumImage) {
  // A cell tilted by xy = 2: the image of an atom across the y face is shifted by 2 in x.
  Box box = Box::cell({0, 0, 0}, {10, 10, 10}, {2, 0, 0});
  box.periodic = {true, true, true};
  Molecule m{{5, 0.5, 5, 7, 9.5, 5}, {1, 1}, {0, 1}};
  BondSet bonds;
  pack_bonds(m.view(), with_bonds(), bonds, &box);
  ASSERT_EQ(bonds.halves.size(), 2u);
  // (7, 9.5) minus b = (2, 10) is (5, -0.5): straight down from the first atom.
  EXPECT_FLOAT_EQ(bonds.halves[0].end[0], 5);
  EXPECT_FLOAT_EQ(bonds.halves[0].end[1], 0);
}

TEST(BondPacking, MaskedDeletedAndBadBondsAreLeftOut) {
  Molecule m{{0, 0, 0, 1, 0, 0, 2, 0, 0}, {1, 1, 1}, {0, 1, 1, 2, 0, 7, 2, 2}};
  std::vector<uint8_t> mask = {1, 1, 0};
  ParticleView p = m.view();
  p.mask = mask.data();
  std::vector<int32_t> types = {1, 1, 1, 1};
  BondSet bonds;
  PackCounts counts;
  pack_bonds(p, with_bonds(), bonds, nullptr, &counts);
  EXPECT_EQ(counts.bad_bonds, 1u);     // (0, 7): no particle 7
  EXPECT_EQ(bonds.halves.size(), 2u);  // (0, 1); (1, 2) has a masked atom; (2, 2) none
  types[0] = 0;                        // LAMMPS's deleted bond
  p.bonds.type = types.data();
  pack_bonds(p, with_bonds(), bonds);
  EXPECT_EQ(bonds.halves.size(), 0u);
}

TEST(BondPacking, AGhostPartnerGivesOnlyTheOwnHalf) {
  // Two own atoms and, after them in the arrays, a ghost copy of another rank's atom.
  Molecule m{{0, 0, 0, 1, 0, 0, 2, 0, 0}, {1, 1, 1}, {0, 1, 1, 2}};
  ParticleView p = m.view();
  p.count = 2;
  p.bonds.ghost_count = 1;
  BondSet bonds;
  PackCounts counts;
  pack_bonds(p, with_bonds(), bonds, nullptr, &counts);
  EXPECT_EQ(counts.bad_bonds, 0u);
  ASSERT_EQ(bonds.halves.size(), 3u);  // both halves of (0, 1), the own half of (1, 2)
  EXPECT_EQ(bonds.atoms.size(), 2u);   // the ghost is no atom of the frame
  EXPECT_FLOAT_EQ(bonds.halves[2].end[0], 1.5f);
  p.bonds.ghost_count = 0;  // then index 2 is outside the arrays
  pack_bonds(p, with_bonds(), bonds, nullptr, &counts);
  EXPECT_EQ(counts.bad_bonds, 1u);
}

// Looking down -z at the origin, orthographic, 10 pixels a unit.
Camera top_camera() {
  ViewSettings v;
  v.explicit_camera = true;
  v.position = {0, 0, 10};
  v.look_at = {0, 0, 0};
  v.up = {0, 1, 0};
  v.ortho_width = 20;
  return make_camera(v, Box{}, 200, 100);
}

struct Drawn {
  FrameImage image;
  size_t halves;
};

Drawn draw(const Molecule& m, const Camera& cam, bool culling, AoMode ao = AoMode::off) {
  std::vector<Sphere> s;
  const Appearance a = with_bonds();
  Bounds b = pack_spheres(m.view(), a, s);
  BondSet bonds;
  b.add(pack_bonds(m.view(), a, bonds));
  RenderStyle style = test::marker_style();
  style.read_depth = true;
  style.ao = ao;
  SphereRenderer& r = renderer();
  const bool was = r.culling();
  r.set_culling(culling);
  Drawn d{r.render(s.data(), s.size(), b, cam, style, nullptr, nullptr, 0, &bonds),
          bonds.halves.size()};
  r.set_culling(was);
  return d;
}

// The pixel whose centre is world (x, y) under top_camera (x, y multiples of 0.1).
int column(double x) {
  return 100 + int(std::lround(x * 10));
}
int row(double y) {
  return 49 - int(std::lround(y * 10));
}

TEST(Bonds, CylinderBetweenSpheresHasItsSilhouetteAndExactDepth) {
  // Two atoms of radius 0.5 along x, 6 apart, a bond of radius 0.3 in the plane z = 0.
  Molecule m{{-3, 0, 0, 3, 0, 0}, {1, 2}, {0, 1}};
  const Camera cam = top_camera();
  for (bool culling : {false, true}) {
    SCOPED_TRACE(culling ? "culled" : "not culled");
    const FrameImage im = draw(m, cam, culling).image;
    for (double x : {-2.0, -1.0, 1.0, 2.0}) {
      // Inside the bond's width (0.3): covered, at the cylinder's analytic depth.
      for (double y : {-0.2, -0.1, 0.0, 0.1, 0.2}) {  // pixel centres
        ASSERT_FALSE(is_background(im, column(x), row(y))) << x << "," << y;
        const double z = std::sqrt(0.09 - y * y);
        EXPECT_NEAR(im.depth[size_t(row(y)) * 200 + column(x)], -z, 1e-4) << x << "," << y;
      }
      // Outside it: the background.
      for (double y : {-0.4, 0.4}) EXPECT_TRUE(is_background(im, column(x), row(y)));
    }
    // Each half its atom's colour: red left of the middle, green right of it.
    const uint8_t* left = pixel(im, column(-1.5), row(0));
    const uint8_t* right = pixel(im, column(1.5), row(0));
    EXPECT_GT(left[0], 2 * left[1]);
    EXPECT_GT(right[1], 2 * right[0]);
  }
}

// `bond_ao yes` adds each half's cylinder outside its atom to the density volume (the
// pipeline's, on the CPU); by default the volume holds the atoms alone.
TEST(Bonds, BondAoCountsTheCylindersInTheVolume) {
  Molecule m{{-2, 0, 0, 2, 0, 0}, {1, 2}, {0, 1}};
  Box box;
  box.lo = {-4, -4, -4}, box.hi = {4, 4, 4};
  double total[2];
  for (bool on : {false, true}) {
    Settings settings;
    settings.appearance = with_bonds(0.4);
    settings.bond_ao = on;
    FramePipeline pipeline(settings);
    pipeline.prepare(m.view(), &box);
    const DensityVolume& v = pipeline.volume();
    double sum = 0;
    for (float d : v.density) sum += d;
    total[on] = sum * v.grid.voxel_volume();
  }
  const double sphere = 4.0 / 3.0 * M_PI * 0.125, r = 0.2;
  EXPECT_NEAR(total[0], 2 * sphere, 1e-4);
  const double cylinders = 2 * M_PI * r * r * (2 - std::sqrt(0.25 - r * r));
  EXPECT_NEAR(total[1] - total[0], cylinders, 1e-4);
}

TEST(Bonds, SpheresInFrontHideTheBondAndTheBondHidesWhatIsBehind) {
  // A bond along x at z = 0; a large sphere in front of its middle, one behind its left half.
  Molecule m{{-3, 0, 0, 3, 0, 0, 0, 0, 2, -1.5, 0, -2}, {1, 2, 2, 2}, {0, 1}};
  const Camera cam = top_camera();
  const FrameImage im = draw(m, cam, false).image;
  // The middle: the sphere of radius 0.5 at z = 2, its top at 2.5.
  EXPECT_NEAR(im.depth[size_t(row(0)) * 200 + column(0)], -2.5, 1e-3);
  // Over the sphere at z = -2 the bond at depth -0.3 is in front.
  EXPECT_NEAR(im.depth[size_t(row(0)) * 200 + column(-1.5)], -0.3, 1e-3);
}

TEST(Bonds, CullingAndPerspectiveDrawTheSameBonds) {
  // A chain of 40 atoms along a helix, each bonded to the next: spheres hide bonds and bonds
  // cross in front of spheres. The culled picture (CPU visibility for the spheres, GL bonds
  // depth-tested against it) is the unculled one.
  Molecule m;
  for (int k = 0; k < 40; ++k) {
    m.xyz.insert(m.xyz.end(), {3 * std::cos(0.6 * k), 3 * std::sin(0.6 * k), 0.3 * k - 6});
    m.type.push_back(1 + k % 2);
    if (k) m.pairs.insert(m.pairs.end(), {k - 1, k});
  }
  ViewSettings v;
  v.theta = 70, v.phi = 20;
  v.zoom = 1.5;
  Box box;
  box.lo = {-4, -4, -7}, box.hi = {4, 4, 7};
  const Camera ortho = make_camera(v, box, 320, 240);
  const Drawn all = draw(m, ortho, false), culled = draw(m, ortho, true);
  EXPECT_EQ(all.halves, 78u);
  const test::Tolerance rounding{0, size_t(test::kRoundingPixels * 320 * 240)};
  const auto c = test::compare_frames(all.image, culled.image, rounding, "bonds_culling");
  EXPECT_TRUE(c.passed) << c.message;
  // The bonds show: more covered pixels than the spheres alone.
  Molecule atoms_only = m;
  atoms_only.pairs.clear();
  auto covered = [](const FrameImage& im) {
    size_t n = 0;
    for (int row = 0; row < im.height; ++row)
      for (int x = 0; x < im.width; ++x) n += !is_background(im, x, row);
    return n;
  };
  EXPECT_GT(covered(all.image), covered(draw(atoms_only, ortho, false).image) + 500);
  v.projection = Projection::perspective;
  const FrameImage persp = draw(m, make_camera(v, box, 320, 240), false).image;
  EXPECT_GT(covered(persp), 5000u);
  write_image(test::output_path("bonds_helix_persp.png"), persp);
  write_image(test::output_path("bonds_helix.png"), all.image);
}

}  // namespace
}  // namespace osao

namespace osao {
namespace {

// Through the C API: the deck's `bond` draws the bonds handed to osao_execute_bonded, and a
// bond naming no particle is reported, not drawn.
TEST(BondsApi, DeckBondDrawsTheBondsOfExecuteBonded) {
  const auto dir = test::fresh_dir("api_bonds");
  std::vector<double> xyz = {3.5, 5, 5, 6.5, 5, 5};
  std::vector<int32_t> type = {1, 2}, pairs = {0, 1, 0, 9};
  osao_particles p = test::particles_of(xyz, type);
  osao_box box{{0, 0, 0}, {10, 10, 10}, {1, 1, 1}, {0, 0, 0}};
  osao_bonds bonds{};
  bonds.count = 1, bonds.atoms = pairs.data(), bonds.stride = 8;
  std::vector<uint8_t> with, without;
  for (const char* bond : {"bond atom 0.5", "bond none"}) {
    const std::string name = bond[5] == 'a' ? "with" : "without";
    const std::string deck = std::string("size 100 100 log none every 1 ao off view 0 0\n") + bond +
                             "\noutput " + (dir / name).string() + ".*.png\n";
    osao_context* c = nullptr;
    ASSERT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK)
        << osao_last_error(nullptr);
    ASSERT_EQ(osao_execute_bonded(c, 0, 0, &p, &bonds, &box), OSAO_OK) << osao_last_error(c);
    ASSERT_EQ(osao_finalize(c), OSAO_OK);
    (bond[5] == 'a' ? with : without) = test::pixels(dir / (name + ".000000000.png"));
  }
  ASSERT_EQ(with.size(), without.size());
  ASSERT_FALSE(with.empty());
  // The middle row between the atoms: the bond is there with `bond atom`, not with `bond none`.
  const size_t channels = with.size() / (100 * 100), middle = (50 * 100 + 50) * channels;
  EXPECT_NE(std::vector<uint8_t>(with.begin() + middle, with.begin() + middle + 3),
            std::vector<uint8_t>(without.begin() + middle, without.begin() + middle + 3));

  // A bond to particle 9 of 2 is said, and the frame still drawn.
  bonds.count = 2;
  std::string said;
  const std::string deck =
      "size 64 64 every 1 ao off bond atom 0.5\noutput " + (dir / "bad").string() + ".*.png\n";
  osao_context* c = nullptr;
  ASSERT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK);
  osao_set_error_callback(
      c,
      [](osao_status, const char* message, void* into) {
        *static_cast<std::string*>(into) += message;
      },
      &said);
  EXPECT_EQ(osao_execute_bonded(c, 0, 0, &p, &bonds, &box), OSAO_OK);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  EXPECT_NE(said.find("skipped 1 bonds that name a particle outside the arrays"), std::string::npos)
      << said;
}

TEST(BondsApi, BadBondDescriptionsAreRefused) {
  std::vector<double> xyz = {2, 5, 5, 8, 5, 5};
  std::vector<int32_t> type = {1, 2};
  osao_particles p = test::particles_of(xyz, type);
  const std::string deck = "size 32 32 log none every 1 on_error abort bond atom 0.5\noutput " +
                           (test::fresh_dir("api_bad_bonds") / "f").string() + ".*.png\n";
  osao_context* c = nullptr;
  ASSERT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK)
      << osao_last_error(nullptr);
  osao_bonds bonds{};
  bonds.count = 1;  // no atoms
  EXPECT_EQ(osao_execute_bonded(c, 0, 0, &p, &bonds, nullptr), OSAO_ERROR_ARGUMENT);
  EXPECT_NE(std::string(osao_last_error(c)).find("osao_bonds: atoms must not be NULL"),
            std::string::npos)
      << osao_last_error(c);
  // A count of 2^62 ended the process (std::length_error out of an OpenMP region); a ghost
  // count of 2^62 was said as "cannot allocate memory for 2 particles".
  const int32_t pair[2] = {0, 1};
  bonds.atoms = pair, bonds.stride = 8;
  bonds.count = size_t(1) << 62;
  EXPECT_EQ(osao_execute_bonded(c, 1, 0, &p, &bonds, nullptr), OSAO_ERROR_ARGUMENT);
  EXPECT_NE(std::string(osao_last_error(c)).find("osao_bonds.count (4611686018427387904)"),
            std::string::npos)
      << osao_last_error(c);
  bonds.count = 1, bonds.ghost_count = size_t(1) << 62;
  EXPECT_EQ(osao_execute_bonded(c, 2, 0, &p, &bonds, nullptr), OSAO_ERROR_ARGUMENT);
  EXPECT_NE(std::string(osao_last_error(c)).find("osao_bonds.ghost_count (4611686018427387904)"),
            std::string::npos)
      << osao_last_error(c);
  bonds.ghost_count = 0;
  EXPECT_EQ(osao_execute_bonded(c, 3, 0, &p, &bonds, nullptr), OSAO_OK) << osao_last_error(c);
  osao_finalize(c);
}

}  // namespace
}  // namespace osao
