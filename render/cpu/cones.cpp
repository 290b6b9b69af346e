#include "cpu/cones.h"

#include <algorithm>
#include <cmath>

#include "cpu/lanes.h"
#include "threads.h"

namespace osao {

namespace {

// The cone parameters as the loops below read them: AoParams's, in plain arrays.
struct ConeParams {
  int levels;
  float start, spread, attenuation, sphere_to_density, tilt_weight, power;
  float scale[3], offset[3];
};

ConeParams cone_params(const AoParams& p) {
  ConeParams c{p.cone_levels,
               p.cone_start,
               p.cone_spread,
               p.cone_attenuation,
               p.sphere_to_density,
               p.cone_tilt_weight,
               p.cone_power,
               {},
               {}};
  for (int a = 0; a < 3; ++a) c.scale[a] = p.density_scale[a], c.offset[a] = p.density_offset[a];
  return c;
}

constexpr size_t kBlock = 64;    // spheres whose samples go through the lanes together
constexpr int kMaxSamples = 24;  // per cone, as ambient.glsl's loops

// The eighteen directions of axis_ambient: the six axes, then the twelve edges.
constexpr float h = 0.70710678f;
constexpr float kCones[18][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},  {0, -1, 0},  {0, 0, 1},
                                 {0, 0, -1}, {h, h, 0},  {-h, h, 0}, {h, -h, 0},  {-h, -h, 0},
                                 {h, 0, h},  {-h, 0, h}, {h, 0, -h}, {-h, 0, -h}, {0, h, h},
                                 {0, -h, h}, {0, h, -h}, {0, -h, -h}};

// One level of the volume as the sampler reads it.
struct Level {
  const float* data;
  int n[3];
  float nf[3];
};

struct Sampler {
  Level level[kMaxLevels];
  bool wrap[3];    // periodic axes repeat (GL_REPEAT)
  bool border;     // elsewhere zero outside (GL_CLAMP_TO_BORDER, with a pyramid) or the
                   // edge voxel (GL_CLAMP_TO_EDGE, without)
  bool trilinear;  // the splat's kind, for the own-splat share
};

// One axis of GL's linear filter for n texture coordinates tc: the two texels of each, times
// `stride` (their offsets in the level), and their weights; on an axis that is not periodic,
// texels outside weigh nothing where the volume has a border (GL_CLAMP_TO_BORDER, with a
// pyramid), or are the edge voxel (GL_CLAMP_TO_EDGE, without). Integer arithmetic and selects
// by multiplication, no branch and floor_in_range, not std::floor: GCC runs the loop in vector
// lanes only so. kRepeat: the axis is periodic (wrap is true); the closed axes, the default, skip
// the wrap's arithmetic (a third of the cone pass's time went to the taps). (Templates inlined into
// one OSAO_LANES function per kind: clang does not clone templates.)
template <bool kRepeat>
inline __attribute__((always_inline)) void taps(const float* __restrict tc, size_t n, int cells,
                                                int stride, bool border, int* __restrict i0,
                                                int* __restrict i1, float* __restrict w0,
                                                float* __restrict w1) {
  const float nf = float(cells), inv = 1 / nf;
  const int zero_outside = !kRepeat && border;
  for (size_t i = 0; i < n; ++i) {
    // Clamped so that the conversion to int is defined wherever a sample falls.
    const float u = std::min(std::max(tc[i] * nf - 0.5f, -1e9f), 1e9f);
    const int a = floor_in_range(u);
    const float w = u - float(a);
    if (kRepeat) {
      const float g = float(a) * inv;
      int wrapped = a - cells * floor_in_range(g);
      wrapped += cells * (wrapped < 0) - cells * (wrapped >= cells);  // the quotient's rounding
      const int next = (wrapped + 1) * (wrapped + 1 != cells);
      i0[i] = wrapped * stride, i1[i] = next * stride;
      w0[i] = 1 - w, w1[i] = w;
    } else {
      const int lo = std::min(std::max(a, 0), cells - 1),
                hi = std::min(std::max(a + 1, 0), cells - 1);
      const int out0 = zero_outside & (unsigned(a) >= unsigned(cells));
      const int out1 = zero_outside & (unsigned(a + 1) >= unsigned(cells));
      i0[i] = lo * stride, i1[i] = hi * stride;
      w0[i] = float(1 - out0) * (1 - w);
      w1[i] = float(1 - out1) * w;
    }
  }
}
OSAO_LANES void closed_taps(const float* __restrict tc, size_t n, int cells, int stride,
                            bool border, int* __restrict i0, int* __restrict i1,
                            float* __restrict w0, float* __restrict w1) {
  taps<false>(tc, n, cells, stride, border, i0, i1, w0, w1);
}
OSAO_LANES void periodic_taps(const float* __restrict tc, size_t n, int cells, int stride,
                              bool border, int* __restrict i0, int* __restrict i1,
                              float* __restrict w0, float* __restrict w1) {
  taps<true>(tc, n, cells, stride, border, i0, i1, w0, w1);
}

// The taps of one axis for a block's reads.
struct AxisTaps {
  int i0[kBlock], i1[kBlock];
  float w0[kBlock], w1[kBlock];
};

// The trilinear reads of one level from the taps of its three axes.
OSAO_LANES void trilinear(const float* __restrict d, const AxisTaps& x, const AxisTaps& y,
                          const AxisTaps& z, size_t n, float* __restrict out) {
  for (size_t i = 0; i < n; ++i) {
    const int r0 = y.i0[i] + z.i0[i], r1 = y.i1[i] + z.i0[i];
    const int r2 = y.i0[i] + z.i1[i], r3 = y.i1[i] + z.i1[i];
    const int x0 = x.i0[i], x1 = x.i1[i];
    const float a0 = x.w0[i], a1 = x.w1[i];
    const float v00 = a0 * d[r0 + x0] + a1 * d[r0 + x1], v10 = a0 * d[r1 + x0] + a1 * d[r1 + x1];
    const float v01 = a0 * d[r2 + x0] + a1 * d[r2 + x1], v11 = a0 * d[r3 + x0] + a1 * d[r3 + x1];
    out[i] = z.w0[i] * (y.w0[i] * v00 + y.w1[i] * v10) + z.w1[i] * (y.w0[i] * v01 + y.w1[i] * v11);
  }
}

// ambient.glsl's own_share on one axis for n reads: the share of a particle splatted at level-0
// texel coordinate c in a trilinear read at texture coordinate tc (texel coordinate tc * n0),
// multiplied into `share`.
template <bool kRepeat>
inline __attribute__((always_inline)) void own_share(const float* __restrict c,
                                                     const float* __restrict tc, size_t n, int n0,
                                                     bool trilinear, float* __restrict share) {
  const float nf = float(n0), inv = 1 / nf, tri = trilinear;
  // Repeating over two texels, the pairs that are one alternate; over one, all are.
  const float one = kRepeat && n0 == 1, two_texels = kRepeat && n0 == 2;
  for (size_t i = 0; i < n; ++i) {
    const float ck = c[i] - 0.5f * tri;
    const float k = float(floor_in_range(ck)), wk = tri * (c[i] - 0.5f - k);
    const float s = std::min(std::max(tc[i] * nf - 0.5f, -1e9f), 1e9f);
    const float j = float(floor_in_range(s)), wj = s - j;
    float d = j - k;
    if (kRepeat) {  // d wrapped to the nearest image: d - n0 * round(d / n0)
      const float r = d * inv + 0.5f;
      d -= nf * float(floor_in_range(r));
    }
    const float same = (1 - wk) * (1 - wj) + wk * wj, next = wk * (1 - wj), prev = (1 - wk) * wj;
    const float many = d == 0 ? same : d == 1 ? next : d == -1 ? prev : 0.0f;
    if (kRepeat) {
      const float two = d == 0 ? same : next + prev;
      share[i] *= one + (1 - one) * (two_texels * two + (1 - two_texels) * many);
    } else {
      share[i] *= many;
    }
  }
}
OSAO_LANES void closed_share(const float* __restrict c, const float* __restrict tc, size_t n,
                             int n0, bool trilinear, float* __restrict share) {
  own_share<false>(c, tc, n, n0, trilinear, share);
}
OSAO_LANES void periodic_share(const float* __restrict c, const float* __restrict tc, size_t n,
                               int n0, bool trilinear, float* __restrict share) {
  own_share<true>(c, tc, n, n0, trilinear, share);
}

// The taps of texture coordinates tc on axis a of level l.
void axis_taps(const Sampler& S, int l, int a, const float* tc, size_t n, AxisTaps& t) {
  const Level& L = S.level[l];
  const int stride = a == 0 ? 1 : a == 1 ? L.n[0] : L.n[0] * L.n[1];
  (S.wrap[a] ? periodic_taps : closed_taps)(tc, n, L.n[a], stride, S.border, t.i0, t.i1, t.w0,
                                            t.w1);
}

// The own-splat share of reads at texture coordinates tc on axis a, multiplied into `share`.
void axis_share(const Sampler& S, int a, const float* own, const float* tc, size_t n,
                float* share) {
  (S.wrap[a] ? periodic_share : closed_share)(own, tc, n, S.level[0].n[a], S.trilinear, share);
}

// e^(-a x) for n values: the attenuation along a cone or to a near sample, in vector lanes.
OSAO_LANES void transmit(float a, float* __restrict x, size_t n) {
  for (size_t i = 0; i < n; ++i) x[i] = exp2_lanes(-a * 1.44269504f * x[i]);
}

// The 18 cones of up to kBlock spheres, each sample of a cone for all of them at once. An axis
// that a cone does not move along keeps the centre's coordinate on it (exactly: the shader adds
// zero to it), so its taps and own-splat share are the centre's, found once per block.
OSAO_LANES void cone_block(const Sampler& S, const ConeParams& p, const Sphere* s, size_t n,
                           uint32_t* out) {
  float center[3][kBlock], rad[kBlock], own[3][kBlock], mass[kBlock], tc0[3][kBlock];
  float tc[3][kBlock], rho[kBlock], share[kBlock], depth[kBlock], share0[3][kBlock];
  float plus[3][kBlock] = {}, minus[3][kBlock] = {};
  AxisTaps centre_taps[kMaxLevels][3], moving[3];
  const Level& L0 = S.level[0];
  for (size_t i = 0; i < n; ++i) {
    center[0][i] = s[i].x, center[1][i] = s[i].y, center[2][i] = s[i].z, rad[i] = s[i].radius;
    for (int a = 0; a < 3; ++a) {
      tc0[a][i] = center[a][i] * p.scale[a] + p.offset[a];
      own[a][i] = tc0[a][i] * L0.nf[a];
    }
    // A see-through sphere (`opacity`) was splatted at that share of its mass.
    mass[i] = rad[i] * rad[i] * rad[i] * p.sphere_to_density * (float(s[i].rgba >> 24) / 255.0f);
  }
  for (int a = 0; a < 3; ++a) {
    for (int l = 0; l < p.levels; ++l) axis_taps(S, l, a, tc0[a], n, centre_taps[l][a]);
    std::fill(share0[a], share0[a] + n, 1.0f);
    axis_share(S, a, own[a], tc0[a], n, share0[a]);
  }
  for (int c = 0; c < 18; ++c) {
    const float* d = kCones[c];
    const float rise = c < 6 ? 1.0f : h;
    std::fill(depth, depth + n, 0.0f);
    // The sample t beyond the surface point along d: its taps on level l, into `rho`.
    auto read = [&](float t, int l) {
      const AxisTaps* axis[3];
      for (int a = 0; a < 3; ++a) {
        axis[a] = &centre_taps[l][a];
        if (d[a] == 0) continue;
        for (size_t i = 0; i < n; ++i)
          tc[a][i] = (center[a][i] + d[a] * rad[i] + d[a] * t) * p.scale[a] + p.offset[a];
        axis_taps(S, l, a, tc[a], n, moving[a]);
        axis[a] = &moving[a];
      }
      trilinear(S.level[l].data, *axis[0], *axis[1], *axis[2], n, rho);
    };
    float t = p.start;
    int k = 0;
    // Level 0, without the sphere's own splat, while a sample is near enough to hold it.
    for (; k < kMaxSamples && t * rise < 2 * p.spread; ++k, t *= 2) {
      read(t, 0);
      std::fill(share, share + n, 1.0f);
      for (int a = 0; a < 3; ++a) {
        if (d[a] != 0) {
          axis_share(S, a, own[a], tc[a], n, share);
        } else {
          for (size_t i = 0; i < n; ++i) share[i] *= share0[a][i];
        }
      }
      for (size_t i = 0; i < n; ++i) depth[i] += std::max(rho[i] - mass[i] * share[i], 0.0f) * t;
    }
    for (; k < kMaxSamples; ++k, t *= 2) {
      const int l = int(std::log2(t * rise / p.spread));
      if (l >= p.levels) break;
      read(t, l);
      for (size_t i = 0; i < n; ++i) depth[i] += std::max(rho[i], 0.0f) * t;
    }
    const float weight = c < 6 ? 1.0f : p.tilt_weight;
    transmit(p.attenuation, depth, n);
    for (size_t i = 0; i < n; ++i) {
      const float v = weight * depth[i];
      for (int a = 0; a < 3; ++a) {
        if (d[a] > 0.1f) plus[a][i] += v;
        if (d[a] < -0.1f) minus[a][i] += v;
      }
    }
  }
  // The weighted means to the power, in the lanes (std::pow is a scalar call).
  const float inv_total = 1 / (1 + 4 * p.tilt_weight);
  for (int a = 0; a < 3; ++a)
    for (size_t i = 0; i < n; ++i) {
      plus[a][i] = exp2_lanes(p.power * log2_lanes(std::max(plus[a][i] * inv_total, 1e-30f)));
      minus[a][i] = exp2_lanes(p.power * log2_lanes(std::max(minus[a][i] * inv_total, 1e-30f)));
    }
  auto unorm8 = [](float v) { return uint32_t(std::lrint(std::clamp(v, 0.0f, 1.0f) * 255)); };
  for (size_t i = 0; i < n; ++i) {
    uint32_t pw = 0, mw = 0;
    for (int a = 0; a < 3; ++a) {
      pw |= unorm8(plus[a][i]) << (8 * a);
      mw |= unorm8(minus[a][i]) << (8 * a);
    }
    out[2 * i] = pw, out[2 * i + 1] = mw;
  }
}

Sampler make_sampler(const DensityVolume& volume) {
  Sampler S{};
  const VolumeGrid& g = volume.grid;
  for (int l = 0; l < std::min(g.levels, kMaxLevels); ++l) {
    const auto d = g.level_dims(l);
    S.level[l].data = volume.level(l).data();
    for (int a = 0; a < 3; ++a) S.level[l].n[a] = d[a], S.level[l].nf[a] = float(d[a]);
  }
  for (int a = 0; a < 3; ++a) S.wrap[a] = g.periodic[a];
  S.border = g.levels > 1;
  S.trilinear = g.splat == Splat::trilinear;
  return S;
}

}  // namespace

void cone_ambient(const DensityVolume& volume, const AoParams& p, const Sphere* s, size_t n,
                  uint32_t* out) {
  const Sampler S = make_sampler(volume);
  const VolumeGrid& g = volume.grid;
  ConeParams q = cone_params(p);
  q.levels = std::clamp(q.levels, 1, std::min(g.levels, kMaxLevels));
  const long blocks = long((n + kBlock - 1) / kBlock);
#pragma omp parallel for num_threads(thread_budget()) schedule(static)
  for (long b = 0; b < blocks; ++b) {
    const size_t first = size_t(b) * kBlock;
    cone_block(S, q, s + first, std::min(kBlock, n - first), out + 2 * first);
  }
}

void near_visibility(const DensityVolume& volume, const AoParams& ao, const SurfacePoints& at,
                     size_t n, float* out) {
  const Sampler S = make_sampler(volume);
  const ConeParams p = cone_params(ao);
  const float cone_near = ao.cone_near;
  const Level& L0 = S.level[0];
  float tc[3][kBlock], own[3][kBlock], share[kBlock];
  AxisTaps t[3];
  for (size_t first = 0; first < n; first += kBlock) {
    const size_t m = std::min(kBlock, n - first);
    const float* r = at.radius + first;
    for (int a = 0; a < 3; ++a) {
      const float *c = at.center[a] + first, *nn = at.normal[a] + first;
      for (size_t i = 0; i < m; ++i) {
        own[a][i] = (c[i] * p.scale[a] + p.offset[a]) * L0.nf[a];
        tc[a][i] = (c[i] + nn[i] * (r[i] + cone_near)) * p.scale[a] + p.offset[a];
      }
      axis_taps(S, 0, a, tc[a], m, t[a]);
    }
    float* rho = out + first;
    trilinear(L0.data, t[0], t[1], t[2], m, rho);
    std::fill(share, share + m, 1.0f);
    for (int a = 0; a < 3; ++a) axis_share(S, a, own[a], tc[a], m, share);
    for (size_t i = 0; i < m; ++i) {
      const float mass = r[i] * r[i] * r[i] * p.sphere_to_density;
      rho[i] = std::max(rho[i] - mass * share[i], 0.0f) * cone_near;
    }
    transmit(p.attenuation, rho, m);
  }
}

}  // namespace osao
