#include "splat.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "splat_kernel.h"
#include "threads.h"

namespace osao {

// One axis of Splatter::prepare for n spheres' coordinates p: voxel coordinates u, the weights w
// of the voxel below (less `shift`), the voxel's index times `step` added to `at`, that index in
// `layer` (z's is the last), and `outside` set where the voxel is not below `last`. Not inlined:
// its own function keeps the restrict pointers that let it be vectorized; on x86-64 with an AVX2
// clone where the CPU has it (8 lanes, no FMA: the same results, a fifth less CPU).
OSAO_LANES void axis_lanes(const float* __restrict p, size_t n, float low, float inv, float shift,
                           uint32_t last, uint32_t step, int border, float* __restrict u,
                           float* __restrict w, uint32_t* __restrict outside,
                           uint32_t* __restrict at, uint32_t* __restrict layer) {
  for (size_t i = 0; i < n; ++i) {
    const float ui = (p[i] - low) * inv, v = ui - shift;
    const int k = floor_int(v);
    u[i] = ui, w[i] = v - float(k);
    outside[i] |= uint32_t(k) >= last;
    at[i] += uint32_t(k + border) * step;  // unsigned: no overflow where not inside
    layer[i] = uint32_t(k + border);
  }
}

void splat_spheres(const std::vector<Sphere>& spheres, DensityVolume& volume, float g,
                   SplatScratch& scratch) {
  const size_t count = spheres.size();
  const int nthreads = std::max(1, std::min<int>(thread_budget(), int(count / 4096) + 1));
  std::optional<Splatter> splat;
  splat_bins(&volume, g, nthreads, scratch, splat);
  int team = 1;
  RegionFailure failure;  // bins that cannot grow
#pragma omp parallel num_threads(nthreads)
  {
    const int t = omp_get_thread_num();
#pragma omp single
    failure.run([&] {
      team = omp_get_num_threads();
      plan_layers(
          *splat, count, team, [&](size_t i) { return double(spheres[i].z); }, scratch);
    });
    // Each part its own copy of the splatter: stores into the grid cannot alias it.
    std::optional<ThreadSplat> splatting;
    failure.run([&] {
      const Splatter splatter = *splat;
      splatting.emplace(splatter, scratch, volume.density.data(), t, team);
      const size_t begin = count * t / team, end = count * (t + 1) / team;
      splatting->add(splatter, spheres.data() + begin, end - begin);
    });
#pragma omp barrier
    failure.run([&] {
      const Splatter splatter = *splat;
      splatting->finish(splatter);
    });
  }
  failure.rethrow();
}

void splat_ellipsoids(const std::vector<Ellipsoid>& ellipsoids, DensityVolume& volume, float g) {
  if (ellipsoids.empty()) return;
  const Splatter splat(volume.grid, g);
  for (const Ellipsoid& e : ellipsoids)
    deposit_sphere(splat, volume.density.data(), e.sphere.x, e.sphere.y, e.sphere.z,
                   e.sphere.radius);
}

void splat_bonds(const BondSet& bonds, DensityVolume& volume, float g) {
  if (bonds.halves.empty()) return;
  const Splatter splat(volume.grid, g);
  float* grid = volume.density.data();
  for (const Bond& h : bonds.halves) {
    if (h.atom >= bonds.atoms.size()) continue;
    const Sphere& a = bonds.atoms[h.atom];
    const double dx = h.end[0] - a.x, dy = h.end[1] - a.y, dz = h.end[2] - a.z;
    const double length = std::sqrt(dx * dx + dy * dy + dz * dz), r = h.radius;
    const double inside = std::sqrt(std::max(0.0, double(a.radius) * a.radius - r * r));
    if (!(length > inside) || !(r > 0)) continue;
    // Each of the two pieces: pi r^2 (length - inside) / 2, as a sphere of that volume.
    const double piece = 0.375 * r * r * (length - inside) * (double(h.rgba >> 24) / 255.0);
    const double radius = std::cbrt(piece);
    for (double f : {0.25, 0.75}) {
      const double t = (inside + f * (length - inside)) / length;
      deposit_sphere(splat, grid, a.x + t * dx, a.y + t * dy, a.z + t * dz, radius);
    }
  }
}

}  // namespace osao
