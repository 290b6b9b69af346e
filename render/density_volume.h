// The coarse particle density volume of object-space ambient occlusion (Grottel et al. 2012):
// per voxel, the summed sphere volume of the particles whose centre lies in it, over the voxel
// volume, times a factor g. It depends on the particles only, not on the view.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "osao_export.h"
#include "scene.h"

namespace osao {

// How a particle's volume goes into the grid. `voxel`: all of it into the voxel of its centre, as
// Grottel et al. do. `trilinear` (cloud-in-cell): shared among the 8 voxels around it with
// trilinear weights, which removes the aliasing between a crystal lattice and the voxel grid
// (moire on crystal faces) and correlates markedly better with ray-traced occlusion (see
// bench/RESULTS.md); the default.
enum class Splat { voxel, trilinear };

// Where the voxels lie. Periodic axes tile the box exactly (the texture repeats there);
// non-periodic axes get one empty voxel on each side, so clamped look-ups outside read zero.
struct VolumeGrid {
  std::array<int, 3> cells{1, 1, 1};     // voxels over the domain
  std::array<int, 3> border{0, 0, 0};    // 1 on non-periodic axes
  std::array<double, 3> lo{0, 0, 0};     // domain's lower corner
  std::array<double, 3> voxel{1, 1, 1};  // voxel edge per axis
  std::array<bool, 3> periodic{false, false, false};
  Splat splat = Splat::trilinear;

  std::array<int, 3> dims() const {
    return {cells[0] + 2 * border[0], cells[1] + 2 * border[1], cells[2] + 2 * border[2]};
  }
  size_t size() const {
    auto d = dims();
    return size_t(d[0]) * d[1] * d[2];
  }
  double voxel_volume() const { return voxel[0] * voxel[1] * voxel[2]; }
};

// Voxel edge in particle diameters for the automatic resolution.
constexpr double kAutoVoxelDiameters = 1.5;
// The automatic resolution keeps the longest axis within these.
constexpr int kAutoMinCells = 8, kAutoMaxCells = 128;

// The grid over `domain`. `requested` voxels per axis, or {0, 0, 0} for the automatic choice: a
// voxel edge of kAutoVoxelDiameters mean particle diameters on every axis, at most 128 voxels per
// axis (an axis that would need more gets longer voxels), and at least 8 on the longest axis.
OSAO_EXPORT VolumeGrid make_volume_grid(const Box& domain, double mean_radius,
                                        std::array<int, 3> requested = {0, 0, 0},
                                        Splat splat = Splat::trilinear);

struct DensityVolume {
  VolumeGrid grid;
  std::vector<float> density;  // x fastest, dims() as laid out in the texture
};

}  // namespace osao
