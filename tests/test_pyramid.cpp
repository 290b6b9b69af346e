// The density volume's mip pyramid on the CPU: grids whose levels average whole voxels, and each
// level the mean of its children.
#include <gtest/gtest.h>

#include <random>

#include "density_volume.h"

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

}  // namespace
}  // namespace osao
