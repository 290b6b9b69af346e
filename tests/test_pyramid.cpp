// The density volume's mip pyramid on the CPU: grids whose levels average whole voxels, each
// level the mean of its children, and grids cropped to what particles fill.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "density_volume.h"
#include "particles.h"

namespace osao {
namespace {

// An awkward box: non-periodic, periodic and thin axes, none a power of two in voxels.
Box odd_box() {
  Box b;
  b.hi = {13.1, 7.3, 2.1};
  b.periodic = {false, true, false};
  return b;
}

TEST(Pyramid, LevelsAverageWholeVoxels) {
  VolumeGrid g = make_volume_grid(odd_box(), 0.4, {0, 0, 0}, Splat::trilinear, 6);
  ASSERT_GT(g.levels, 3);
  for (int l = 1; l < g.levels; ++l) {
    auto c = g.level_dims(l - 1), p = g.level_dims(l);
    for (int a = 0; a < 3; ++a) {
      // Each parent has 2 children on an axis that halves, 1 on an axis already at one voxel.
      EXPECT_TRUE(c[a] == 2 * p[a] || (c[a] == 1 && p[a] == 1))
          << "level " << l << " axis " << a << ": " << c[a] << " -> " << p[a];
    }
  }
  // The periodic axis still tiles the box exactly.
  EXPECT_NEAR(g.voxel[1] * g.cells[1], 7.3, 1e-12);
  EXPECT_EQ(g.pad[1], 0);
  // Without a pyramid the grid is the one the paper's modes always had.
  VolumeGrid flat = make_volume_grid(odd_box(), 0.4);
  EXPECT_EQ(flat.levels, 1);
  EXPECT_EQ(flat.pad, (std::array<int, 3>{0, 0, 0}));
}

TEST(Pyramid, EachLevelIsTheMeanOfItsLevelZeroBlock) {
  DensityVolume v;
  v.grid = make_volume_grid(odd_box(), 0.4, {0, 0, 0}, Splat::trilinear, 6);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0, 1);
  v.density.resize(v.grid.size());
  for (float& d : v.density) d = u(rng);
  build_mip_pyramid(v);
  const auto d0 = v.grid.dims();
  for (int l = 1; l < v.grid.levels; ++l) {
    const auto dl = v.grid.level_dims(l);
    const int f[3] = {d0[0] / dl[0], d0[1] / dl[1], d0[2] / dl[2]};
    ASSERT_EQ(v.level(l).size(), v.grid.size(l));
    for (int z = 0; z < dl[2]; ++z)
      for (int y = 0; y < dl[1]; ++y)
        for (int x = 0; x < dl[0]; ++x) {
          double sum = 0;
          for (int k = 0; k < f[2]; ++k)
            for (int j = 0; j < f[1]; ++j)
              for (int i = 0; i < f[0]; ++i)
                sum += v.density[(size_t(z * f[2] + k) * d0[1] + (y * f[1] + j)) * d0[0] +
                                 (x * f[0] + i)];
          const double mean = sum / (f[0] * f[1] * f[2]);
          // Float sums of up to 2^15 values in [0, 1] taken level by level: 1e-5 is ~100 times
          // the rounding; a wrong child or weight is off by ~0.1.
          ASSERT_NEAR(v.level(l)[(size_t(z) * dl[1] + y) * dl[0] + x], mean, 1e-5)
              << "level " << l << " voxel " << x << " " << y << " " << z;
        }
  }
}

// Splats the points (x y z interleaved) into `grid`, trilinear, and builds the pyramid.
DensityVolume splatted(const std::vector<double>& xyz, const VolumeGrid& grid, Bounds* bounds) {
  ParticleView view;
  view.count = xyz.size() / 3;
  view.x = &xyz[0], view.y = &xyz[1], view.z = &xyz[2];
  view.position_stride = 24;
  Appearance look;
  look.default_radius = 0.4f;
  DensityVolume v;
  v.grid = grid;
  std::vector<Sphere> spheres;
  const Bounds b = pack_spheres(view, look, spheres, &v);
  if (bounds) *bounds = b;
  build_mip_pyramid(v);
  return v;
}

// A crop is a window onto the same voxels: at every level, each voxel of the cropped volume is
// the full volume's voxel there, and the full volume is empty outside the window. Clusters in the
// middle of the box, against its low and its high faces (where the window takes in the border
// and the pyramid's padding), all far from filling it.
TEST(Pyramid, CroppedGridIsAWindowOntoTheSameVoxels) {
  Box box;
  box.lo = {-20, -3, -9};
  box.hi = {61.3, 4.4, 20.5};
  box.periodic = {false, true, false};  // the periodic axis must be kept whole
  const VolumeGrid full = make_volume_grid(box, 0.4, {0, 0, 0}, Splat::trilinear, 5, 0.75);
  ASSERT_EQ(full.levels, 5);
  struct Cluster {
    double x0, x1, z0, z1;
  };
  for (const Cluster& c :
       {Cluster{10, 22, 0, 6}, Cluster{-20, -12, 14, 20.5}, Cluster{50, 61.3, -9, -2}}) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> ux(c.x0, c.x1), uy(-3, 4.4), uz(c.z0, c.z1);
    std::vector<double> xyz;
    for (int i = 0; i < 3000; ++i) xyz.insert(xyz.end(), {ux(rng), uy(rng), uz(rng)});
    Bounds bounds;
    const DensityVolume whole = splatted(xyz, full, &bounds);
    const VolumeGrid crop = crop_volume_grid(full, bounds);
    EXPECT_LT(crop.size(), full.size() / 3) << "cluster at x " << c.x0;
    EXPECT_EQ(crop.dims()[1], full.dims()[1]);  // periodic: whole
    const DensityVolume part = splatted(xyz, crop, nullptr);
    // The crop's corner, in level-0 voxels of the full grid.
    int at[3];
    for (int a = 0; a < 3; ++a) {
      at[a] = int(std::lround((crop.lo[a] - full.lo[a]) / full.voxel[a]));
      EXPECT_EQ(at[a] % 16, 0) << "axis " << a << ": whole coarsest voxels";
    }
    // crop_density cuts the same window out of the full volume.
    VolumeData cut;
    crop_density(whole, crop, cut);
    ASSERT_EQ(cut.size(), part.density.size());
    for (int l = 0; l < full.levels; ++l) {
      const auto fd = full.level_dims(l), cd = crop.level_dims(l);
      double peak = 0, outside = 0, off = 0, off_cut = 0;
      for (int z = 0; z < fd[2]; ++z)
        for (int y = 0; y < fd[1]; ++y)
          for (int x = 0; x < fd[0]; ++x) {
            const float d = whole.level(l)[(size_t(z) * fd[1] + y) * fd[0] + x];
            peak = std::max(peak, double(d));
            const int i = x - (at[0] >> l), j = y - (at[1] >> l), k = z - (at[2] >> l);
            if (i < 0 || j < 0 || k < 0 || i >= cd[0] || j >= cd[1] || k >= cd[2]) {
              outside = std::max(outside, double(d));
              continue;
            }
            const size_t in = (size_t(k) * cd[1] + j) * cd[0] + i;
            off = std::max(off, double(std::abs(part.level(l)[in] - d)));
            if (l == 0) off_cut = std::max(off_cut, double(std::abs(cut[in] - d)));
          }
      ASSERT_GT(peak, 0.1);
      EXPECT_EQ(outside, 0) << "level " << l << ": density outside the crop";
      // The same sums but for float rounding of the voxel coordinates (a wrong offset or level
      // moves whole particles: ~0.1 of the peak).
      EXPECT_LT(off, 1e-4 * peak) << "level " << l;
      EXPECT_EQ(off_cut, 0) << "level " << l;
    }
  }
  // Nothing occupied, or everything: the whole grid.
  EXPECT_EQ(crop_volume_grid(full, Bounds()).size(), full.size());
  Bounds all;
  all.add(box.lo[0], box.lo[1], box.lo[2], 0), all.add(box.hi[0], box.hi[1], box.hi[2], 0);
  EXPECT_EQ(crop_volume_grid(full, all).size(), full.size());
}

}  // namespace
}  // namespace osao
