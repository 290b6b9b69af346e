// The CPU density volume of pack_spheres and the grid of make_volume_grid: conservation of sphere
// volume, the voxel each particle lands in, periodic wrap and clamping, the automatic resolution,
// and what is left out.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "density_volume.h"
#include "particles.h"
#include "splat.h"

namespace osao {
namespace {

constexpr double kSphere = 4.0 / 3.0 * M_PI;

double total_volume(const DensityVolume& v) {
  double sum = 0;
  for (float d : v.density) sum += d;
  return sum * v.grid.voxel_volume();
}

size_t voxel(const VolumeGrid& g, int x, int y, int z) {
  auto d = g.dims();
  return size_t(x) + size_t(d[0]) * (size_t(y) + size_t(d[1]) * z);
}

// The grid over `box` with `cells` voxels per axis, each particle into the voxel of its centre.
VolumeGrid grid_of(const Box& box, std::array<int, 3> cells) {
  return make_volume_grid(box, 0.5, cells, Splat::voxel);
}

// Splats single particles (f64, x y z interleaved) and returns the volume.
DensityVolume splat(const std::vector<double>& xyz, const VolumeGrid& grid, float radius = 0.5f) {
  ParticleView view;
  view.count = xyz.size() / 3;
  view.x = &xyz[0], view.y = &xyz[1], view.z = &xyz[2];
  view.position_stride = 24;
  Appearance look;
  look.default_radius = radius;
  DensityVolume volume;
  volume.grid = grid;
  std::vector<Sphere> s;
  pack_spheres(view, look, s, &volume);
  return volume;
}

// The indices of the non-zero voxels.
std::vector<size_t> nonzero(const DensityVolume& v) {
  std::vector<size_t> out;
  for (size_t i = 0; i < v.density.size(); ++i)
    if (v.density[i] != 0) out.push_back(i);
  return out;
}

enum class Layout { aos, separate };

// Sum of density * voxel volume = sum of 4/3 pi r^3 g, for every element type, layout, radius
// source and splat mode. Tolerance 1e-5 relative: each voxel sums a few float terms (relative
// rounding ~1e-7 per addition) and the per-thread grids add one more float sum; the test sums in
// double.
TEST(Volume, TotalIsTheSummedSphereVolume) {
  const size_t n = 10000;  // over 4096, so pack_spheres uses more than one thread where it can
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 1.2), ur(0.2, 0.8);
  Box box;
  box.lo = {-3, 1, 2};
  box.hi = {17, 13, 9};
  box.periodic = {true, false, true};
  // Positions partly outside the box: wrapped or clamped, they still count.
  std::vector<double> pos(3 * n), rad(n);
  std::vector<int32_t> type(n);
  for (size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) pos[3 * i + a] = box.lo[a] + u(rng) * (box.hi[a] - box.lo[a]);
    rad[i] = ur(rng);
    type[i] = 1 + int(i % 3);
  }
  Appearance look;
  look.type_radius = {0, 0.35f, 0.5f, 0.72f};
  for (Real real : {Real::f64, Real::f32})
    for (Layout layout : {Layout::aos, Layout::separate})
      for (bool per_particle : {true, false})
        for (float g : {1.0f, 2.5f})
          for (Splat splat : {Splat::voxel, Splat::trilinear}) {
            std::vector<double> p64(3 * n), r64 = rad;
            std::vector<float> p32(3 * n), r32(n);
            for (size_t i = 0; i < n; ++i) {
              for (int a = 0; a < 3; ++a) {
                // AoS: x y z per particle; separate: all x, then all y, then all z.
                size_t k = layout == Layout::aos ? 3 * i + a : a * n + i;
                p64[k] = pos[3 * i + a];
                p32[k] = float(pos[3 * i + a]);
              }
              r32[i] = float(rad[i]);
            }
            size_t es = real == Real::f64 ? 8 : 4;
            const char* base = real == Real::f64 ? reinterpret_cast<const char*>(p64.data())
                                                 : reinterpret_cast<const char*>(p32.data());
            ParticleView view;
            view.count = n;
            view.real = real;
            if (layout == Layout::aos) {
              view.x = base, view.y = base + es, view.z = base + 2 * es;
              view.position_stride = 3 * es;  // 24 or 12
            } else {
              view.x = base, view.y = base + n * es, view.z = base + 2 * n * es;
              view.position_stride = es;
            }
            view.type = type.data();
            if (per_particle) {
              view.radius = real == Real::f64 ? static_cast<const void*>(r64.data()) : r32.data();
              view.radius_stride = es;
            }
            double expected = 0;
            for (size_t i = 0; i < n; ++i) {
              double r = per_particle ? (real == Real::f64 ? r64[i] : double(r32[i]))
                                      : double(look.type_radius[type[i]]);
              expected += kSphere * r * r * r * g;
            }
            DensityVolume volume;
            volume.grid = make_volume_grid(box, 0.5, {0, 0, 0}, splat);
            std::vector<Sphere> s;
            pack_spheres(view, look, s, &volume, g);
            ASSERT_EQ(s.size(), n);
            EXPECT_NEAR(total_volume(volume) / expected, 1.0, 1e-5)
                << (real == Real::f64 ? "f64" : "f32") << (layout == Layout::aos ? " AoS" : " SoA")
                << (per_particle ? " per-particle" : " per-type") << " radius, g " << g
                << (splat == Splat::voxel ? " voxel" : " trilinear") << " splat";
          }
}

// pack_spheres adds particles in spatial order straight into the volume where their splat stays
// inside their thread's z layers, and bins the others by layer (SplatScratch, the order sampled
// each frame); splat_spheres does the same from packed spheres. Every way and every thread count
// gives the same volume, to float rounding (the terms of a voxel are summed in another order:
// ~1e-7 relative per addition, a few hundred terms at most, so 1e-5 of the largest voxel), with
// particles beyond the box, its z axis periodic or not; random order is binned, sorted order
// (rising or falling z) goes straight in.
TEST(Volume, BinnedAndDirectSplatsAgree) {
  const size_t n = 30000;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.1, 1.1);
  Box box;
  box.lo = {0, 0, 0};
  box.hi = {20, 14, 11};
  std::vector<double> pos(3 * n);
  for (double& v : pos) v = u(rng);
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) pos[3 * i + a] = box.lo[a] + pos[3 * i + a] * box.hi[a];
  std::vector<size_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return pos[3 * a + 2] < pos[3 * b + 2]; });
  std::vector<double> rising(3 * n), falling(3 * n);  // by z: spatial order
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      rising[3 * i + a] = pos[3 * order[i] + a], falling[3 * i + a] = pos[3 * order[n - 1 - i] + a];
  auto pack = [&](const std::vector<double>& xyz, const VolumeGrid& grid, SplatScratch& scratch) {
    ParticleView view;
    view.count = n;
    view.x = &xyz[0], view.y = &xyz[1], view.z = &xyz[2];
    view.position_stride = 24;
    DensityVolume v;
    v.grid = grid;
    std::vector<Sphere> s;
    pack_spheres(view, Appearance{}, s, &v, 1, &scratch);
    return std::pair{v, s};
  };
  const int before = omp_get_max_threads();
  for (bool periodic_z : {true, false})
    for (Splat mode : {Splat::voxel, Splat::trilinear}) {
      box.periodic = {true, false, periodic_z};
      const VolumeGrid grid = make_volume_grid(box, 0.5, {0, 0, 0}, mode);
      omp_set_num_threads(1);
      SplatScratch scratch;
      const auto [reference, spheres] = pack(pos, grid, scratch);
      EXPECT_FALSE(scratch.in_order) << "random order must be binned";
      float largest = 0;
      for (float v : reference.density) largest = std::max(largest, v);
      ASSERT_GT(largest, 0);
      for (int threads : {1, 2, 3, 8}) {
        omp_set_num_threads(threads);
        std::vector<DensityVolume> ways;
        for (const auto* xyz : {&pos, &rising, &falling, &pos}) {
          ways.push_back(pack(*xyz, grid, scratch).first);
          EXPECT_EQ(scratch.in_order, xyz != &pos) << threads << " threads";
        }
        DensityVolume again;
        again.grid = grid;
        splat_spheres(spheres, again, 1, scratch);
        ways.push_back(again);
        for (const DensityVolume& way : ways) {
          ASSERT_EQ(way.density.size(), reference.density.size());
          for (size_t i = 0; i < way.density.size(); ++i)
            ASSERT_NEAR(way.density[i], reference.density[i], 1e-5 * largest)
                << i << ", " << threads << " threads, periodic z " << periodic_z;
        }
      }
    }
  omp_set_num_threads(before);
}

// A particle lands in the voxel of its centre (border offset on non-periodic axes), and that
// voxel holds exactly its sphere volume over the voxel volume (float rounding: 1e-6 relative).
TEST(Volume, ParticleLandsInTheVoxelOfItsCentre) {
  Box box;
  box.lo = {1, 2, 3};
  box.hi = {11, 8, 7};
  // Non-cubic voxels: 2 x 1 x 0.5.
  for (auto periodic : {std::array<bool, 3>{false, false, false}, {true, false, true}}) {
    box.periodic = periodic;
    VolumeGrid g = grid_of(box, {5, 6, 8});
    ASSERT_EQ(g.voxel[0], 2.0);
    ASSERT_EQ(g.voxel[2], 0.5);
    struct Case {
      std::array<double, 3> p;
      std::array<int, 3> cell;  // voxel over the domain, before the border
    };
    const Case cases[] = {{{1.1, 2.1, 3.1}, {0, 0, 0}},
                          {{5.9, 4.5, 4.3}, {2, 2, 2}},
                          {{10.9, 7.9, 6.9}, {4, 5, 7}},
                          {{3.0, 5.0, 5.0}, {1, 3, 4}}};  // on voxel faces: the upper voxel
    for (const auto& c : cases) {
      DensityVolume v = splat({c.p[0], c.p[1], c.p[2]}, g);
      auto hit = nonzero(v);
      ASSERT_EQ(hit.size(), 1u);
      size_t want =
          voxel(g, c.cell[0] + g.border[0], c.cell[1] + g.border[1], c.cell[2] + g.border[2]);
      EXPECT_EQ(hit[0], want) << c.p[0] << " " << c.p[1] << " " << c.p[2] << " periodic x "
                              << periodic[0];
      EXPECT_NEAR(v.density[want], kSphere * 0.125 / g.voxel_volume(), 1e-6);
    }
  }
}

// Periodic axes wrap a particle outside the box into the voxel across the face; non-periodic
// axes clamp it into the first/last interior voxel and leave the border voxels empty.
TEST(Volume, PeriodicAxesWrapAndOthersClamp) {
  Box box;
  box.lo = {-5, 0, 10};
  box.hi = {5, 8, 16};
  box.periodic = {true, false, false};
  VolumeGrid g = grid_of(box, {10, 8, 6});  // unit voxels
  ASSERT_EQ(g.border[0], 0);
  ASSERT_EQ(g.border[1], 1);
  const double v = g.voxel[0];
  struct Case {
    std::array<double, 3> p;
    std::array<int, 3> index;  // in the texture, border included
  };
  const Case cases[] = {
      {{-5 - 0.3 * v, 4.5, 12.5}, {9, 5, 3}},           // x wraps to the last voxel
      {{5 + 0.3 * v, 4.5, 12.5}, {0, 5, 3}},            // and back to the first
      {{-5 - 10 * v - 0.3 * v, 4.5, 12.5}, {9, 5, 3}},  // a whole period further out
      {{0.5, -0.3, 12.5}, {5, 1, 3}},                   // y clamps to the first interior voxel
      {{0.5, 8.3, 12.5}, {5, 8, 3}},                    // and the last
      {{0.5, -40, 100}, {5, 1, 6}},                     // far out on two axes
  };
  for (const auto& c : cases) {
    DensityVolume vol = splat({c.p[0], c.p[1], c.p[2]}, g);
    auto hit = nonzero(vol);
    ASSERT_EQ(hit.size(), 1u);
    EXPECT_EQ(hit[0], voxel(g, c.index[0], c.index[1], c.index[2]))
        << c.p[0] << " " << c.p[1] << " " << c.p[2];
  }
  // Many particles all around and outside: the border voxels of y and z stay zero.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(-8, 8), uy(-2, 10), uz(8, 18);
  std::vector<double> xyz;
  for (int i = 0; i < 20000; ++i) xyz.insert(xyz.end(), {ux(rng), uy(rng), uz(rng)});
  DensityVolume vol = splat(xyz, g);
  auto d = g.dims();
  int border_nonzero = 0, interior_zero = 0;
  for (int z = 0; z < d[2]; ++z)
    for (int y = 0; y < d[1]; ++y)
      for (int x = 0; x < d[0]; ++x) {
        bool border = y == 0 || y == d[1] - 1 || z == 0 || z == d[2] - 1;
        float rho = vol.density[voxel(g, x, y, z)];
        border_nonzero += border && rho != 0;
        interior_zero += !border && rho == 0;
      }
  EXPECT_EQ(border_nonzero, 0);
  EXPECT_EQ(interior_zero, 0);  // ~8000 particles inside, over 480 voxels: none is missed
}

// A particle that flew far off (finite, but beyond int range in voxels) on a non-periodic axis
// still clamps into the last interior voxel, on the side it flew to.
// A particle far outside a non-periodic axis (beyond int range in voxels) clamps to its side:
// converting such a float to int would be undefined.
TEST(Volume, FarAwayParticleClampsToItsSide) {
  Box box;
  box.hi = {10, 10, 10};
  VolumeGrid g = grid_of(box, {10, 10, 10});
  DensityVolume vol = splat({1e12, 5.5, 5.5}, g);
  auto hit = nonzero(vol);
  ASSERT_EQ(hit.size(), 1u);
  EXPECT_EQ(hit[0], voxel(g, 10, 6, 6));
}

// The automatic grid: longest axis within [8, kAutoMaxCells] voxels, a voxel edge of about
// kAutoVoxelDiameters diameters for mid-size boxes, near-cubic voxels, one voxel across a flat
// axis; explicit requests kept as given.
TEST(Volume, AutomaticAndRequestedGrid) {
  const double target = 2 * kAutoVoxelDiameters * 0.5;  // edge for radius 0.5
  // Rounding len / edge to whole voxels moves an axis's edge by at most half a voxel over its
  // cells: relative 0.5 / (cells - 0.5).
  auto near_target = [&](const VolumeGrid& g, int a) {
    return std::abs(g.voxel[a] / target - 1) <= 0.5 / (g.cells[a] - 0.5) + 1e-12;
  };
  for (double edge : {0.5, 3.0, 10.0, 40.0, 300.0, 1e4}) {
    Box box;
    box.hi = {edge, 0.6 * edge, 0.3 * edge};
    VolumeGrid g = make_volume_grid(box, 0.5);
    int longest = std::max({g.cells[0], g.cells[1], g.cells[2]});
    EXPECT_GE(longest, kAutoMinCells) << edge;
    EXPECT_LE(longest, kAutoMaxCells) << edge;
    for (int a = 0; a < 3; ++a) {
      // The voxels tile the box exactly (up to rounding of lo + cells * voxel).
      EXPECT_NEAR(g.lo[a] + g.cells[a] * g.voxel[a], box.hi[a], 1e-9 * edge);
      EXPECT_EQ(g.border[a], 1);
    }
  }
  // Mid-size box: every axis within rounding of the target edge.
  Box mid;
  mid.hi = {40, 30, 20};
  mid.periodic = {true, true, false};
  VolumeGrid g = make_volume_grid(mid, 0.5);
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(g.cells[a], int(std::lround(mid.hi[a] / target))) << a;
    EXPECT_TRUE(near_target(g, a)) << a << ": " << g.voxel[a] << " vs " << target;
  }
  EXPECT_EQ(g.border, (std::array<int, 3>{0, 0, 1}));
  EXPECT_EQ(g.periodic, (std::array<bool, 3>{true, true, false}));
  // A flat (2-D) box: one voxel across z, as thick as the target edge, centred on the plane.
  Box flat;
  flat.lo = {0, 0, 2};
  flat.hi = {40, 40, 2};
  flat.periodic = {true, true, true};
  VolumeGrid f = make_volume_grid(flat, 0.5, {0, 0, 0}, Splat::voxel);
  EXPECT_EQ(f.cells[2], 1);
  EXPECT_FALSE(f.periodic[2]);  // nothing to repeat across a zero extent
  EXPECT_TRUE(near_target(f, 0));
  EXPECT_NEAR(f.voxel[2], target, 1e-12);
  EXPECT_NEAR(f.lo[2] + 0.5 * f.voxel[2], 2.0, 1e-12);
  // A particle in the plane lands in that one interior voxel.
  DensityVolume v = splat({10.5, 20.5, 2.0}, f);
  auto hit = nonzero(v);
  ASSERT_EQ(hit.size(), 1u);
  EXPECT_EQ(hit[0], voxel(f, int(10.5 / f.voxel[0]), int(20.5 / f.voxel[1]), 1));
  // An explicit request is honoured as given, not made cubic.
  VolumeGrid r = make_volume_grid(mid, 0.5, {7, 5, 3});
  EXPECT_EQ(r.cells, (std::array<int, 3>{7, 5, 3}));
  EXPECT_NEAR(r.voxel[0], 40.0 / 7, 1e-12);
  EXPECT_NEAR(r.voxel[1], 30.0 / 5, 1e-12);
  EXPECT_NEAR(r.voxel[2], 20.0 / 3, 1e-12);
  EXPECT_EQ(r.size(), size_t(7 * 5 * 5));
}

// Large boxes: a long one keeps the target edge on every axis while it fits the voxel budget (a
// cap of 128 per axis, as before, made the long axis's voxels 3.3 times as long), and one too
// large for it gets voxels as long on every axis, level 0 within the budget (the droplet scene of
// bench/ao_suite: 109 x 875 x 109 diameters).
TEST(Volume, LargeBoxesKeepCubicVoxelsWithinTheBudget) {
  const double target = 0.75;  // voxel_diameters 0.75 at radius 0.5
  Box longbox;
  longbox.hi = {30, 320, 30};
  VolumeGrid g = make_volume_grid(longbox, 0.5, {0, 0, 0}, Splat::trilinear, 5, 0.75);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(g.voxel[a], target, 0.5 / (g.cells[a] - 0.5) * target + 1e-12) << a;
  EXPECT_EQ(g.cells[1], 427);
  Box droplets;
  droplets.hi = {109.4, 875.2, 109.4};
  droplets.periodic = {true, true, true};
  g = make_volume_grid(droplets, 0.5, {0, 0, 0}, Splat::trilinear, 5, 0.75);
  const double cells = double(g.cells[0]) * g.cells[1] * g.cells[2];
  EXPECT_LE(cells, kAutoMaxVoxels * 1.01);  // rounding to whole voxels
  EXPECT_GE(cells, kAutoMaxVoxels * 0.9);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(g.voxel[a] / g.voxel[0], 1, 0.02) << a;
  EXPECT_GT(g.voxel[0], target);
  EXPECT_LT(g.voxel[0], 1.2 * target);
  // Far longer than wide: the long axis stops at kAutoMaxCells, the others keep the target,
  // also where the long axis alone would have counted past the budget (1e6 / 0.75 voxels).
  for (double length : {1e4, 1e6}) {
    Box needle;
    needle.hi = {10, 10, length};
    g = make_volume_grid(needle, 0.5, {0, 0, 0}, Splat::trilinear, 1, 0.75);
    EXPECT_EQ(g.cells[2], kAutoMaxCells) << length;
    EXPECT_NEAR(g.voxel[0], 10.0 / 13, 1e-12) << length;
  }
  // A cube wider than kAutoMaxCells at the target on every axis: still within the budget.
  Box cube;
  cube.hi = {2e4, 2e4, 2e4};
  g = make_volume_grid(cube, 0.5, {0, 0, 0}, Splat::trilinear, 1, 0.75);
  EXPECT_LE(double(g.cells[0]) * g.cells[1] * g.cells[2], kAutoMaxVoxels * 1.01);
  EXPECT_EQ(g.cells[0], g.cells[2]);
  // A 2-D channel (a flat axis) too long for kAutoMaxCells: across it, the target.
  Box channel;
  channel.hi = {20000, 500, 0};
  g = make_volume_grid(channel, 0.5, {0, 0, 0}, Splat::trilinear, 1, 0.75);
  EXPECT_EQ(g.cells[0], kAutoMaxCells);
  EXPECT_NEAR(g.voxel[1], 500.0 / 667, 1e-9);
}

// NaN / inf coordinates and zero / negative / NaN radii are neither packed nor splatted.
TEST(Volume, NonFiniteAndEmptyParticlesAreSkipped) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  // x y z r per particle; the good ones are at known voxels.
  std::vector<double> p = {
      1.5, 1.5, 1.5, 0.5,  // good
      nan, 1.5, 1.5, 0.5, inf, 1.5, 1.5, 0.5, 1.5, -inf, 1.5, 0.5,
      1.5, 1.5, nan, 0.5, 1.5, 1.5, 1.5, 0.0, 1.5, 1.5,  1.5, -0.5,
      1.5, 1.5, 1.5, nan, 1.5, 1.5, 1.5, inf, 7.5, 7.5,  7.5, 0.25,  // good
  };
  ParticleView view;
  view.count = p.size() / 4;
  view.x = &p[0], view.y = &p[1], view.z = &p[2], view.radius = &p[3];
  view.position_stride = view.radius_stride = 32;
  Box box;
  box.hi = {10, 10, 10};
  DensityVolume volume;
  volume.grid = grid_of(box, {10, 10, 10});  // voxel splat: one voxel per good particle
  std::vector<Sphere> s;
  Bounds b = pack_spheres(view, Appearance{}, s, &volume);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].x, 1.5f);
  EXPECT_EQ(s[1].radius, 0.25f);
  EXPECT_EQ(b.lo[0], 1.0);
  EXPECT_EQ(b.hi[0], 7.75);
  auto hit = nonzero(volume);
  ASSERT_EQ(hit.size(), 2u);
  EXPECT_EQ(hit[0], voxel(volume.grid, 2, 2, 2));
  EXPECT_EQ(hit[1], voxel(volume.grid, 8, 8, 8));
  // Float accumulation of two terms: 1e-6 relative.
  EXPECT_NEAR(total_volume(volume) / (kSphere * (0.125 + 0.015625)), 1.0, 1e-6);
}

}  // namespace
}  // namespace osao

namespace osao {
namespace {

// Skipped particles leave gaps that the pass closes range by range: with more threads than
// cores and skips early in the array, every kept particle must stay, once, in order.
TEST(Pack, KeepsEveryParticleInOrderWhateverTheThreads) {
  const size_t n = 300000;
  std::vector<double> x(3 * n);
  std::vector<uint8_t> mask(n, 1);
  for (size_t i = 0; i < n; ++i) x[3 * i] = double(i + 1), x[3 * i + 1] = x[3 * i + 2] = 0;
  for (size_t i = 0; i < n; i += 7) mask[i] = 0;
  x[3 * 5] = std::nan("");  // a non-finite one too
  ParticleView v;
  v.count = n;
  v.x = &x[0], v.y = &x[1], v.z = &x[2];
  v.position_stride = 24;
  v.mask = mask.data();
  const int before = omp_get_max_threads();
  for (int threads : {1, 2, 3, 8}) {
    omp_set_num_threads(threads);
    std::vector<Sphere> s;
    pack_spheres(v, Appearance{}, s);
    std::vector<float> expected;
    for (size_t i = 0; i < n; ++i)
      if (mask[i] && i != 5) expected.push_back(float(i + 1));
    ASSERT_EQ(s.size(), expected.size()) << threads << " threads";
    for (size_t k = 0; k < s.size(); ++k) ASSERT_EQ(s[k].x, expected[k]) << threads << " threads";
  }
  omp_set_num_threads(before);
}

}  // namespace
}  // namespace osao

namespace osao {
namespace {

// splat_bonds (`bond_ao yes`): each half's cylinder outside its atom's sphere, its volume times
// its opacity; a half wholly inside its atom adds nothing.
TEST(Volume, BondsAddTheirCylindersOutsideTheAtoms) {
  Box box;
  box.hi = {10, 10, 10};
  DensityVolume volume;
  volume.grid = make_volume_grid(box, 0.5, {20, 20, 20}, Splat::trilinear);
  volume.density.assign(volume.grid.size(), 0.0f);
  const float R = 0.4f, r = 0.15f;
  BondSet bonds;
  bonds.atoms = {{4, 5, 5, R, 0}, {6, 5, 5, R, 0}, {2, 2, 2, 2.0f, 0}};
  bonds.halves = {{{5, 5, 5}, r, 0, 0xffffffffu},
                  {{5, 5, 5}, r, 1, 0x80ffffffu},   // half opaque
                  {{2, 3, 2}, r, 2, 0xffffffffu}};  // inside its atom
  splat_bonds(bonds, volume, 1);
  const double outside = 1 - std::sqrt(double(R) * R - double(r) * r);
  const double expected = M_PI * r * r * outside * (1 + 128 / 255.0);
  EXPECT_NEAR(total_volume(volume) / expected, 1.0, 1e-5);
  // Between the atoms, none at the atoms' far sides.
  double left = 0;
  const auto d = volume.grid.dims();
  for (int z = 0; z < d[2]; ++z)
    for (int y = 0; y < d[1]; ++y)
      for (int x = 0; x < d[0] / 2 - 3; ++x) left += volume.density[voxel(volume.grid, x, y, z)];
  EXPECT_EQ(left, 0.0);
}

}  // namespace
}  // namespace osao
