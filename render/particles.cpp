#include "particles.h"

#include <omp.h>

#include <algorithm>
#include <cmath>

namespace osao {

namespace {

template <typename T>
inline double load(const void* base, size_t stride, size_t i) {
  return double(*reinterpret_cast<const T*>(static_cast<const char*>(base) + i * stride));
}

template <typename T>
Bounds pack(const ParticleView& p, const std::vector<uint32_t>& color,
            const std::vector<float>& radius, std::vector<Sphere>& out) {
  const int32_t ntypes = int32_t(color.size());
  int nthreads = omp_get_max_threads();
  std::vector<Bounds> bounds(nthreads);
  std::vector<size_t> kept(nthreads + 1, 0);
  out.resize(p.count);
#pragma omp parallel num_threads(nthreads)
  {
    int t = omp_get_thread_num();
    size_t begin = p.count * t / nthreads, end = p.count * (t + 1) / nthreads;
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
    }
    bounds[t] = b;
    kept[t + 1] = w - begin;
#pragma omp barrier
#pragma omp single
    for (int k = 0; k < nthreads; ++k) kept[k + 1] += kept[k];
    size_t dst = kept[t];
    if (dst != begin)
      for (size_t k = 0; k < w - begin; ++k) out[dst + k] = out[begin + k];
  }
  out.resize(kept[nthreads]);
  Bounds all;
  for (const auto& b : bounds) all.add(b);
  return all;
}

}  // namespace

Bounds pack_spheres(const ParticleView& p, const Appearance& a, std::vector<Sphere>& spheres) {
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
  return p.real == Real::f64 ? pack<double>(p, color, radius, spheres)
                             : pack<float>(p, color, radius, spheres);
}

}  // namespace osao
