// Bad particle data through the C API: what is left out is counted, said once per frame (log
// line and callback) and listed in the manifest, and the frame is still written, showing the
// rest exactly as if the bad particles had not been there.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "osao/osao.h"
#include "test_util.h"

namespace {

namespace fs = std::filesystem;
using osao::test::pixels;

// 6 x 6 x 6 particles in a box periodic in x and y, fixed in z, with per-particle radii.
struct Crystal {
  std::vector<double> xyz, radius;
  std::vector<int32_t> type;
  std::vector<uint8_t> mask;
  osao_box box{{0, 0, 0}, {6, 6, 6}, {1, 1, 0}};
  Crystal() {
    for (int k = 0; k < 6; ++k)
      for (int j = 0; j < 6; ++j)
        for (int i = 0; i < 6; ++i) {
          for (double v : {0.5 + i, 0.5 + j, 0.5 + k}) xyz.push_back(v);
          type.push_back(1 + (i + j + k) % 2);
          radius.push_back(0.45);
        }
    mask.assign(type.size(), 1);
  }
  osao_particles view() const {
    osao_particles p = osao::test::particles_of(xyz, type);
    p.radius = radius.data(), p.radius_stride = 8;
    p.mask = mask.data(), p.mask_stride = 1;
    return p;
  }
};

struct Said {
  std::vector<std::string> messages;
  std::vector<osao_status> statuses;
};

void collect(osao_status status, const char* message, void* user) {
  auto* s = static_cast<Said*>(user);
  s->messages.push_back(message);
  s->statuses.push_back(status);
}

// A context drawing into `dir`, its messages into `said`; `words`: more deck settings.
osao_context* start(const fs::path& dir, Said& said, const std::string& words = "") {
  osao_context* c = nullptr;
  std::string deck = "size 96 64 log none every 1 view 60 30 " + words + "\noutput " +
                     (dir / "f.*.png").string() + "\n";
  EXPECT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK)
      << osao_last_error(nullptr);
  if (c) osao_set_error_callback(c, collect, &said);
  return c;
}

std::vector<std::string> manifest_lines(const fs::path& dir) {
  std::vector<std::string> lines;
  std::ifstream in(dir / "f.jsonl");
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(BadParticles, SkippedCountedReportedAndTheRestDrawnAsWithoutThem) {
  const double nan = std::nan(""), inf = HUGE_VAL;
  Crystal bad;
  // Each entry: particle index and what is wrong with it.
  const std::vector<size_t> nonfinite = {3, 40, 77, 101}, radius = {5, 50, 90, 120, 150},
                            outside = {7, 60};
  bad.xyz[3 * 3 + 0] = nan;
  bad.xyz[3 * 40 + 1] = inf;
  bad.xyz[3 * 77 + 2] = -inf;
  bad.xyz[3 * 101 + 0] = 1e31;  // beyond float range
  bad.radius[5] = 0;
  bad.radius[50] = -1;
  bad.radius[90] = nan;
  bad.radius[120] = inf;
  bad.radius[150] = 7;       // larger than the whole box (longest edge 6)
  bad.xyz[3 * 7 + 2] = 13;   // beyond the fixed z side by more than a box edge
  bad.xyz[3 * 60 + 2] = -7;  // and below
  // Not bad: slightly beyond the fixed side (as between LAMMPS reneighborings), and far beyond
  // a periodic side: drawn, the latter wrapped back to where it was.
  Crystal clean;
  bad.xyz[3 * 200 + 2] = clean.xyz[3 * 200 + 2] = 6.3;
  bad.xyz[3 * 30 + 0] += 6.0 * 1000;
  bad.xyz[3 * 31 + 1] -= 6.0 * 77;
  // The reference: the clean crystal with the bad particles masked out (masking is not counted).
  for (const auto* list : {&nonfinite, &radius, &outside})
    for (size_t i : *list) clean.mask[i] = 0;

  fs::path d = osao::test::fresh_dir("bad_particles"), e = osao::test::fresh_dir("bad_clean");
  Said said, quiet;
  osao_context* c = start(d, said);
  osao_context* reference = start(e, quiet);
  ASSERT_TRUE(c && reference);
  osao_particles p = bad.view(), q = clean.view();
  EXPECT_EQ(osao_execute(c, 0, 0, &p, &bad.box), OSAO_OK);
  EXPECT_EQ(osao_execute(c, 1, 0, &p, &bad.box), OSAO_OK);
  EXPECT_EQ(osao_execute(reference, 0, 0, &q, &clean.box), OSAO_OK);
  osao_finalize(c);
  osao_finalize(reference);

  // Once per frame, as a warning (OSAO_OK: the frame was written).
  ASSERT_EQ(said.messages.size(), 2u);
  EXPECT_EQ(said.statuses[0], OSAO_OK);
  EXPECT_EQ(said.messages[0],
            "step 0: skipped 11 particles: 4 with a NaN, infinite or huge (>= 1e30) coordinate, 5 "
            "with a radius that is not positive, not finite or larger than the box, 2 beyond a "
            "non-periodic box side by more than the box's longest edge");
  EXPECT_EQ(said.messages[1].substr(0, 28), "step 1: skipped 11 particles");
  EXPECT_TRUE(quiet.messages.empty());
  auto lines = manifest_lines(d);
  ASSERT_EQ(lines.size(), 2u);
  // 216 handed over, 11 left out: 205 drawn.
  EXPECT_NE(lines[0].find("\"particles\":205,\"skipped\":{\"nonfinite\":4,\"radius\":5,"
                          "\"outside\":2},\"unknown_type\":0"),
            std::string::npos)
      << lines[0];
  // The same particles drawn: the same pixels (tolerance 0).
  const auto r = osao::test::compare_images(e / "f.000000000.png", d / "f.000000000.png",
                                            osao::test::Tolerance{0, 0});
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(BadParticles, TypesBeyondTheColourTableAreGreyAndSaidOncePerRun) {
  Crystal crystal;
  crystal.type[0] = 5000;
  crystal.type[1] = 0;
  crystal.type[2] = -3;
  fs::path d = osao::test::fresh_dir("bad_types");
  Said said;
  osao_context* c = start(d, said);
  ASSERT_TRUE(c);
  osao_particles p = crystal.view();
  for (int step = 0; step < 3; ++step)
    EXPECT_EQ(osao_execute(c, step, 0, &p, &crystal.box), OSAO_OK);
  osao_finalize(c);
  ASSERT_EQ(said.messages.size(), 1u);
  EXPECT_EQ(said.messages[0],
            "step 0: 3 particles have a type outside 1..1000 and are drawn grey with the default "
            "radius (said once per run)");
  auto lines = manifest_lines(d);
  ASSERT_EQ(lines.size(), 3u);
  for (const auto& line : lines) EXPECT_NE(line.find("\"unknown_type\":3"), std::string::npos);
}

TEST(BadParticles, NoParticlesGiveAnEmptyFrameNotAnError) {
  fs::path d = osao::test::fresh_dir("bad_empty");
  Said said;
  osao_context* c = start(d, said);
  ASSERT_TRUE(c);
  osao_particles none{};
  none.real = OSAO_FLOAT64;
  Crystal crystal;
  EXPECT_EQ(osao_execute(c, 0, 0, &none, &crystal.box), OSAO_OK);
  EXPECT_EQ(osao_execute(c, 1, 0, &none, nullptr), OSAO_OK);  // no box and no particles
  // Every particle left out: also an empty frame, with the count.
  std::fill(crystal.radius.begin(), crystal.radius.end(), 0.0);
  osao_particles p = crystal.view();
  EXPECT_EQ(osao_execute(c, 2, 0, &p, nullptr), OSAO_OK);
  osao_finalize(c);
  ASSERT_EQ(said.messages.size(), 1u) << said.messages[0];
  EXPECT_NE(said.messages[0].find("step 2: skipped 216 particles"), std::string::npos);
  auto lines = manifest_lines(d);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_NE(lines[0].find("\"particles\":0,"), std::string::npos);
  // Background only: the default background is black and no box outline is drawn.
  for (const char* f : {"f.000000000.png", "f.000000001.png", "f.000000002.png"}) {
    auto px = pixels(d / f);
    ASSERT_FALSE(px.empty()) << f;
    for (size_t i = 0; i < px.size(); ++i) ASSERT_EQ(px[i], 0) << f << " byte " << i;
  }
}

// A molecule in vacuum in a box shrink-wrapped around its centres (LAMMPS's `boundary s s s`):
// the box is smaller than the atoms. Their types' radii (the deck's) are drawn, and framed; a
// per-particle radius larger than the box is still a unit or column mistake, skipped.
TEST(BadParticles, ATypesRadiusLargerThanAShrinkWrappedBoxIsDrawn) {
  fs::path d = osao::test::fresh_dir("bad_shrink_wrapped");
  Said said;
  osao_context* c = start(d, said, "radius * 1.55");
  ASSERT_TRUE(c);
  std::vector<double> xyz = {0, 0, 0, 1.1, 0, 0};  // N2: 1.1 apart, each of radius 1.55
  std::vector<int32_t> type = {1, 1};
  osao_box box{{0, 0, 0}, {1.1, 1e-4, 1e-4}, {0, 0, 0}};
  osao_particles p = osao::test::particles_of(xyz, type);
  EXPECT_EQ(osao_execute(c, 0, 0, &p, &box), OSAO_OK);
  std::vector<double> radius = {1.55, 1.55};
  p.radius = radius.data(), p.radius_stride = 8;
  EXPECT_EQ(osao_execute(c, 1, 0, &p, &box), OSAO_OK);
  osao_finalize(c);
  ASSERT_EQ(said.messages.size(), 1u);
  EXPECT_NE(said.messages[0].find("step 1: skipped 2 particles: 2 with a radius"),
            std::string::npos)
      << said.messages[0];
  auto lines = manifest_lines(d);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_NE(lines[0].find("\"particles\":2,"), std::string::npos) << lines[0];
  // Drawn whole, framed with its atoms (the box alone framed a close-up of one atom's side).
  auto px = pixels(d / "f.000000000.png");
  ASSERT_EQ(px.size(), 96u * 64 * 3);
  size_t lit = 0, lit_at_edge = 0;
  for (size_t i = 0; i < px.size(); i += 3) {
    const bool on = px[i] + px[i + 1] + px[i + 2] > 0;
    const size_t x = i / 3 % 96, y = i / 3 / 96;
    lit += on, lit_at_edge += on && (x == 0 || y == 0 || x == 95 || y == 63);
  }
  EXPECT_GT(lit, 200u) << "the molecule is not drawn";
  EXPECT_EQ(lit_at_edge, 0u) << "the molecule is cut by the picture's edge";
}

// Unwrapped positions in a triclinic periodic cell (ASE's, OpenMM's): a cluster moved by whole
// cell vectors is its own periodic image, drawn where the cluster is. Wrapped by the bounding
// box's edges axis by axis it was drawn where no image of it lies.
TEST(BadParticles, ParticlesWholeCellsAwayInATriclinicBoxAreDrawnAtTheirImage) {
  fs::path d = osao::test::fresh_dir("bad_triclinic_wrap");
  Said said;
  osao_context* c = start(d, said, "size 120 90 view 0 0 box yes");
  ASSERT_TRUE(c);
  // a = (10, 0, 0), b = (5, 10, 0), c = (2, 3, 10)
  const osao_box box{{0, 0, 0}, {10, 10, 10}, {1, 1, 1}, {5, 2, 3}};
  // In 16ths: the moved positions and their images exact. Near the cell's sheared side (its x
  // range at y = 9, z = 8 is 6.1 .. 16.1): wrapped by the bounding box's x alone, +3a landed
  // outside the cell.
  std::vector<double> cluster;
  for (int i = 0; i < 30; ++i)
    for (double v : {12.0 + i / 16.0, 8.0 + ((7 * i) % 30) / 16.0, 7.0 + ((11 * i) % 30) / 16.0})
      cluster.push_back(v);
  std::vector<int32_t> type(30, 1);
  // Each further than a longest edge beyond the box (within it, drawn where it is: a molecule
  // across a face stays whole): 5b, -7c, 4c - 3a, 3a, -3a.
  const double shifts[][3] = {{0, 0, 0},        {25, 50, 0}, {-14, -21, -70},
                              {8 - 30, 12, 40}, {30, 0, 0},  {-30, 0, 0}};
  long long step = 0;
  for (const auto& t : shifts) {
    std::vector<double> moved = cluster;
    for (size_t i = 0; i < moved.size(); ++i) moved[i] += t[i % 3];
    osao_particles p = osao::test::particles_of(moved, type);
    ASSERT_EQ(osao_execute(c, step++, 0, &p, &box), OSAO_OK);
  }
  osao_finalize(c);
  const auto first = pixels(d / "f.000000000.png");
  ASSERT_FALSE(first.empty());
  for (const char* f : {"f.000000001.png", "f.000000002.png", "f.000000003.png", "f.000000004.png",
                        "f.000000005.png"})
    EXPECT_TRUE(pixels(d / f) == first) << f << " is not the cluster's picture";
}

// A type's radius ten times the box's longest edge is still a mistake (element sizes in
// Angstrom under LAMMPS's `units si`): skipped and said, as a particle's own larger than the
// box; it hid the other atoms behind one sphere, or zoomed them to nothing.
TEST(BadParticles, ATypesRadiusTenTimesTheBoxIsSkipped) {
  fs::path d = osao::test::fresh_dir("bad_type_radius");
  Said said;
  osao_context* c = start(d, said, "radius 3 1000");
  ASSERT_TRUE(c);
  Crystal crystal;
  crystal.type[7] = 3;
  osao_particles p = osao::test::particles_of(crystal.xyz, crystal.type);
  EXPECT_EQ(osao_execute(c, 0, 0, &p, &crystal.box), OSAO_OK);
  osao_finalize(c);
  ASSERT_EQ(said.messages.size(), 1u);
  EXPECT_NE(said.messages[0].find("skipped 1 particles: 1 with a radius"), std::string::npos)
      << said.messages[0];
}

// A cell sheared by more than a few edges (a long `flip no` shear) is framed whole, its particles
// small: said once, with what to do; three edges are not said. A tilt past 10^4 edges (a host's
// garbage: at 1e20 not a pixel was lit, without a word) cannot be drawn: the frame is refused.
TEST(BadParticles, ATiltOfManyEdgesIsSaidOnceAndOneOfThousandsRefused) {
  for (double xy : {3.0, 40.0, -7e4, 1e20}) {
    fs::path d = osao::test::fresh_dir("bad_tilt");
    Said said;
    osao_context* c = start(d, said);
    ASSERT_TRUE(c);
    Crystal crystal;
    crystal.box.tilt[0] = xy;
    osao_particles p = crystal.view();
    const osao_status want = std::fabs(xy) > 1e4 ? OSAO_ERROR_ARGUMENT : OSAO_OK;
    for (int step = 0; step < 2; ++step)
      EXPECT_EQ(osao_execute(c, step, 0, &p, &crystal.box), OSAO_OK) << xy;  // on_error warn
    osao_finalize(c);
    if (xy < 30 && xy > 0) {
      EXPECT_TRUE(said.messages.empty()) << said.messages[0];
      continue;
    }
    const std::string expect = want ? "osao_box: tilt xy " +
                                          std::string(xy < 0 ? "-70000" : "1e+20") +
                                          " is more than 10000 times its cell's edge (6)"
                                    : "step 0: the cell's tilt is more than 5 edges (xy 40 "
                                      "against an edge of 6): the picture frames";
    ASSERT_EQ(said.messages.size(), want ? 2u : 1u) << xy << said.messages[0];
    EXPECT_NE(said.messages[0].find(expect), std::string::npos) << said.messages[0];
    EXPECT_EQ(said.statuses[0], want);
    EXPECT_EQ(fs::exists(d / "f.000000001.png"), !want);
  }
}

}  // namespace
