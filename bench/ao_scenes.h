// Scenes for measuring ambient-occlusion quality: shapes with pits, channels, voids, steps and
// droplets, in LJ-like units (atom radius 0.5, nearest neighbours about 1.0 to 1.2 apart).
// Deterministic: every jitter comes from a hash of the lattice site and a fixed seed.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <unordered_set>
#include <vector>

#include "scenes.h"

namespace osao::scenes {

namespace ao_detail {

constexpr double kPi = 3.14159265358979323846;

inline uint64_t mix(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

inline uint64_t site_key(int64_t i, int64_t j, int64_t k, int b, uint64_t seed) {
  uint64_t h = mix(seed + 0x9E3779B97F4A7C15ull);
  h = mix(h ^ (uint64_t(i) * 0xD1B54A32D192ED03ull));
  h = mix(h ^ (uint64_t(j) * 0xABC98388FB8FAC03ull));
  h = mix(h ^ (uint64_t(k) * 0x8CB92BA72F3D8DD7ull));
  return mix(h ^ uint64_t(b));
}

inline double unit(uint64_t h) {
  return double(h >> 11) * 0x1.0p-53;
}

// A displacement uniform in a ball of radius `r`, fixed by `key`.
inline std::array<double, 3> ball_jitter(uint64_t key, double r) {
  for (uint64_t t = 1; t <= 16; ++t) {
    double v[3];
    for (int a = 0; a < 3; ++a) v[a] = 2 * unit(mix(key + t * 0x9E3779B97F4A7C15ull * (a + 1))) - 1;
    if (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] <= 1) return {r * v[0], r * v[1], r * v[2]};
  }
  return {0, 0, 0};
}

// Site (i, j, k, basis b) of an fcc lattice of constant `a`, moved by a hashed ball jitter.
inline std::array<double, 3> fcc_site(int64_t i, int64_t j, int64_t k, int b, double a,
                                      double jitter, uint64_t seed) {
  static const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  auto d = ball_jitter(site_key(i, j, k, b, seed), jitter);
  return {(i + basis[b][0]) * a + d[0], (j + basis[b][1]) * a + d[1], (k + basis[b][2]) * a + d[2]};
}

inline std::array<double, 3> normalized(std::array<double, 3> v) {
  double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / l, v[1] / l, v[2] / l};
}

inline double dot(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

inline void push(Scene& s, double x, double y, double z, int32_t type) {
  s.position.push_back(x);
  s.position.push_back(y);
  s.position.push_back(z);
  s.type.push_back(type);
}

// Moves the particles so that their bounds grown by `margin` become a box from the origin.
inline void frame_with_margin(Scene& s, double margin) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (size_t i = 0; i < s.count(); ++i)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], s.position[3 * i + a]);
      hi[a] = std::max(hi[a], s.position[3 * i + a]);
    }
  for (size_t i = 0; i < s.count(); ++i)
    for (int a = 0; a < 3; ++a) s.position[3 * i + a] += margin - lo[a];
  for (int a = 0; a < 3; ++a) {
    s.box.lo[a] = 0;
    s.box.hi[a] = hi[a] - lo[a] + 2 * margin;
    s.box.periodic[a] = false;
  }
}

// The 12 vertices of an icosahedron, unit length.
inline std::array<std::array<double, 3>, 12> icosahedron() {
  const double g = (1 + std::sqrt(5.0)) / 2;
  std::array<std::array<double, 3>, 12> v;
  int n = 0;
  for (double s1 : {-1.0, 1.0})
    for (double s2 : {-1.0, 1.0}) {
      v[n++] = normalized({0, s1, s2 * g});
      v[n++] = normalized({s1, s2 * g, 0});
      v[n++] = normalized({s2 * g, 0, s1});
    }
  return v;
}

}  // namespace ao_detail

// A globular protein of about 10,000 atoms: a dense, bumpy ball with surface pits and a tunnel.
inline Scene protein_globule() {
  using namespace ao_detail;
  const uint64_t seed = 11;
  const double nn = 1.05, a = nn * std::sqrt(2.0), jitter = 0.075;  // min distance 0.9
  const double radius = 12.95, pit_radius = 3, channel_radius = 2.5;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  auto random_direction = [&] {
    for (;;) {
      std::array<double, 3> v{u(rng), u(rng), u(rng)};
      double l2 = dot(v, v);
      if (l2 > 0.01 && l2 <= 1) return normalized(v);
    }
  };
  // The surface radius along a direction: a few smooth waves of about +-6%.
  std::array<std::array<double, 3>, 5> wave_dir;
  std::array<double, 5> wave_freq, wave_phase;
  for (int w = 0; w < 5; ++w) {
    wave_dir[w] = random_direction();
    wave_freq[w] = 2 + 1.5 * (u(rng) + 1);
    wave_phase[w] = kPi * (u(rng) + 1);
  }
  auto surface = [&](const std::array<double, 3>& dir) {
    double f = 0;
    for (int w = 0; w < 5; ++w) f += std::cos(wave_freq[w] * dot(dir, wave_dir[w]) + wave_phase[w]);
    return radius * (1 + 0.025 * f);
  };
  const std::array<double, 3> axis = normalized({1, 0.3, 0.15});
  std::vector<std::array<double, 3>> pit_dirs, pits;  // pit centres lie on the surface
  while (pits.size() < 7) {
    auto d = random_direction();
    if (std::abs(dot(d, axis)) > 0.8) continue;  // keep clear of the tunnel's mouths
    bool clear = true;
    for (const auto& e : pit_dirs) clear = clear && dot(d, e) < 0.8;
    if (!clear) continue;
    double r = surface(d);
    pit_dirs.push_back(d);
    pits.push_back({d[0] * r, d[1] * r, d[2] * r});
  }
  Scene s;
  const int64_t n = int64_t(std::ceil(radius * 1.2 / a)) + 1;
  for (int64_t i = -n; i <= n; ++i)
    for (int64_t j = -n; j <= n; ++j)
      for (int64_t k = -n; k <= n; ++k)
        for (int b = 0; b < 4; ++b) {
          auto p = fcc_site(i, j, k, b, a, jitter, seed);
          double r = std::sqrt(dot(p, p));
          if (r == 0 || r > surface({p[0] / r, p[1] / r, p[2] / r})) continue;
          double along = dot(p, axis);
          if (r * r - along * along < channel_radius * channel_radius) continue;
          bool in_pit = false;
          for (const auto& c : pits) {
            double dx = p[0] - c[0], dy = p[1] - c[1], dz = p[2] - c[2];
            in_pit = in_pit || dx * dx + dy * dy + dz * dz < pit_radius * pit_radius;
          }
          if (in_pit) continue;
          // Element-like types: C, N, O, S in rough protein proportions.
          double t = unit(site_key(i, j, k, b, seed + 1));
          push(s, p[0], p[1], p[2], t < 0.55 ? 1 : t < 0.72 ? 2 : t < 0.95 ? 3 : 4);
        }
  frame_with_margin(s, 2);
  return s;
}

// A Ni3Al-like (L1_2) fcc slab of about 36,500 atoms, periodic in x and y, with surface terraces
// on top and a spherical void just beneath the top surface.
inline Scene nial_slab_with_void() {
  using namespace ao_detail;
  const double a = 1.6;
  const int nx = 24, ny = 24, layers = 36;  // atomic (001) layers, a / 2 apart
  const double lx = nx * a, ly = ny * a, top = (layers - 1) * a / 2;
  // Eight terraces across x, each step one lattice constant (two layers) high.
  const int level[8] = {0, 1, 2, 3, 3, 3, 2, 1};
  auto surface = [&](double x) {
    int t = std::min(7, std::max(0, int(x / lx * 8)));
    return top - level[t] * a + 1e-6;
  };
  const double void_radius = 6, cover = 2.5;  // material left above the void
  const double vx = 0.3 * lx, vy = 0.5 * ly;
  double lowest = top;
  for (double x = vx - void_radius; x <= vx + void_radius; x += 0.1)
    lowest = std::min(lowest, surface(x));
  const double vz = lowest - cover - void_radius;
  Scene s;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < (layers + 1) / 2; ++k)
        for (int b = 0; b < 4; ++b) {
          auto p = fcc_site(i, j, k, b, a, 0, 0);
          if (p[2] > surface(p[0])) continue;
          double dx = p[0] - vx, dy = p[1] - vy, dz = p[2] - vz;
          if (dx * dx + dy * dy + dz * dz < void_radius * void_radius) continue;
          push(s, p[0], p[1], p[2], b == 0 ? 2 : 1);  // Al on cube corners, Ni on face centres
        }
  s.box.lo = {0, 0, -a};
  s.box.hi = {lx, ly, top + a};
  s.box.periodic = {true, true, false};
  return s;
}

// A virus-capsid-like thin spherical shell of about 220,000 atoms (three atoms thick), with
// 12 circular pits at icosahedral vertices: six go through, six half way.
inline Scene capsid_shell() {
  using namespace ao_detail;
  const uint64_t seed = 23;
  const double nn = 1.05, a = nn * std::sqrt(2.0), jitter = 0.075;
  const double radius = 72.4, thickness = 2.8, inner = radius - thickness / 2,
               outer = radius + thickness / 2, pit_radius = 0.1 * radius;
  const auto vertex = icosahedron();
  Scene s;
  const int64_t n = int64_t(std::ceil(outer / a)) + 1;
  for (int64_t i = -n; i <= n; ++i)
    for (int64_t j = -n; j <= n; ++j) {
      // Skip the columns that miss the shell.
      double x = i * a, y = j * a, rho2 = x * x + y * y;
      double rr = outer + a;
      if (rho2 > rr * rr) continue;
      for (int64_t k = -n; k <= n; ++k)
        for (int b = 0; b < 4; ++b) {
          auto p = fcc_site(i, j, k, b, a, jitter, seed);
          double r = std::sqrt(dot(p, p));
          if (r < inner || r > outer) continue;
          int nearest = 0;
          double best = -2;
          for (int v = 0; v < 12; ++v) {
            double c = dot(p, vertex[v]) / r;
            if (c > best) best = c, nearest = v;
          }
          double along = dot(p, vertex[nearest]);
          double off2 = r * r - along * along;
          if (off2 < pit_radius * pit_radius && (nearest % 2 == 0 || r > radius)) continue;
          // Pentamer rings around the vertices; the rest in two kinds by the side of a plane.
          int32_t type = best > std::cos(0.3) ? 1 : (dot(p, {0.3, 0.5, 0.81}) > 0 ? 2 : 3);
          push(s, p[0], p[1], p[2], type);
        }
    }
  frame_with_margin(s, 2);
  return s;
}

// A liquid slab breaking up in vacuum, about 2,000,000 particles: a perforated slab of uneven
// thickness with thin necks, droplets of many sizes on both sides and a little vapour.
// Periodic in x and z; the box is elongated in y (16 x 128 x 16).
inline Scene droplet_slab() {
  using namespace ao_detail;
  const uint64_t seed = 37;
  const double density = 0.8, a = std::cbrt(4 / density), jitter = 0.15;
  const int nx = 64, nz = 64;
  const double lx = nx * a, lz = nz * a, ly = 8 * lx, y0 = ly / 2;
  const size_t target = 2000000;
  const double vapour_density = 0.0015;
  // Slab half-thicknesses from smooth periodic fields; it is perforated where `g` is low and
  // thins towards the holes' rims.
  auto wave = [&](double x, double z, int kx, int kz, double phase) {
    return std::cos(2 * kPi * (kx * x / lx + kz * z / lz) + phase);
  };
  auto g = [&](double x, double z) {
    return 0.5 * wave(x, z, 1, 2, 0.3) + 0.3 * wave(x, z, 3, -1, 1.7) +
           0.2 * wave(x, z, 2, 3, 4.1) + 0.2 * wave(x, z, -4, 1, 2.2);
  };
  const double h0 = 105, hole = -0.45;
  auto half_thickness = [&](double x, double z, int side) {
    double gv = g(x, z);
    if (gv < hole) return -1.0;
    double taper = std::sqrt(std::min(1.0, (gv - hole) / 0.6));
    double rough = side > 0 ? 0.15 * wave(x, z, 2, -2, 0.9) + 0.1 * wave(x, z, 5, 1, 3.0)
                            : 0.15 * wave(x, z, -1, 3, 2.4) + 0.1 * wave(x, z, 1, 5, 5.1);
    return h0 * (0.1 + 0.9 * taper) * (1 + rough);
  };
  const double slab_reach = h0 * 1.25 + 1;  // no half-thickness exceeds this

  Scene s;
  s.position.reserve(3 * (target + target / 10));
  s.type.reserve(target + target / 10);
  auto wrap = [](double v, double l) {
    v = std::fmod(v, l);
    return v < 0 ? v + l : v;
  };
  auto wrap_index = [](int64_t i, int64_t n) { return ((i % n) + n) % n; };
  const int64_t j0 = int64_t(std::floor((y0 - slab_reach) / a)) - 1;
  const int64_t j1 = int64_t(std::ceil((y0 + slab_reach) / a)) + 1;
  for (int64_t i = 0; i < nx; ++i)
    for (int64_t k = 0; k < nz; ++k)
      for (int64_t j = j0; j <= j1; ++j)
        for (int b = 0; b < 4; ++b) {
          auto p = fcc_site(i, j, k, b, a, jitter, seed);
          double x = wrap(p[0], lx), z = wrap(p[2], lz), dy = p[1] - y0;
          double h = half_thickness(x, z, dy > 0 ? 1 : -1);
          if (std::abs(dy) > h) continue;
          push(s, x, p[1], z, 1);
        }

  // Droplets until the count is reached, none touching another or the slab.
  struct Drop {
    double x, y, z, r;
  };
  std::vector<Drop> drops;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const size_t vapour_estimate = size_t(vapour_density * lx * lz * (ly - 2 * slab_reach));
  for (int attempt = 0; attempt < 200000 && s.count() + vapour_estimate < target; ++attempt) {
    // Mostly small, a few large; more of them close to the slab.
    double r = 3 + 15 * u(rng) * u(rng);
    double side = u(rng) < 0.5 ? -1 : 1;
    double gap = (ly / 2 - slab_reach - 2 * r - 2) * std::pow(u(rng), 1.5);
    Drop d{lx * u(rng), y0 + side * (slab_reach + r + 1 + gap), lz * u(rng), r};
    bool clear = true;
    for (const Drop& e : drops) {
      double dx = std::abs(d.x - e.x), dz = std::abs(d.z - e.z);
      dx = std::min(dx, lx - dx), dz = std::min(dz, lz - dz);
      double dy = d.y - e.y, m = d.r + e.r + 1.5;
      if (dx * dx + dy * dy + dz * dz < m * m) {
        clear = false;
        break;
      }
    }
    if (!clear) continue;
    drops.push_back(d);
    int64_t i0 = int64_t(std::floor((d.x - r) / a)) - 1, i1 = int64_t(std::ceil((d.x + r) / a));
    int64_t k0 = int64_t(std::floor((d.z - r) / a)) - 1, k1 = int64_t(std::ceil((d.z + r) / a));
    int64_t jj0 = int64_t(std::floor((d.y - r) / a)) - 1, jj1 = int64_t(std::ceil((d.y + r) / a));
    for (int64_t i = i0; i <= i1; ++i)
      for (int64_t k = k0; k <= k1; ++k)
        for (int64_t j = jj0; j <= jj1; ++j)
          for (int b = 0; b < 4; ++b) {
            auto p = fcc_site(wrap_index(i, nx), j, wrap_index(k, nz), b, a, jitter, seed);
            p[0] += double(i - wrap_index(i, nx)) * a;  // back to the unwrapped image
            p[2] += double(k - wrap_index(k, nz)) * a;
            double dx = p[0] - d.x, dy = p[1] - d.y, dz = p[2] - d.z;
            if (dx * dx + dy * dy + dz * dz > r * r) continue;
            push(s, wrap(p[0], lx), p[1], wrap(p[2], lz), 2);
          }
  }

  // Vapour: random free sites of the same lattice in the vacuum, clear of the slab and the
  // droplets (so no two particles come closer than the liquid's minimum distance).
  const int64_t ny = int64_t(ly / a);
  std::uniform_int_distribution<int64_t> ui(0, nx - 1), uj(0, ny - 1), uk(0, nz - 1);
  std::uniform_int_distribution<int> ub(0, 3);
  std::unordered_set<uint64_t> taken;
  const int cells = 16;  // droplets binned in x-z columns to test vapour against
  std::vector<std::vector<int>> column(cells * cells);
  for (int n = 0; n < int(drops.size()); ++n) {
    const Drop& d = drops[n];
    double reach = d.r + 1;
    int c0 = int(std::floor((d.x - reach) / lx * cells)),
        c1 = int(std::floor((d.x + reach) / lx * cells));
    int e0 = int(std::floor((d.z - reach) / lz * cells)),
        e1 = int(std::floor((d.z + reach) / lz * cells));
    for (int c = c0; c <= c1; ++c)
      for (int e = e0; e <= e1; ++e)
        column[((c % cells + cells) % cells) * cells + (e % cells + cells) % cells].push_back(n);
  }
  while (s.count() < target) {
    int64_t i = ui(rng), j = uj(rng), k = uk(rng);
    int b = ub(rng);
    auto p = fcc_site(i, j, k, b, a, jitter, seed);
    double x = wrap(p[0], lx), y = p[1], z = wrap(p[2], lz);
    if (std::abs(y - y0) < slab_reach + 1 || y < 0.5 || y > ly - 0.5) continue;
    bool clear = true;
    int c = std::min(cells - 1, int(x / lx * cells)), e = std::min(cells - 1, int(z / lz * cells));
    for (int n : column[c * cells + e]) {
      const Drop& d = drops[n];
      double dx = std::abs(x - d.x), dz = std::abs(z - d.z);
      dx = std::min(dx, lx - dx), dz = std::min(dz, lz - dz);
      double dy = y - d.y, m = d.r + 1;
      if (dx * dx + dy * dy + dz * dz < m * m) {
        clear = false;
        break;
      }
    }
    if (clear && taken.insert(((uint64_t(j) * nx + i) * nz + k) * 4 + b).second)
      push(s, x, y, z, 3);
  }
  s.box.lo = {0, 0, 0};
  s.box.hi = {lx, ly, lz};
  s.box.periodic = {true, false, true};
  return s;
}

namespace ao_detail {

// Spheres binned in cubic cells (periodic in y and z, as the plume box is), for the overlap
// tests of the plume's clusters and vapour.
class SphereBins {
 public:
  SphereBins(double cell, const Box& box) : cell_(cell), box_(box) {
    for (int a = 0; a < 3; ++a) n_[a] = std::max(1, int(std::ceil(box.extent()[a] / cell)));
    bins_.resize(size_t(n_[0]) * n_[1] * n_[2]);
  }
  // True if a sphere at p of radius r, grown by `gap`, is clear of every sphere added.
  bool clear(const std::array<double, 3>& p, double r, double gap) const {
    bool ok = true;
    visit(p, r + gap + max_r_, [&](int bin) {
      for (int n : bins_[bin]) {
        const auto& q = spheres_[n];
        double d2 = 0;
        for (int a = 0; a < 3; ++a) {
          double d = std::abs(p[a] - q[a]);
          if (a > 0) d = std::min(d, box_.extent()[a] - d);
          d2 += d * d;
        }
        double m = r + q[3] + gap;
        if (d2 < m * m) ok = false;
      }
    });
    return ok;
  }
  void add(const std::array<double, 3>& p, double r) {
    max_r_ = std::max(max_r_, r);
    int index = int(spheres_.size());
    spheres_.push_back({p[0], p[1], p[2], r});
    std::array<int, 3> c;
    for (int a = 0; a < 3; ++a) c[a] = cell_of(p[a], a);
    bins_[(size_t(c[0]) * n_[1] + c[1]) * n_[2] + c[2]].push_back(index);
  }

 private:
  int cell_of(double v, int a) const {
    int c = int(std::floor((v - box_.lo[a]) / cell_));
    if (a == 0) return std::min(n_[0] - 1, std::max(0, c));
    return ((c % n_[a]) + n_[a]) % n_[a];
  }
  template <typename F>
  void visit(const std::array<double, 3>& p, double reach, F&& f) const {
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = int(std::floor((p[a] - reach - box_.lo[a]) / cell_));
      hi[a] = int(std::floor((p[a] + reach - box_.lo[a]) / cell_));
      if (a == 0)
        lo[a] = std::max(0, lo[a]), hi[a] = std::min(n_[0] - 1, hi[a]);
      else if (hi[a] - lo[a] >= n_[a])
        lo[a] = 0, hi[a] = n_[a] - 1;
    }
    for (int i = lo[0]; i <= hi[0]; ++i)
      for (int j = lo[1]; j <= hi[1]; ++j)
        for (int k = lo[2]; k <= hi[2]; ++k)
          f(int((size_t(i) * n_[1] + ((j % n_[1]) + n_[1]) % n_[1]) * n_[2] +
                ((k % n_[2]) + n_[2]) % n_[2]));
  }
  double cell_, max_r_ = 0;
  Box box_;
  int n_[3];
  std::vector<std::vector<int>> bins_;
  std::vector<std::array<double, 4>> spheres_;
};

}  // namespace ao_detail

// A laser-ablation-like scene of exactly `n` atoms: an fcc metal slab (x from 0 to its
// surface, periodic in y and z) whose hot spot was blown out, leaving a crater lined with
// molten metal, and above it a plume of clusters, large near the surface and smaller and more
// spread out further away, in a thinning vapour. The box is `length` times as long in x (the
// plume's axis) as across. About 75 % of the atoms are in the slab, 15 % in clusters.
// Types: 1 solid metal, 2 molten metal around the crater, 3 clusters, 4 vapour. n >= 10,000.
inline Scene laser_plume(size_t n, double length) {
  using namespace ao_detail;
  if (n < 10000)  // a smaller plume has no room for its vapour between the clusters
    throw std::invalid_argument("laser_plume: " + std::to_string(n) +
                                " atoms are too few; it makes 10,000 or more");
  const uint64_t seed = 53;
  const double density = 0.85, a = std::cbrt(4 / density), jitter = 0.08;
  // The slab is 0.45 box widths thick and holds 75 % of the atoms.
  const double width_guess = std::cbrt(0.75 * double(n) / (0.45 * density));
  const int cells = std::max(4, int(std::lround(width_guess / a)));
  const double w = cells * a, surface = 0.45 * w, lx = length * w;
  const double crater = 0.22 * w;  // radius of the crater's hemisphere, centred on the surface
  const std::array<double, 3> spot{surface, w / 2, w / 2};
  Scene s;
  s.box.lo = {-1, 0, 0};  // room below the slab's jittered first layer
  s.box.hi = {lx, w, w};
  s.box.periodic = {false, true, true};
  s.position.reserve(3 * n);
  s.type.reserve(n);
  auto distance_to_spot = [&](double x, double y, double z) {
    double dx = x - spot[0], dy = std::abs(y - spot[1]), dz = std::abs(z - spot[2]);
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  };
  const int layers = int(surface / a);
  for (int64_t k = 0; k < cells && s.count() < n; ++k)
    for (int64_t j = 0; j < cells; ++j)
      for (int64_t i = 0; i < layers; ++i)
        for (int b = 0; b < 4; ++b) {
          auto p = fcc_site(i, j, k, b, a, jitter, seed);
          double r = distance_to_spot(p[0], p[1], p[2]);
          if (p[0] > surface || r < crater) continue;
          bool molten = r < crater + 0.08 * w;
          if (molten) {  // the melt is disordered: a larger jitter, fixed by the site
            auto d = ball_jitter(site_key(i, j, k, b, seed + 1), 0.2);
            for (int c = 0; c < 3; ++c) p[c] += d[c];
          }
          if (s.count() < n) push(s, p[0], p[1], p[2], molten ? 2 : 1);
        }

  // Clusters: in a cone from the crater, their size falling with the distance travelled.
  const double plume = lx - surface - 2;
  const size_t cluster_target = std::min(n, s.count() + size_t(0.15 * double(n)));
  const double max_radius = std::max(2.0, 0.07 * w);
  SphereBins bins(2 * max_radius + 2, s.box);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  for (int attempt = 0; attempt < 1000000 && s.count() < cluster_target; ++attempt) {
    double t = std::pow(u(rng), 1.6);  // more of them near the surface
    double r = 1.5 + (max_radius - 1.5) * (1 - 0.6 * t) * std::pow(u(rng), 1.5);
    double spread = crater * (0.7 + 3 * t), phi = 2 * kPi * u(rng),
           rho = spread * std::sqrt(u(rng));
    std::array<double, 3> c{surface + r + 1.5 + (plume - 2 * r - 1.5) * t,
                            spot[1] + rho * std::cos(phi), spot[2] + rho * std::sin(phi)};
    if (c[0] + r > lx - 1 || !bins.clear(c, r, 1.0)) continue;
    bins.add(c, r);
    int64_t i0 = int64_t(std::floor((c[0] - r) / a)) - 1, i1 = int64_t(std::ceil((c[0] + r) / a));
    int64_t j0 = int64_t(std::floor((c[1] - r) / a)) - 1, j1 = int64_t(std::ceil((c[1] + r) / a));
    int64_t k0 = int64_t(std::floor((c[2] - r) / a)) - 1, k1 = int64_t(std::ceil((c[2] + r) / a));
    for (int64_t i = i0; i <= i1; ++i)
      for (int64_t j = j0; j <= j1; ++j)
        for (int64_t k = k0; k <= k1; ++k)
          for (int b = 0; b < 4 && s.count() < n; ++b) {
            auto p = fcc_site(i, j, k, b, a, jitter, seed + 2);
            double dx = p[0] - c[0], dy = p[1] - c[1], dz = p[2] - c[2];
            if (dx * dx + dy * dy + dz * dz > r * r) continue;
            push(s, p[0], std::fmod(p[1] + w, w), std::fmod(p[2] + w, w), 3);
          }
  }

  // Vapour until the count is reached: sites of a coarse lattice (no two atoms closer than
  // the liquid's spacing) drawn around the plume's axis, thinning with the height, clear of the
  // clusters.
  const double va = 1.05;
  const int64_t vx = int64_t(plume / va), vyz = int64_t(w / va);
  std::normal_distribution<double> normal;
  std::unordered_set<uint64_t> taken;
  for (size_t attempt = 0; s.count() < n; ++attempt) {
    if (attempt > 1000 * n)
      throw std::runtime_error("laser_plume: no room for the vapour of " + std::to_string(n) +
                               " atoms");
    // The plume widens with the height, and with the attempts where the sites near the axis
    // are taken (a few per cent by the end for large scenes, more for small ones).
    double t = std::pow(u(rng), 2.5);
    double sigma = 0.35 * crater * (1 + 2.5 * t) * (1 + double(attempt) / (20.0 * double(n)));
    int64_t i = std::min(vx - 1, int64_t(t * vx));
    int64_t j = int64_t(std::floor((spot[1] + sigma * normal(rng)) / va));
    int64_t k = int64_t(std::floor((spot[2] + sigma * normal(rng)) / va));
    j = ((j % vyz) + vyz) % vyz, k = ((k % vyz) + vyz) % vyz;
    std::array<double, 3> p{surface + 1.5 + (i + 0.5) * va, (j + 0.5) * va, (k + 0.5) * va};
    if (!bins.clear(p, 0.5, 0.5)) continue;
    if (taken.insert((uint64_t(i) * vyz + j) * vyz + k).second) push(s, p[0], p[1], p[2], 4);
  }
  return s;
}

}  // namespace osao::scenes
