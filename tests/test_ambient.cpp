// Object-space ambient occlusion: the GPU volume matches the CPU one, and the ambient factor
// behaves as the density says: near 1 for a lone sphere, darker in dense surroundings and in pits,
// in [0, 1] whatever the density, and periodic faces as dark as the bulk.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "camera.h"
#include "density_volume.h"
#include "frame/pipeline.h"
#include "particles.h"
#include "scenes.h"
#include "test_util.h"

namespace osao {
namespace {

using test::renderer;

constexpr double kSphere = 4.0 / 3.0 * M_PI;
constexpr double kFcc = 1.6796;  // scenes::fcc_block's lattice constant

// Looking down -z at (cx, cy, 0), orthographic, `width` world units across.
Camera top_camera(double cx, double cy, double width, int w, int h) {
  ViewSettings v;
  v.explicit_camera = true;
  v.position = {cx, cy, 100};
  v.look_at = {cx, cy, 0};
  v.up = {0, 1, 0};
  v.ortho_width = width;
  return make_camera(v, Box{}, w, h);
}

// World x, y of pixel (x, row) of a top_camera view (as test_render's dx_of / dy_of).
double world_x(const Camera& c, int x) {
  return c.center.x + (x - c.width / 2) * c.pixel_size;
}
double world_y(const Camera& c, int row) {
  return c.center.y + ((c.height - 1 - row) - c.height / 2) * c.pixel_size;
}

Bounds bounds_of(const std::vector<Sphere>& s) {
  Bounds b;
  for (const auto& p : s) b.add(p.x, p.y, p.z, p.radius);
  return b;
}

// Positions (x y z per particle) of spheres of radius 0.5.
struct Atoms {
  std::vector<double> xyz;
  size_t count() const { return xyz.size() / 3; }
  void add(double x, double y, double z) { xyz.insert(xyz.end(), {x, y, z}); }
};

// An fcc lattice of nx x ny x nz cells from the origin, shifted by a quarter cell so that no
// site lies on a face of a voxel one cell wide.
Atoms fcc(int nx, int ny, int nz) {
  static const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  Atoms s;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k)
        for (const auto& b : basis)
          s.add((i + b[0] + 0.25) * kFcc, (j + b[1] + 0.25) * kFcc, (k + b[2] + 0.25) * kFcc);
  return s;
}

// Packs the atoms (radius 0.5) and builds their volume on the CPU.
DensityVolume volume_of(const Atoms& a, const VolumeGrid& grid, std::vector<Sphere>* out = nullptr,
                        float g = 1) {
  ParticleView view;
  view.count = a.count();
  view.x = &a.xyz[0], view.y = &a.xyz[1], view.z = &a.xyz[2];
  view.position_stride = 24;
  DensityVolume volume;
  volume.grid = grid;
  std::vector<Sphere> s;
  pack_spheres(view, Appearance{}, s, &volume, g);
  if (out) *out = std::move(s);
  return volume;
}

RenderStyle ao_style(AoMode mode, float strength = 1) {
  RenderStyle s = test::marker_style();
  s.shade = ShadeMode::ao;
  s.ao = mode;
  s.ao_strength = strength;
  s.read_ambient = true;
  s.read_depth = true;
  return s;
}

struct Stats {
  double mean = 0, min = 1e30, max = -1e30;
  int n = 0;
};

// Mean, min and max of the finite ambient values at the pixels where `keep(x, row)` holds.
template <typename Keep>
Stats ambient_stats(const FrameImage& im, Keep keep) {
  Stats s;
  double sum = 0;
  for (int row = 0; row < im.height; ++row)
    for (int x = 0; x < im.width; ++x) {
      float a = im.ambient[size_t(row) * im.width + x];
      if (!std::isfinite(a) || !keep(x, row)) continue;
      sum += a;
      s.min = std::min(s.min, double(a));
      s.max = std::max(s.max, double(a));
      ++s.n;
    }
  s.mean = s.n ? sum / s.n : NAN;
  return s;
}
Stats ambient_stats(const FrameImage& im) {
  return ambient_stats(im, [](int, int) { return true; });
}

// The ambient factor over one sphere `probe`, seen from the top, shaded by the volume of
// (possibly) other spheres: the volume decides the factor, the probe only where it is sampled.
Stats probe(const Sphere& probe, const DensityVolume& volume, AoMode mode) {
  renderer().set_volume(volume);
  Camera cam = top_camera(probe.x, probe.y, 2.4 * probe.radius, 48, 48);
  std::vector<Sphere> one = {probe};
  FrameImage im = renderer().render(one.data(), 1, bounds_of(one), cam, ao_style(mode));
  return ambient_stats(im);
}

class Ambient : public ::testing::Test {
 protected:
  // The renderer is shared by every GL test and cannot drop a volume: leave an empty one, whose
  // factor is exactly 1, so that later tests' pictures are unshaded.
  // Later tests share the renderer: they must not be shaded with this test's volume.
  void TearDown() override { renderer().drop_volume(); }
};

// Splats 20,000 random spheres (radii 0.3 to 0.7) of a partially periodic box on the CPU and on
// the GPU and compares the volumes voxel by voxel. Particles reach 3 units beyond the box on the
// non-periodic axis (clamped), beyond hi on the periodic ones (wrapped to the first voxels), and,
// with `below_lo`, below lo on the periodic ones too (wrapped to the last voxels).
void expect_gpu_volume_matches_cpu(bool below_lo, Splat splat = Splat::voxel) {
  Box box;
  box.lo = {-2, 0, 1};
  box.hi = {28, 20, 26};
  box.periodic = {true, false, true};
  VolumeGrid grid = make_volume_grid(box, 0.5, {0, 0, 0}, splat);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ur(0.3, 0.7);
  std::vector<float> xyzr;
  const size_t n = 20000;
  std::vector<uint32_t> count(grid.size(), 0);
  auto dims = grid.dims();
  while (xyzr.size() < 4 * n) {
    float p[3];
    int idx[3][2];  // the voxels it adds to, per axis (both the same for the voxel splat)
    bool clear = true;
    for (int a = 0; a < 3; ++a) {
      double from = grid.periodic[a] && !below_lo ? box.lo[a] : box.lo[a] - 3;
      std::uniform_real_distribution<double> u(from, box.hi[a] + 3);
      p[a] = float(u(rng));
      double v = (double(p[a]) - grid.lo[a]) / grid.voxel[a];
      // The CPU finds the voxel (and the trilinear corner, at v - 0.5) in double, the GPU in
      // float: keep 1e-3 voxel (>> float error of ~1e-6 voxel) away from where the two may round
      // to different sides.
      double f = v - std::floor(v), h = v - 0.5 - std::floor(v - 0.5);
      clear = clear && f > 1e-3 && f < 1 - 1e-3 && h > 1e-3 && h < 1 - 1e-3;
      int i = int(std::floor(v)), k = int(std::floor(v - 0.5)), c = grid.cells[a];
      auto wrap = [c](int j) { return ((j % c) + c) % c; };
      if (splat == Splat::voxel) {
        idx[a][0] = idx[a][1] = grid.periodic[a] ? wrap(i) : std::clamp(i, 0, c - 1) + 1;
      } else {
        idx[a][0] = grid.periodic[a] ? wrap(k) : std::clamp(k, -1, c) + 1;
        idx[a][1] = grid.periodic[a] ? wrap(k + 1) : std::clamp(k + 1, -1, c) + 1;
      }
    }
    if (!clear) continue;
    xyzr.insert(xyzr.end(), {p[0], p[1], p[2], float(ur(rng))});
    for (int corner = 0; corner < 8; ++corner) {
      if (splat == Splat::voxel && corner) break;
      int x = idx[0][corner & 1], y = idx[1][corner >> 1 & 1], z = idx[2][corner >> 2];
      ++count[x + size_t(dims[0]) * (y + size_t(dims[1]) * z)];
    }
  }
  ParticleView view;
  view.count = n;
  view.real = Real::f32;
  view.x = &xyzr[0], view.y = &xyzr[1], view.z = &xyzr[2], view.radius = &xyzr[3];
  view.position_stride = view.radius_stride = 16;
  for (float g : {1.0f, 2.5f}) {
    DensityVolume cpu;
    cpu.grid = grid;
    std::vector<Sphere> s;
    pack_spheres(view, Appearance{}, s, &cpu, g);
    ASSERT_EQ(s.size(), n);
    renderer().build_volume(s.data(), s.size(), grid, g);
    VolumeData gpu = renderer().read_volume();
    ASSERT_EQ(gpu.size(), cpu.density.size());
    int bad = 0;
    double worst = 0;  // in units of the tolerance
    for (size_t v = 0; v < gpu.size(); ++v) {
      double c = cpu.density[v];
      double tol = 1e-5 * std::max(1.0, std::abs(c)) + count[v] * std::ldexp(1.0, -20);
      double err = std::abs(gpu[v] - c);
      worst = std::max(worst, err / tol);
      if (err > tol && ++bad <= 5)
        ADD_FAILURE() << "voxel " << v % dims[0] << "," << v / dims[0] % dims[1] << ","
                      << v / dims[0] / dims[1] << ": cpu " << c << " gpu " << gpu[v] << " ("
                      << count[v] << " particles), g " << g;
    }
    EXPECT_EQ(bad, 0) << "of " << gpu.size() << " voxels, g " << g;
    EXPECT_LT(worst, 1.0) << "worst error / tolerance, g " << g;
  }
}

// The GPU splat equals the CPU splat voxel by voxel. Tolerance 1e-5 * max(1, |v|): float sums on
// both sides (~1e-7 relative per addition); plus 2^-20 per particle in the voxel: the GPU rounds
// each particle's contribution to its fixed point of 2^-20 (error <= 2^-21 each, doubled for the
// float evaluation of r^3 * s before rounding).
TEST_F(Ambient, GpuVolumeMatchesCpuVolume) {
  expect_gpu_volume_matches_cpu(false);
}

// The same with particles below lo on the periodic axes (index < 0 before wrapping).
// Particles below lo on a periodic axis wrap to the last voxels on the GPU too (GLSL leaves %
// undefined for negative operands, so splat.comp must not rely on it).
TEST_F(Ambient, GpuVolumeWrapsLikeCpuVolume) {
  expect_gpu_volume_matches_cpu(true);
}

// The default trilinear (cloud-in-cell) splat: the GPU follows the grid's splat mode. Particles
// within half a voxel above lo already share with the voxel across the periodic face (k = -1).
// The default (trilinear) splat shares weight across the lower periodic faces: both sides agree.
TEST_F(Ambient, GpuTrilinearVolumeMatchesCpuVolume) {
  expect_gpu_volume_matches_cpu(false, Splat::trilinear);
}
// Trilinear splat with particles outside the box on periodic axes.
TEST_F(Ambient, GpuTrilinearVolumeWrapsLikeCpuVolume) {
  expect_gpu_volume_matches_cpu(true, Splat::trilinear);
}

// A volume whose sums would not fit this GL's largest shader storage block is refused with the
// way out, before anything is allocated (the automatic grid of millions of particles with
// `cone_levels 7` passes llvmpipe's 128 MB).
TEST_F(Ambient, GpuVolumeLargerThanAStorageBlockIsRefused) {
  ASSERT_GT(renderer().max_volume_edge(), 0);  // the renderer's context made current
  GLint64 block = 0;
  glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &block);
  ASSERT_GT(block, 0);
  VolumeGrid grid;
  grid.cells = {1024, 1024, int(block / (4 << 20)) + 1};  // one layer of 1024^2 more than fits
  Sphere one{1, 1, 1, 0.5f, 0xffffffffu};
  try {
    renderer().build_volume(&one, 1, grid);
    FAIL() << "no error for " << grid.size() << " voxels";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("volume_gen cpu"), std::string::npos) << e.what();
  }
}

// A sphere alone in a big box is lit almost fully: only its own voxel(s) hold density, and the
// fetches, half a voxel outside its surface, see at most a trilinear weight of that voxel.
TEST_F(Ambient, IsolatedSphereIsNearlyUnoccluded) {
  Box box;
  box.hi = {40, 40, 40};
  for (Splat splat : {Splat::voxel, Splat::trilinear}) {
    VolumeGrid grid = make_volume_grid(box, 0.5, {0, 0, 0}, splat);
    const double edge = grid.voxel[0];                         // cubic here: 40 / lround(40 / edge)
    const double own = kSphere * 0.125 / grid.voxel_volume();  // its whole volume in one voxel
    // Fetches lie r + edge / 2 from the centre (fragment: from the surface along the normal;
    // vertex: along the axes), t = 0.5 / edge + 0.5 voxels.
    const double t = 0.5 / edge + 0.5;
    const int i = grid.cells[0] / 2;
    for (AoMode mode : {AoMode::fragment, AoMode::vertex}) {
      // At its voxel's centre, all of its volume is in that voxel (both splats), and each fetch
      // point has a trilinear weight of at most 1 - t on it (the maximum is on an axis).
      // At a voxel corner, a weight can approach 1 (voxel splat) or the volume is shared by 8
      // voxels (trilinear splat): the bound is the density itself (weights sum to 1).
      // Slack 2e-3: the GPU's filter weights are quantised (8 bits on common hardware and on
      // llvmpipe: 1/256 of the ~0.1 density = 4e-4), plus float rounding.
      struct Case {
        double at, bound;
      };
      for (Case c :
           {Case{(i + 0.5) * edge, 1 - (1 - t) * own - 2e-3}, Case{i * edge, 1 - own - 2e-3}}) {
        Atoms a;
        a.add(c.at, c.at, c.at);
        std::vector<Sphere> s;
        DensityVolume v = volume_of(a, grid, &s);
        Stats st = probe(s[0], v, mode);
        SCOPED_TRACE(testing::Message() << "at " << c.at << " mode " << int(mode) << " splat "
                                        << int(splat) << ": " << st.min << ".." << st.max);
        EXPECT_GT(st.n, 1000);  // 48 x 48 pixels of 1/40 unit: the disc covers ~1250
        EXPECT_GE(st.min, c.bound);
        // The default (trilinear) splat keeps a lone sphere near 1 wherever it sits; the voxel
        // splat, with its whole volume in one voxel of 1.5 diameters, reaches 0.85 at a corner.
        if (splat == Splat::trilinear || c.at != i * edge) EXPECT_GE(st.min, 0.9);
        EXPECT_LE(st.max, 1.0);
      }
    }
  }
}

// Probes in an fcc block's volume: a sphere in the bulk is darker than one on the top face,
// which is darker than one alone; one in a spherical cavity is brighter than the bulk. Both modes.
TEST_F(Ambient, DenseSurroundingsAreDarker) {
  Atoms block = fcc(10, 10, 10);  // 4000 atoms, 16.8 across
  Box box;
  box.hi = {10 * kFcc, 10 * kFcc, 10 * kFcc};
  VolumeGrid grid = make_volume_grid(box, 0.5);  // 9 voxels of 1.87
  const double mid = 5 * kFcc;
  // The bulk probe: the site nearest the centre; the surface probe: on the top layer, mid face.
  auto nearest = [&](const Atoms& s, double x, double y, double z) {
    size_t best = 0;
    double d2 = 1e30;
    for (size_t i = 0; i < s.count(); ++i) {
      double d = std::pow(s.xyz[3 * i] - x, 2) + std::pow(s.xyz[3 * i + 1] - y, 2) +
                 std::pow(s.xyz[3 * i + 2] - z, 2);
      if (d < d2) d2 = d, best = i;
    }
    return Sphere{float(s.xyz[3 * best]), float(s.xyz[3 * best + 1]), float(s.xyz[3 * best + 2]),
                  0.5f, pack_rgba(1, 1, 1)};
  };
  Sphere bulk = nearest(block, mid, mid, mid), top = nearest(block, mid, mid, 10 * kFcc);
  // The block with a cavity of radius 2 around a sphere at its centre: its first two neighbour
  // shells (1.19 and 1.68 away) are gone.
  Atoms cavity;
  for (size_t i = 0; i < block.count(); ++i) {
    const double* p = &block.xyz[3 * i];
    if (std::pow(p[0] - mid, 2) + std::pow(p[1] - mid, 2) + std::pow(p[2] - mid, 2) > 4)
      cavity.add(p[0], p[1], p[2]);
  }
  cavity.add(mid, mid, mid);
  Atoms alone;
  alone.add(mid, mid, mid);
  Sphere centre{float(mid), float(mid), float(mid), 0.5f, pack_rgba(1, 1, 1)};
  DensityVolume v_block = volume_of(block, grid), v_cavity = volume_of(cavity, grid),
                v_alone = volume_of(alone, grid);
  for (AoMode mode : {AoMode::fragment, AoMode::vertex}) {
    Stats in_bulk = probe(bulk, v_block, mode), on_top = probe(top, v_block, mode),
          in_cavity = probe(centre, v_cavity, mode), by_itself = probe(centre, v_alone, mode);
    SCOPED_TRACE(testing::Message()
                 << "mode " << int(mode) << ": bulk " << in_bulk.mean << " top " << on_top.mean
                 << " cavity " << in_cavity.mean << " alone " << by_itself.mean);
    // Margins of 0.1: about a quarter of the bulk density's effect (0.44); measured 0.25 to 0.30
    // (bulk / top), 0.21 to 0.26 (bulk / cavity), 0.15 to 0.19 (cavity / alone).
    EXPECT_LT(in_bulk.mean, on_top.mean - 0.1);
    EXPECT_LT(in_bulk.mean, in_cavity.mean - 0.1);
    EXPECT_LT(in_cavity.mean, by_itself.mean - 0.1);
    // Margin 0.05 only: seen from the top, a top-face sphere's fetches near its apex look out
    // into the empty border; only those near its rim see the block (measured 0.105 fragment,
    // 0.15 vertex).
    EXPECT_LT(on_top.mean, by_itself.mean - 0.05);
    // The lone sphere is much brighter than the dense case: most of the bulk density's 0.44
    // (measured 0.41).
    EXPECT_GT(by_itself.mean - in_bulk.mean, 0.3);
  }
}

// An fcc slab of 16 x 16 x 6 cells with a hemispherical pit of radius 5 dug into the middle of
// its top face, and its box.
constexpr int kSlabCells = 16, kSlabLayers = 6;
constexpr double kSlabWidth = kSlabCells * kFcc, kSlabTop = kSlabLayers * kFcc, kPit = 5;
Atoms pit_slab(Box& box) {
  const double cx = kSlabWidth / 2;
  Atoms slab = fcc(kSlabCells, kSlabCells, kSlabLayers), dug;
  for (size_t i = 0; i < slab.count(); ++i) {
    const double* p = &slab.xyz[3 * i];
    if (std::pow(p[0] - cx, 2) + std::pow(p[1] - cx, 2) + std::pow(p[2] - kSlabTop, 2) >
        kPit * kPit)
      dug.add(p[0], p[1], p[2]);
  }
  box = Box();
  box.hi = {kSlabWidth, kSlabWidth, kSlabTop};
  return dug;
}

// A hemispherical pit dug into the top face of an fcc slab is darker than the flat face around
// it. The volume is built on the GPU here.
TEST_F(Ambient, PitIsDarkerThanFlatSurface) {
  const int nz = kSlabLayers;
  const double width = kSlabWidth, top = kSlabTop, cx = width / 2, pit = kPit;
  Box box;
  const Atoms dug = pit_slab(box);
  VolumeGrid grid = make_volume_grid(box, 0.5);
  std::vector<Sphere> s;
  volume_of(dug, grid, &s);
  renderer().build_volume(s.data(), s.size(), grid);
  Camera cam = top_camera(cx, cx, width, 200, 200);
  FrameImage im =
      renderer().render(s.data(), s.size(), bounds_of(s), cam, ao_style(AoMode::fragment));
  const double top_atoms = (nz - 1 + 0.75) * kFcc + 0.5;  // highest point of the top layer
  auto radius_of = [&](int x, int row) {
    return std::hypot(world_x(cam, x) - cx, world_y(cam, row) - cx);
  };
  // Pit: the floor and lower walls within 3 of the axis. Flat: the top layer's caps (hits
  // within 0.3 of its highest point), 3 to 7 units outside the rim, away from the slab's edges.
  Stats in_pit = ambient_stats(im, [&](int x, int row) { return radius_of(x, row) < pit - 2; });
  Stats flat = ambient_stats(im, [&](int x, int row) {
    double r = radius_of(x, row), z = -im.depth[size_t(row) * im.width + x];
    return r > pit + 3 && r < pit + 7 && z > top_atoms - 0.3;
  });
  SCOPED_TRACE(testing::Message() << "pit " << in_pit.mean << " (" << in_pit.n << " px), flat "
                                  << flat.mean << " (" << flat.n << " px)");
  EXPECT_GT(in_pit.n, 500);
  EXPECT_GT(flat.n, 500);
  // Margin 0.05: half the measured 0.11 (pit 0.78, flat 0.89); the voxels (1.5 diameters) are
  // coarse against the pit (radius 5), which the trilinear filter smooths.
  EXPECT_LT(in_pit.mean, flat.mean - 0.05);
}

// The default picture against `ao off` on the same slab and pit: the caps of the top layer,
// open to the sky and the key light, keep the light they have without AO (as dump image
// draws them), while the pit darkens. Once the AO took half the light of every open face.
TEST_F(Ambient, OpenFacesKeepTheirLightAndThePitDarkens) {
  const int nz = kSlabLayers;
  const double width = kSlabWidth, top = kSlabTop, cx = width / 2, pit = kPit;
  Box box;
  const Atoms dug = pit_slab(box);
  std::vector<Sphere> s;
  volume_of(dug, make_volume_grid(box, 0.5), &s);
  Camera cam = top_camera(cx, cx, width, 200, 200);
  RenderStyle lit = test::marker_style();  // the defaults: vertex_cones, lit, ao_gain
  lit.read_depth = true;
  RenderStyle off = lit;
  off.ao = AoMode::off;
  renderer().build_volume(s.data(), s.size(), make_volume_grid(box, 0.5));
  const FrameImage with = renderer().render(s.data(), s.size(), bounds_of(s), cam, lit);
  const FrameImage without = renderer().render(s.data(), s.size(), bounds_of(s), cam, off);
  const double top_atoms = (nz - 1 + 0.75) * kFcc + 0.5;
  std::vector<double> flat, in_pit;
  for (int row = 0; row < cam.height; ++row)
    for (int x = 0; x < cam.width; ++x) {
      if (test::is_background(with, x, row, lit)) continue;
      const uint8_t *a = test::pixel(with, x, row), *b = test::pixel(without, x, row);
      const double lit_without = b[0] + b[1] + b[2];
      if (lit_without < 60) continue;  // facing away from every light: no ratio to speak of
      const double ratio = (a[0] + a[1] + a[2]) / lit_without;
      const double r = std::hypot(world_x(cam, x) - cx, world_y(cam, row) - cx);
      const double z = -with.depth[size_t(row) * with.width + x];
      if (r > pit + 3 && r < pit + 7 && z > top_atoms - 0.3) flat.push_back(ratio);
      if (r < pit - 2) in_pit.push_back(ratio);
    }
  ASSERT_GT(flat.size(), 500u);
  ASSERT_GT(in_pit.size(), 200u);
  std::sort(flat.begin(), flat.end());
  double pit_mean = 0;
  for (double v : in_pit) pit_mean += v / in_pit.size();
  SCOPED_TRACE(testing::Message() << "open caps: median ratio " << flat[flat.size() / 2]
                                  << ", pit: mean " << pit_mean);
  EXPECT_GT(flat[flat.size() / 2], 0.97);
  EXPECT_LT(pit_mean, 0.8);
}

// The paper's modes at their default gain (1) darken the lit picture where the factor is below
// 1; at the cone modes' 2 their factor, above 0.5 nearly everywhere, drew what `ao off` draws.
TEST_F(Ambient, ThePaperModesShowTheirOcclusionAtTheirDefaultGain) {
  Box box;
  const Atoms dug = pit_slab(box);
  std::vector<Sphere> s;
  volume_of(dug, make_volume_grid(box, 0.5), &s);
  renderer().build_volume(s.data(), s.size(), make_volume_grid(box, 0.5));
  Camera cam = top_camera(kSlabWidth / 2, kSlabWidth / 2, kSlabWidth, 160, 160);
  RenderStyle off = test::marker_style();
  off.ao = AoMode::off;
  const FrameImage without = renderer().render(s.data(), s.size(), bounds_of(s), cam, off);
  for (AoMode mode : {AoMode::fragment, AoMode::vertex}) {
    for (float gain : {0.0f, 2.0f}) {  // 0: the mode's own
      RenderStyle lit = off;
      lit.ao = mode, lit.ao_gain = gain;
      const FrameImage with = renderer().render(s.data(), s.size(), bounds_of(s), cam, lit);
      double sum_with = 0, sum_without = 0;
      for (int row = 0; row < cam.height; ++row)
        for (int x = 0; x < cam.width; ++x) {
          if (test::is_background(with, x, row, lit)) continue;
          const uint8_t *a = test::pixel(with, x, row), *b = test::pixel(without, x, row);
          sum_with += a[0] + a[1] + a[2], sum_without += b[0] + b[1] + b[2];
        }
      const double ratio = sum_with / sum_without;
      SCOPED_TRACE(testing::Message() << "mode " << int(mode) << " gain " << gain);
      if (gain == 0)
        EXPECT_LT(ratio, 0.9);
      else
        EXPECT_GT(ratio, 0.97);  // why 1 is their default
    }
  }
}

// Renders 1000 spheres at one point (density ~100 there) and a row of 20 others at several
// strengths: the factor stays in [0, 1], is exactly 1 at strength 0, and is NaN exactly on the
// background.
void expect_factor_in_unit_interval(AoMode mode) {
  Atoms a;
  for (int i = 0; i < 1000; ++i) a.add(5, 5, 5);
  for (int i = 0; i < 20; ++i) a.add(2 + 0.3 * i, 5 + 0.1 * i, 5);
  Box box;
  box.hi = {10, 10, 10};
  std::vector<Sphere> s;
  DensityVolume v = volume_of(a, make_volume_grid(box, 0.5), &s);
  renderer().set_volume(v);
  Camera cam = top_camera(5, 5, 10, 100, 100);
  for (float strength : {0.0f, 0.01f, 1.0f, 100.0f}) {
    RenderStyle style = ao_style(mode, strength);
    FrameImage im = renderer().render(s.data(), s.size(), bounds_of(s), cam, style);
    Stats st = ambient_stats(im);
    SCOPED_TRACE(testing::Message() << "mode " << int(mode) << " strength " << strength << ": "
                                    << st.min << ".." << st.max);
    EXPECT_GT(st.n, 500);
    EXPECT_GE(st.min, 0.0);
    EXPECT_LE(st.max, 1.0);
    if (strength == 0) EXPECT_EQ(st.min, 1.0);
    if (strength == 100) EXPECT_EQ(st.min, 0.0);  // fully dark at the pile
    int mismatch = 0;
    for (int row = 0; row < im.height; ++row)
      for (int x = 0; x < im.width; ++x)
        mismatch += std::isnan(im.ambient[size_t(row) * im.width + x]) !=
                    test::is_background(im, x, row, style);
    EXPECT_EQ(mismatch, 0);
  }
}

// Fragment mode: one clamped fetch, so [0, 1] and exactly 1 at strength 0.
TEST_F(Ambient, FactorStaysInUnitInterval) {
  expect_factor_in_unit_interval(AoMode::fragment);
}

// Vertex mode: the six clamped fetches blended by the squared normal.
// The squared normal sums to 1 only to float rounding: the blend must still give [0, 1], and
// exactly 1 with no occlusion.
TEST_F(Ambient, VertexFactorStaysInUnitInterval) {
  expect_factor_in_unit_interval(AoMode::vertex);
}

// In a fully periodic block the volume repeats across the faces, so the face atoms are as dark
// as the bulk; without periodicity the faces are brighter.
TEST_F(Ambient, PeriodicFacesAreAsDarkAsTheBulk) {
  const int n = 8;
  const double edge = n * kFcc;
  Atoms block = fcc(n, n, n);
  Box box;
  box.hi = {edge, edge, edge};
  box.periodic = {true, true, true};
  // One voxel per lattice cell: every voxel holds exactly 4 atoms, so the density is uniform and
  // a repeating texture gives exactly 1 - rho at every point.
  VolumeGrid grid = make_volume_grid(box, 0.5, {n, n, n});
  std::vector<Sphere> s;
  DensityVolume v = volume_of(block, grid, &s);
  const double rho = 4 * kSphere * 0.125 / std::pow(kFcc, 3);  // 0.442
  // 1e-5 relative: each voxel sums 32 float terms (4 atoms' trilinear shares of 8 voxels, each
  // a float product of three weights); measured 1.5e-6.
  for (float d : v.density) ASSERT_NEAR(d, rho, 1e-5 * rho);
  Camera cam = top_camera(edge / 2, edge / 2, edge + 1, 160, 160);
  box.periodic = {false, false, false};
  VolumeGrid closed_grid = make_volume_grid(box, 0.5, {n, n, n});
  DensityVolume closed = volume_of(block, closed_grid);
  for (AoMode mode : {AoMode::fragment, AoMode::vertex}) {
    renderer().set_volume(v);
    FrameImage im = renderer().render(s.data(), s.size(), bounds_of(s), cam, ao_style(mode));
    Stats st = ambient_stats(im);
    SCOPED_TRACE(testing::Message()
                 << "mode " << int(mode) << ": periodic " << st.min << ".." << st.max);
    // 1e-4: trilinear filtering of a constant is that constant up to float rounding (~1e-7);
    // vertex mode's blend weights sum to |n|^2 = 1 +- 1e-5 (see VertexFactorStaysInUnitInterval;
    // measured 3e-5 here); any face effect is three orders larger (closed box: 0.81, 0.84).
    EXPECT_GT(st.n, 10000);
    EXPECT_NEAR(st.min, 1 - rho, 1e-4);
    EXPECT_NEAR(st.max, 1 - rho, 1e-4);
    // The same block in a closed box: the top face looks out into the empty border.
    renderer().set_volume(closed);
    FrameImage open = renderer().render(s.data(), s.size(), bounds_of(s), cam, ao_style(mode));
    Stats faces = ambient_stats(open);
    SCOPED_TRACE(testing::Message() << "closed box: mean " << faces.mean);
    EXPECT_GT(faces.mean, 1 - rho + 0.15);
  }
}

// A periodic random dense gas: its top face is as dark as its middle plane, which the top face
// shows once the particles are shifted (and wrapped) by half the box; in a closed box the top
// face is brighter.
TEST_F(Ambient, PeriodicFaceMatchesTheMiddlePlane) {
  scenes::Scene scene = scenes::random_gas(20000);  // 28.7 across, periodic
  const double edge = scene.box.hi[2];
  VolumeGrid grid = make_volume_grid(scene.box, 0.5);  // 15 voxels of 1.91
  Atoms face, middle;
  for (size_t i = 0; i < scene.count(); ++i) {
    const double* p = &scene.position[3 * i];
    face.add(p[0], p[1], p[2]);
    middle.add(p[0], p[1], std::fmod(p[2] + edge / 2, edge));
  }
  Camera cam = top_camera(edge / 2, edge / 2, edge + 1, 200, 200);
  Box closed_box = scene.box;
  closed_box.periodic = {false, false, false};
  auto mean_of = [&](const Atoms& atoms, const VolumeGrid& g) {
    std::vector<Sphere> s;
    renderer().set_volume(volume_of(atoms, g, &s));
    FrameImage im =
        renderer().render(s.data(), s.size(), bounds_of(s), cam, ao_style(AoMode::fragment));
    return ambient_stats(im).mean;
  };
  double mean[3] = {mean_of(face, grid), mean_of(middle, grid),
                    mean_of(face, make_volume_grid(closed_box, 0.5))};
  const double rho = scene.count() * kSphere * 0.125 / std::pow(edge, 3);
  SCOPED_TRACE(testing::Message() << "face " << mean[0] << " middle " << mean[1] << " closed "
                                  << mean[2] << " 1 - rho " << 1 - rho);
  // 0.05: the voxel densities of a random gas scatter (Poisson, ~7 particles per voxel); over the
  // face's ~200 voxel columns the means moved by 0.025 (face 0.574, middle 0.548, 1 - rho 0.558).
  EXPECT_NEAR(mean[0], mean[1], 0.05);
  EXPECT_NEAR(mean[0], 1 - rho, 0.05);
  // Measured closed 0.76: the faces look out into the empty border.
  EXPECT_GT(mean[2], mean[0] + 0.15);
}

// FramePipeline::prepare (the "volume only" of bench/table10) builds the volume render
// would shade with, at the requested resolution, on the CPU and on the GPU alike, and draws
// nothing.
TEST(FramePipelineVolume, BuildsTheVolumeWithoutDrawing) {
  scenes::Scene scene = scenes::fcc_block(4000);
  const ParticleView view = scene.view();
  Settings settings;
  settings.volume_cells = {8, 6, 5};
  settings.ao_periodic = true;  // the volume over the box, wrapped, with no pyramid
  settings.style.ao = AoMode::fragment;
  FramePipeline cpu(settings);
  cpu.prepare(view, &scene.box);
  EXPECT_EQ(cpu.volume().grid.dims(), (std::array<int, 3>{8, 6, 5}));  // periodic: no border
  const VolumeData uploaded = cpu.renderer().read_volume();
  ASSERT_EQ(uploaded, cpu.volume().density);
  double total = 0;
  for (float d : uploaded) total += d * cpu.volume().grid.voxel_volume();
  EXPECT_NEAR(total, kSphere * 0.125 * scene.count(), 1e-3 * total);  // every sphere counted
  EXPECT_EQ(cpu.times().gpu.draw, 0);
  EXPECT_EQ(cpu.times().gpu.drawn, 0u);

  settings.volume_gen = VolumeGenerator::gpu;
  FramePipeline gpu(settings);
  gpu.prepare(view, &scene.box);
  const VolumeData built = gpu.renderer().read_volume();
  ASSERT_EQ(built.size(), uploaded.size());
  for (size_t v = 0; v < built.size(); ++v)
    ASSERT_NEAR(built[v], uploaded[v], 1e-4 * std::max(1.0f, uploaded[v])) << "voxel " << v;
  EXPECT_EQ(gpu.times().gpu.drawn, 0u);
}

// A requested `volume` is refused by its size alone: what `volume auto` makes for the droplets'
// box (2,000,000 particles) passes on any thread count (the rule once counted a grid per thread
// and refused it from 17 threads on), and one of 3.6 GB does not, naming what fits.
TEST(FramePipelineVolume, ARequestedVolumeIsJudgedByItsSizeNotTheThreads) {
  const int before = omp_get_max_threads();
  Settings s;  // vertex_cones, five levels: each axis rounds up to 16 texels
  s.volume_cells = {144, 1024, 144};
  for (int threads : {1, 2, 32, 64}) {
    omp_set_num_threads(threads);
    EXPECT_NO_THROW(check_volume_size(s, 2048)) << threads << " threads";
  }
  s.volume_cells = {600, 600, 600};
  for (int threads : {1, 64}) {
    omp_set_num_threads(threads);
    try {
      check_volume_size(s, 2048);
      ADD_FAILURE() << "608^3 voxels accepted on " << threads << " threads";
    } catch (const std::invalid_argument& e) {
      // 2 GB over four grids of floats: 512 per axis, less the pyramid's rounding on each side.
      EXPECT_NE(std::string(e.what()).find("at most 480 voxels per axis"), std::string::npos)
          << e.what();
    }
  }
  omp_set_num_threads(before);
}

}  // namespace
}  // namespace osao
