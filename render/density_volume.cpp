#include "density_volume.h"

#include "threads.h"

#include <algorithm>
#include <cmath>

namespace osao {

namespace {

// The smallest count >= n that halves `halvings` times into whole voxels, or, when n is smaller
// than 2^halvings, the power of two >= n (that axis stops at one voxel on a coarser level).
int round_for_pyramid(int n, int halvings) {
  const int step = 1 << halvings;
  if (n >= step) return (n + step - 1) / step * step;
  int p = 1;
  while (p < n) p *= 2;
  return p;
}

}  // namespace

VolumeGrid make_volume_grid(const Box& domain, double mean_radius, std::array<int, 3> requested,
                            Splat splat, int levels, double voxel_diameters) {
  VolumeGrid g;
  g.splat = splat;
  auto extent = domain.extent();
  double longest = std::max({extent[0], extent[1], extent[2]});
  if (!(longest > 0)) longest = std::max(4 * mean_radius, 1e-6);
  bool automatic = requested[0] <= 0 || requested[1] <= 0 || requested[2] <= 0;
  double edge = voxel_diameters * 2 * mean_radius;
  if (automatic) {
    // Too small a domain gets finer voxels, so the longest axis still has kAutoMinCells.
    if (longest / edge < kAutoMinCells) edge = longest / kAutoMinCells;
    // Too large a one gets coarser voxels, the same on every axis (a cap per axis made a long
    // box's voxels long along it): the finest edge at which level 0 holds at most
    // kAutoMaxVoxels, an axis shorter than a voxel counting one and one held at kAutoMaxCells
    // that many (so the count falls with the edge, but not as a power of it: bisection).
    auto voxels_at = [&](double e) {
      double v = 1;
      for (int a = 0; a < 3; ++a)
        if (extent[a] > e) v *= std::min(extent[a] / e, double(kAutoMaxCells));
      return v;
    };
    if (voxels_at(edge) > kAutoMaxVoxels) {
      double fine = edge, coarse = 2 * edge;
      while (voxels_at(coarse) > kAutoMaxVoxels) fine = coarse, coarse *= 2;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (fine + coarse);
        (voxels_at(mid) > kAutoMaxVoxels ? fine : coarse) = mid;
      }
      edge = coarse;
    }
  }
  for (int a = 0; a < 3; ++a) {
    double len = extent[a] > 0 ? extent[a] : 0;
    g.periodic[a] = domain.periodic[a] && len > 0;
    g.border[a] = g.periodic[a] ? 0 : 1;
    // Each axis at the target edge, at most kAutoMaxCells: a box far longer than it is wide, or a
    // 2-D one wider than ~770 diameters, gets longer voxels along the axes that reach it.
    g.cells[a] =
        automatic ? std::clamp(int(std::lround(len / edge)), 1, kAutoMaxCells) : requested[a];
    // A flat domain (a 2-D run, a single layer) still gets a voxel as thick as the others.
    g.voxel[a] = len > 0 ? len / g.cells[a] : edge;
    g.lo[a] = len > 0 ? domain.lo[a] : domain.lo[a] - 0.5 * g.voxel[a];
  }
  if (levels > 1) {
    int longest_dims = 1;
    for (int a = 0; a < 3; ++a) longest_dims = std::max(longest_dims, g.cells[a] + 2 * g.border[a]);
    g.levels = 1;
    while (g.levels < std::min(levels, kMaxLevels) && (longest_dims >> g.levels) >= 1) ++g.levels;
    const int halvings = g.levels - 1;
    for (int a = 0; a < 3; ++a) {
      if (g.periodic[a]) {
        // A periodic axis must tile the box: more voxels, each a little smaller.
        g.cells[a] = round_for_pyramid(g.cells[a], halvings);
        g.voxel[a] = (domain.hi[a] - domain.lo[a]) / g.cells[a];
      } else {
        const int n = g.cells[a] + 2 * g.border[a];
        g.pad[a] = round_for_pyramid(n, halvings) - n;
      }
    }
  }
  return g;
}

namespace {

// The first voxel (texel index) of level 0 that crop's voxel 0 is, per axis.
std::array<int, 3> crop_offset(const VolumeGrid& grid, const VolumeGrid& crop) {
  std::array<int, 3> at{};
  for (int a = 0; a < 3; ++a) at[a] = int(std::lround((crop.lo[a] - grid.lo[a]) / grid.voxel[a]));
  return at;
}

}  // namespace

VolumeGrid crop_volume_grid(const VolumeGrid& grid, const Bounds& occupied) {
  if (occupied.empty()) return grid;
  VolumeGrid crop = grid;
  const int block = 1 << (grid.levels - 1);
  const auto dims = grid.dims();
  for (int a = 0; a < 3; ++a) {
    const int n = dims[a];
    // An axis shorter than a block stops at one voxel on coarse levels: left whole.
    if (grid.periodic[a] || n < block || n % block) continue;
    // Texel index of a coordinate (voxel centres at lo + (i - border + 1/2) voxel), clamped in
    // double before the int: bounds far outside the grid are possible (spheres off the box).
    auto texel = [&](double p) {
      return int(std::clamp(std::floor((p - grid.lo[a]) / grid.voxel[a]) + grid.border[a], -4.0,
                            double(n) + 4));
    };
    // Two voxels of margin: a trilinear splat reaches one voxel beyond its centre's, and float
    // rounding of the splat's voxel coordinates stays far inside the other.
    const int first = std::max(0, texel(occupied.lo[a]) - 2) / block * block;
    const int last =
        std::min(n, (std::max(0, texel(occupied.hi[a]) + 3) + block - 1) / block * block);
    if (last - first >= n || last - first < 3) continue;
    // The crop's voxel 0 is its low border; its high border is the grid's, or its last voxel.
    const int high_border = std::min(last - 1, grid.cells[a] + 1);
    crop.lo[a] = grid.lo[a] + first * grid.voxel[a];
    crop.cells[a] = high_border - first - 1;
    crop.pad[a] = last - 1 - high_border;
    crop.border[a] = 1;
  }
  return crop;
}

void crop_density(const DensityVolume& volume, const VolumeGrid& crop, VolumeData& out) {
  const auto at = crop_offset(volume.grid, crop);
  const auto from = volume.grid.dims(), to = crop.dims();
  out.resize(crop.size());
#pragma omp parallel for schedule(static) num_threads(thread_budget())
  for (int z = 0; z < to[2]; ++z)
    for (int y = 0; y < to[1]; ++y) {
      const float* row = volume.density.data() +
                         (size_t(z + at[2]) * from[1] + size_t(y + at[1])) * from[0] + at[0];
      std::copy(row, row + to[0], out.data() + (size_t(z) * to[1] + y) * to[0]);
    }
}

void build_mip_pyramid(DensityVolume& v) {
  const VolumeGrid& g = v.grid;
  v.mips.resize(std::max(0, g.levels - 1));
  for (int l = 1; l < g.levels; ++l) {
    const VolumeData& child = v.level(l - 1);
    const auto cd = g.level_dims(l - 1), pd = g.level_dims(l);
    VolumeData& parent = v.mips[l - 1];
    parent.resize(g.size(l));
    // Children per axis: 2 where the axis halves, 1 where it is already one voxel.
    const int k[3] = {cd[0] / pd[0], cd[1] / pd[1], cd[2] / pd[2]};
    const float weight = 1.0f / float(k[0] * k[1] * k[2]);
#pragma omp parallel for schedule(static) num_threads(thread_budget())
    for (int z = 0; z < pd[2]; ++z)
      for (int y = 0; y < pd[1]; ++y)
        for (int x = 0; x < pd[0]; ++x) {
          float sum = 0;
          for (int dz = 0; dz < k[2]; ++dz)
            for (int dy = 0; dy < k[1]; ++dy)
              for (int dx = 0; dx < k[0]; ++dx)
                sum += child[(size_t(k[2] * z + dz) * cd[1] + size_t(k[1] * y + dy)) * cd[0] +
                             size_t(k[0] * x + dx)];
          parent[(size_t(z) * pd[1] + y) * pd[0] + x] = sum * weight;
        }
  }
}

}  // namespace osao
