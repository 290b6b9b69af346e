// The coarse particle density volume of object-space ambient occlusion (Grottel et al. 2012):
// per voxel, the summed sphere volume of the particles whose centre lies in it, over the voxel
// volume, times a factor g. It depends on the particles only, not on the view.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <vector>

#include "frame.h"
#include "huge_pages.h"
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
// non-periodic axes get one empty voxel on each side, so clamped look-ups outside read zero, and
// as many more empty voxels at the high end (`pad`) as the mip pyramid needs.
struct VolumeGrid {
  std::array<int, 3> cells{1, 1, 1};     // voxels over the domain
  std::array<int, 3> border{0, 0, 0};    // 1 on non-periodic axes
  std::array<int, 3> pad{0, 0, 0};       // extra empty voxels after the high border
  std::array<double, 3> lo{0, 0, 0};     // domain's lower corner
  std::array<double, 3> voxel{1, 1, 1};  // voxel edge per axis
  std::array<bool, 3> periodic{false, false, false};
  Splat splat = Splat::trilinear;
  int levels = 1;     // mip levels: level l averages 2^l voxels per axis (fewer on short axes)
  bool flat = false;  // over a layer (a 2-D run's thin axis): the cones' flat calibration

  std::array<int, 3> dims() const { return level_dims(0); }
  // Voxels per axis of level l: halved per level, never below 1 (as GL sizes mip levels).
  std::array<int, 3> level_dims(int l) const {
    std::array<int, 3> d;
    for (int a = 0; a < 3; ++a) d[a] = std::max(1, (cells[a] + 2 * border[a] + pad[a]) >> l);
    return d;
  }
  size_t size(int l = 0) const {
    auto d = level_dims(l);
    return size_t(d[0]) * d[1] * d[2];
  }
  double voxel_volume() const { return voxel[0] * voxel[1] * voxel[2]; }
};

// Voxel edge in particle diameters for the automatic resolution.
constexpr double kAutoVoxelDiameters = 1.5;
// The automatic resolution keeps the longest axis within these (1024 with the pyramid's
// rounding stays below 2048, the least GL_MAX_3D_TEXTURE_SIZE that OpenGL 4.5 allows) ...
constexpr int kAutoMinCells = 8, kAutoMaxCells = 1024;
// ... and level 0 within about this many voxels (64 MB of floats, before rounding to whole
// voxels and the pyramid's; docs/deck.md says what a frame holds): a box wider than that at the
// target edge gets longer voxels on every axis.
constexpr double kAutoMaxVoxels = 16.0 * (1 << 20);

// Most mip levels a grid gets (level 6 voxels are 64 level-0 voxels wide: ~100 diameters).
constexpr int kMaxLevels = 7;

// The grid over `domain`. `requested` voxels per axis, or {0, 0, 0} for the automatic choice: a
// voxel edge of `voxel_diameters` mean particle diameters on every axis, as long a one on every
// axis as keeps level 0 within kAutoMaxVoxels, and at least 8 voxels on the longest axis.
// Axes wrap where the domain is periodic. `levels` > 1 asks for a mip pyramid: as many levels
// as the longest axis can halve, at most `levels`; the voxel counts are then rounded up so that
// every level averages whole voxels (periodic axes get more, smaller voxels; the others empty
// padding).
OSAO_EXPORT VolumeGrid make_volume_grid(const Box& domain, double mean_radius,
                                        std::array<int, 3> requested = {0, 0, 0},
                                        Splat splat = Splat::trilinear, int levels = 1,
                                        double voxel_diameters = kAutoVoxelDiameters);

// The part of `grid` that can hold density of what lies in `occupied` (spheres' bounds, radii
// included): on each non-periodic axis, the whole blocks of the coarsest level's voxels that
// reach two voxels beyond it. Every voxel, of every level, is then the very voxel of `grid`
// (same lattice, same averages), and everything outside the crop was empty anyway, so the AO is
// the same; a slab in vacuum or a droplet in a large box gets a fraction of the volume (and of its
// zeroing, reduction across ranks, pyramid and upload). `grid` itself if nothing is cut.
OSAO_EXPORT VolumeGrid crop_volume_grid(const VolumeGrid& grid, const Bounds& occupied);

// A level's voxels, on huge pages (render/huge_pages.h): a volume's first frame faulted its
// fresh small pages one by one, which doubled that frame's pack (bench/RESULTS.md, "Numbers
// that were in comments").
using VolumeData = HugePageVector<float>;

struct DensityVolume {
  VolumeGrid grid;
  VolumeData density;            // level 0: x fastest, dims() as laid out in the texture
  std::vector<VolumeData> mips;  // levels 1 .. grid.levels - 1
  const VolumeData& level(int l) const { return l == 0 ? density : mips[l - 1]; }
};

// `crop`'s part (a crop_volume_grid of volume.grid) of volume.density into `out`, as `crop`'s
// level 0.
OSAO_EXPORT void crop_density(const DensityVolume& volume, const VolumeGrid& crop, VolumeData& out);

// Fills volume.mips from volume.density: each voxel of level l + 1 is the mean of its children
// in level l (2 per axis, 1 on an axis already down to one voxel). OpenMP over the voxels.
OSAO_EXPORT void build_mip_pyramid(DensityVolume& volume);

}  // namespace osao
