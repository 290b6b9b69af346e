#include "density_volume.h"

#include <algorithm>
#include <cmath>

namespace osao {

VolumeGrid make_volume_grid(const Box& domain, double mean_radius, std::array<int, 3> requested) {
  VolumeGrid g;
  auto extent = domain.extent();
  double longest = std::max({extent[0], extent[1], extent[2]});
  if (!(longest > 0)) longest = std::max(4 * mean_radius, 1e-6);
  bool automatic = requested[0] <= 0 || requested[1] <= 0 || requested[2] <= 0;
  double edge = kAutoVoxelDiameters * 2 * mean_radius;
  if (automatic) {
    int n = int(std::ceil(longest / std::max(edge, 1e-12)));
    n = std::clamp(n, kAutoMinCells, kAutoMaxCells);
    edge = longest / n;
  }
  for (int a = 0; a < 3; ++a) {
    double len = extent[a] > 0 ? extent[a] : 0;
    g.periodic[a] = domain.periodic[a] && len > 0;
    g.border[a] = g.periodic[a] ? 0 : 1;
    g.cells[a] = automatic ? std::max(1, int(std::lround(len / edge))) : requested[a];
    // A flat domain (a 2-D run, a single layer) still gets a voxel as thick as the others.
    g.voxel[a] = len > 0 ? len / g.cells[a] : edge;
    g.lo[a] = len > 0 ? domain.lo[a] : domain.lo[a] - 0.5 * g.voxel[a];
  }
  return g;
}

}  // namespace osao
