#include "splat.h"

#include "splat_kernel.h"
#include "threads.h"

namespace osao {

void splat_spheres(const std::vector<Sphere>& spheres, DensityVolume& volume, float g,
                   SplatScratch& scratch) {
  const size_t count = spheres.size();
  const int nthreads = std::max(1, std::min<int>(thread_budget(), int(count / 4096) + 1));
  std::optional<Splatter> splat;
  splat_bins(&volume, g, nthreads, scratch, splat);
  int team = 1;
#pragma omp parallel num_threads(nthreads)
  {
    const int t = omp_get_thread_num();
#pragma omp single
    {
      team = omp_get_num_threads();
      plan_layers(
          *splat, count, team, [&](size_t i) { return double(spheres[i].z); }, scratch);
    }
    const Splatter splatter = *splat;
    ThreadSplat splatting(splatter, scratch, volume.density.data(), t, team);
    const size_t begin = count * t / team, end = count * (t + 1) / team;
    splatting.add(splatter, spheres.data() + begin, end - begin);
#pragma omp barrier
    splatting.finish(splatter);
  }
}

void splat_ellipsoids(const std::vector<Ellipsoid>& ellipsoids, DensityVolume& volume, float g) {
  if (ellipsoids.empty()) return;
  const Splatter splat(volume.grid, g);
  for (const Ellipsoid& e : ellipsoids)
    deposit_sphere(splat, volume.density.data(), e.sphere.x, e.sphere.y, e.sphere.z,
                   e.sphere.radius);
}

}  // namespace osao
