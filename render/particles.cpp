#include "particles.h"

#include <omp.h>

#include <algorithm>
#include <optional>
#include <cmath>

namespace osao {

namespace {

template <typename T>
inline double load(const void* base, size_t stride, size_t i) {
  return double(*reinterpret_cast<const T*>(static_cast<const char*>(base) + i * stride));
}

// Voxel index along one axis: wrapped where periodic, clamped into the domain elsewhere (the
// border voxels stay empty).
inline int voxel_index(double u, int n, bool periodic) {
  int i = int(std::floor(u));
  if (periodic) {
    if (i < 0 || i >= n) i = ((i % n) + n) % n;
    return i;
  }
  return std::clamp(i, 0, n - 1) + 1;
}

// Adds particles to one thread's grid.
struct Splatter {
  VolumeGrid grid;
  std::array<int, 3> dims;
  double inv_voxel[3];
  double sphere_to_density;  // 4/3 pi g / voxel volume

  Splatter(const VolumeGrid& g, float factor) : grid(g), dims(g.dims()) {
    for (int a = 0; a < 3; ++a) inv_voxel[a] = 1 / g.voxel[a];
    sphere_to_density = 4.0 / 3.0 * M_PI * factor / g.voxel_volume();
  }

  size_t at(int x, int y, int z) const { return x + size_t(dims[0]) * (y + size_t(dims[1]) * z); }

  void add(float* grid_data, double x, double y, double z, double r) const {
    const double p[3] = {x, y, z};
    const float mass = float(r * r * r * sphere_to_density);
    if (grid.splat == Splat::voxel) {
      int i[3];
      for (int a = 0; a < 3; ++a)
        i[a] = voxel_index((p[a] - grid.lo[a]) * inv_voxel[a], grid.cells[a], grid.periodic[a]);
      grid_data[at(i[0], i[1], i[2])] += mass;
      return;
    }
    // Cloud-in-cell: the 8 voxel centres around the particle. On non-periodic axes the weight
    // may fall on a border voxel, which then holds the density just outside the domain.
    int lo[3], hi[3];
    float w[3];
    for (int a = 0; a < 3; ++a) {
      double u = (p[a] - grid.lo[a]) * inv_voxel[a] - 0.5, f = std::floor(u);
      w[a] = float(u - f);
      int k = int(f), n = grid.cells[a];
      if (grid.periodic[a]) {
        lo[a] = k < 0 || k >= n ? ((k % n) + n) % n : k;
        hi[a] = lo[a] + 1 == n ? 0 : lo[a] + 1;
      } else {
        lo[a] = std::clamp(k, -1, n) + 1;
        hi[a] = std::clamp(k + 1, -1, n) + 1;
      }
    }
    for (int c = 0; c < 8; ++c) {
      float wx = c & 1 ? w[0] : 1 - w[0], wy = c & 2 ? w[1] : 1 - w[1];
      float wz = c & 4 ? w[2] : 1 - w[2];
      grid_data[at(c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2])] +=
          mass * wx * wy * wz;
    }
  }
};

template <typename T, bool kSplat>
Bounds pack(const ParticleView& p, const std::vector<uint32_t>& color,
            const std::vector<float>& radius, std::vector<Sphere>& out, DensityVolume* volume,
            float g, SplatScratch& scratch) {
  const int32_t ntypes = int32_t(color.size());
  const int nthreads = std::max(1, std::min<int>(omp_get_max_threads(), int(p.count / 4096) + 1));
  std::vector<Bounds> bounds(nthreads);
  std::vector<size_t> kept(nthreads + 1, 0);
  out.resize(p.count);

  size_t voxels = 0;
  std::optional<Splatter> splat;
  if (kSplat) {
    splat.emplace(volume->grid, g);
    voxels = volume->grid.size();
    volume->density.resize(voxels);
    scratch.partial.resize(nthreads);
    for (int t = 1; t < nthreads; ++t) scratch.partial[t].resize(voxels);
  }
#pragma omp parallel num_threads(nthreads)
  {
    const int t = omp_get_thread_num();
    const size_t begin = p.count * t / nthreads, end = p.count * (t + 1) / nthreads;
    // Thread 0 splats straight into the result; the others into their own grids.
    float* local = nullptr;
    if (kSplat) {
      local = t == 0 ? volume->density.data() : scratch.partial[t].data();
      std::fill(local, local + voxels, 0.0f);
    }
    // Each thread packs its own contiguous range, then shifts it down over skipped particles.
    size_t w = begin;
    Bounds b;
    for (size_t i = begin; i < end; ++i) {
      double x = load<T>(p.x, p.position_stride, i), y = load<T>(p.y, p.position_stride, i),
             z = load<T>(p.z, p.position_stride, i);
      int32_t type = p.type ? *reinterpret_cast<const int32_t*>(
                                  reinterpret_cast<const char*>(p.type) + i * p.type_stride)
                            : 1;
      int32_t slot = type >= 1 && type < ntypes ? type : 0;
      double r = p.radius ? load<T>(p.radius, p.radius_stride, i) : radius[slot];
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !std::isfinite(r) ||
          !(r > 0))
        continue;
      out[w++] = Sphere{float(x), float(y), float(z), float(r), color[slot]};
      b.add(x, y, z, r);
      if (kSplat) splat->add(local, x, y, z, r);
    }
    bounds[t] = b;
    kept[t + 1] = w - begin;
#pragma omp barrier
#pragma omp single
    for (int k = 0; k < nthreads; ++k) kept[k + 1] += kept[k];
    size_t dst = kept[t];
    if (dst != begin)
      for (size_t k = 0; k < w - begin; ++k) out[dst + k] = out[begin + k];
    if (kSplat && nthreads > 1) {
      // The sum over threads, in thread order, each thread summing its share of the voxels.
      float* sum = volume->density.data();
#pragma omp for schedule(static)
      for (size_t v = 0; v < voxels; ++v)
        for (int k = 1; k < nthreads; ++k) sum[v] += scratch.partial[k][v];
    }
  }
  out.resize(kept[nthreads]);
  Bounds all;
  for (const auto& b : bounds) all.add(b);
  return all;
}

}  // namespace

Bounds pack_spheres(const ParticleView& p, const Appearance& a, std::vector<Sphere>& spheres,
                    DensityVolume* volume, float g, SplatScratch* scratch) {
  // Lookup tables by type; slot 0 serves types outside the tables.
  size_t ntypes = std::max(a.type_color.size(), a.type_radius.size());
  // Every type up to 1000 gets its palette colour; types beyond (or below 1) get grey.
  ntypes = std::max<size_t>(ntypes, 1001);
  std::vector<uint32_t> color(ntypes);
  std::vector<float> radius(ntypes);
  for (size_t t = 0; t < ntypes; ++t) {
    Rgb c = t < a.type_color.size() && a.type_color[t][0] >= 0 ? a.type_color[t]
                                                               : default_type_color(int(t));
    color[t] = pack_rgba(c[0], c[1], c[2]);
    radius[t] =
        t < a.type_radius.size() && a.type_radius[t] > 0 ? a.type_radius[t] : a.default_radius;
  }
  Rgb fallback = {0.7f, 0.7f, 0.7f};  // types beyond the table
  color[0] = pack_rgba(fallback[0], fallback[1], fallback[2]);
  radius[0] = a.default_radius;
  SplatScratch own;
  SplatScratch& s = scratch ? *scratch : own;
  if (volume) {
    return p.real == Real::f64 ? pack<double, true>(p, color, radius, spheres, volume, g, s)
                               : pack<float, true>(p, color, radius, spheres, volume, g, s);
  }
  return p.real == Real::f64 ? pack<double, false>(p, color, radius, spheres, volume, g, s)
                             : pack<float, false>(p, color, radius, spheres, volume, g, s);
}

}  // namespace osao
