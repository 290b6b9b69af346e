#include "density_volume.h"

#include <algorithm>
#include <cmath>

namespace osao {

VolumeGrid make_volume_grid(const Box& domain, double mean_radius, std::array<int, 3> requested,
                            Splat splat) {
  VolumeGrid g;
  g.splat = splat;
  auto extent = domain.extent();
  double longest = std::max({extent[0], extent[1], extent[2]});
  if (!(longest > 0)) longest = std::max(4 * mean_radius, 1e-6);
  bool automatic = requested[0] <= 0 || requested[1] <= 0 || requested[2] <= 0;
  double edge = kAutoVoxelDiameters * 2 * mean_radius;
  if (automatic) {
    // Too small a domain gets finer voxels, so the longest axis still has kAutoMinCells.
    if (longest / edge < kAutoMinCells) edge = longest / kAutoMinCells;
  }
  for (int a = 0; a < 3; ++a) {
    double len = extent[a] > 0 ? extent[a] : 0;
    g.periodic[a] = domain.periodic[a] && len > 0;
    g.border[a] = g.periodic[a] ? 0 : 1;
    // Each axis at the target edge, capped at kAutoMaxCells: an elongated box keeps fine voxels
    // across and coarser ones along its length, rather than coarse ones everywhere.
    g.cells[a] =
        automatic ? std::clamp(int(std::lround(len / edge)), 1, kAutoMaxCells) : requested[a];
    // A flat domain (a 2-D run, a single layer) still gets a voxel as thick as the others.
    g.voxel[a] = len > 0 ? len / g.cells[a] : edge;
    g.lo[a] = len > 0 ? domain.lo[a] : domain.lo[a] - 0.5 * g.voxel[a];
  }
  return g;
}

}  // namespace osao
