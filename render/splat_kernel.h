// The density splat's kernel, shared by pack_spheres (particles.cpp), which splats while it packs,
// and splat_spheres (splat.cpp): inline, so that each pass keeps it in its own loop. Internal to
// those two files: everything here has internal linkage, one copy per file, but axis_lanes,
// which is defined once (splat.cpp): clang gives a function's target_clones resolver external
// linkage even in an unnamed namespace, so a copy per file would be defined twice.
#pragma once

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <tuple>
#include <vector>

#include "cpu/lanes.h"
#include "splat.h"

namespace osao {

// One axis of Splatter::prepare for n spheres' coordinates p: voxel coordinates u, the weights w
// of the voxel below (less `shift`), the voxel's index times `step` added to `at`, that index in
// `layer` (z's is the last), and `outside` set where the voxel is not below `last`. Not inlined:
// its own function keeps the restrict pointers that let it be vectorized; on x86-64 with an AVX2
// clone where the CPU has it (8 lanes, no FMA: the same results, a fifth less CPU).
void axis_lanes(const float* __restrict p, size_t n, float low, float inv, float shift,
                uint32_t last, uint32_t step, int border, float* __restrict u, float* __restrict w,
                uint32_t* __restrict outside, uint32_t* __restrict at, uint32_t* __restrict layer);

namespace {
// Spheres per splat block: 5 KB, in the L1 cache when splatted.
constexpr size_t kBlock = 256;
// Block::at of a splat that needs a wrap or a clamp (grids stay far below 2^32 voxels:
// kMaxVolumeBytes).
constexpr uint32_t kNotInside = ~0u;

// A block of spheres on its way into the grid, a lane per sphere: voxel coordinates and mass, and
// where the whole splat lies inside the domain (no wrap, no clamp), its first voxel, z layer and
// trilinear weights.
struct Block {
  float u[3][kBlock], w[3][kBlock], mass[kBlock];
  uint32_t at[kBlock], layer[kBlock];
};

// Two adjacent floats of the grid as one vector (GCC's vector extension; SSE on x86-64).
typedef float Pair __attribute__((vector_size(8)));
inline void add_pair(float* at, Pair v) {
  Pair p;
  std::memcpy(&p, at, sizeof p);
  p += v;
  std::memcpy(at, &p, sizeof p);
}

// Adds particles to one thread's grid. Single precision: a voxel index needs no more.
struct Splatter {
  Splat mode = Splat::voxel;
  int dims[3] = {1, 1, 1}, cells[3] = {1, 1, 1};
  bool periodic[3] = {false, false, false};
  float lo[3] = {0, 0, 0}, inv_voxel[3] = {1, 1, 1};
  double sphere_to_density = 0;  // 4/3 pi g / voxel volume

  Splatter() = default;
  Splatter(const VolumeGrid& g, float factor) : mode(g.splat) {
    auto d = g.dims();
    for (int a = 0; a < 3; ++a) {
      dims[a] = d[a], cells[a] = g.cells[a], periodic[a] = g.periodic[a];
      lo[a] = float(g.lo[a]);
      inv_voxel[a] = float(1 / g.voxel[a]);
    }
    sphere_to_density = 4.0 / 3.0 * M_PI * factor / g.voxel_volume();
  }

  // The voxel along axis `a` of voxel coordinate `i`: wrapped where periodic, clamped into the
  // domain (inside the empty border) elsewhere.
  int voxel(int i, int a) const {
    const int n = cells[a];
    if (periodic[a]) return unsigned(i) < unsigned(n) ? i : ((i % n) + n) % n;
    return std::clamp(i, 0, n - 1) + 1;
  }

  // Voxel coordinate along axis a, wrapped into [0, n) where periodic (far-off values too).
  float coordinate(float p, int a) const {
    float u = (p - lo[a]) * inv_voxel[a];
    if (periodic[a] && !(u >= -1 && u < cells[a] + 1)) u -= cells[a] * std::floor(u / cells[a]);
    return u;
  }

  // The index of voxel coordinate i along axis a, times the axis stride.
  size_t slot(int i, int a, size_t stride) const {
    return size_t(periodic[a] ? voxel(i, a) : std::clamp(i, -1, cells[a]) + 1) * stride;
  }

  // The z layer where the splat of voxel coordinate u (along z) starts.
  inline size_t layer(float u) const {
    const int k = floor_int(mode == Splat::voxel ? u : u - 0.5f);
    return unsigned(k) < unsigned(cells[2]) ? size_t(k + !periodic[2])
           : mode == Splat::voxel           ? size_t(voxel(k, 2))
                                            : slot(k, 2, 1);
  }
  size_t layer_of(float z) const { return layer(coordinate(z, 2)); }

  // The particle's voxel coordinates and density, and the z layer its splat starts in.
  inline Deposit deposit(float x, float y, float z, float mass, size_t& first_layer) const {
    const Deposit d{{coordinate(x, 0), coordinate(y, 1), coordinate(z, 2)}, mass};
    first_layer = layer(d.u[2]);
    return d;
  }

  // Fills `b` from n <= kBlock spheres, in loops without branches (vectorized); the same
  // arithmetic as deposit() and add(), whose general paths take the splats not inside.
  inline __attribute__((always_inline)) void prepare(const Sphere* s, size_t n, Block& b) const {
    float p[4][kBlock];
    uint32_t alpha[kBlock];
    for (size_t i = 0; i < n; ++i)
      p[0][i] = s[i].x, p[1][i] = s[i].y, p[2][i] = s[i].z, p[3][i] = s[i].radius,
      alpha[i] = s[i].rgba >> 24;
    for (size_t i = 0; i < n; ++i) {
      const double r = p[3][i];  // as drawn, as the cones' own-splat share sees it
      // A see-through sphere (`opacity`) counts as much as it hides; an opaque one exactly once.
      // Clamped: converting a double beyond float range is undefined.
      const double m = r * r * r * sphere_to_density * (alpha[i] / 255.0);
      b.mass[i] = float(1e38 < m ? 1e38 : m);  // std::min, written out: vectorized
    }
    lanes(p, n, lo, inv_voxel, b);
  }

  // The same for n <= kBlock binned deposits, from their voxel coordinates ((u - 0) * 1 is u).
  inline __attribute__((always_inline)) void prepare(const Deposit* d, size_t n, Block& b) const {
    float p[4][kBlock];
    for (size_t i = 0; i < n; ++i)
      p[0][i] = d[i].u[0], p[1][i] = d[i].u[1], p[2][i] = d[i].u[2], b.mass[i] = d[i].mass;
    const float zero[3] = {0, 0, 0}, one[3] = {1, 1, 1};
    lanes(p, n, zero, one, b);
  }

  // Block::at, layer, w and u of coordinates p (voxel coordinates (p - low) * inv).
  inline __attribute__((always_inline)) void lanes(const float (*p)[kBlock], size_t n,
                                                   const float low[3], const float inv[3],
                                                   Block& b) const {
    const uint32_t stride[3] = {1, uint32_t(dims[0]), uint32_t(dims[0]) * uint32_t(dims[1])};
    const float shift = mode == Splat::trilinear ? 0.5f : 0.0f;
    uint32_t outside[kBlock] = {};
    for (size_t i = 0; i < n; ++i) b.at[i] = 0;
    for (int a = 0; a < 3; ++a)
      axis_lanes(p[a], n, low[a], inv[a], shift, uint32_t(cells[a] - (mode == Splat::trilinear)),
                 stride[a], !periodic[a], b.u[a], b.w[a], outside, b.at, b.layer);
    for (size_t i = 0; i < n; ++i) b.at[i] = outside[i] ? kNotInside : b.at[i];
  }

  // Lane i of a block inside the domain into the grid.
  inline __attribute__((always_inline)) void add_inside(float* __restrict grid, const Block& b,
                                                        size_t i) const {
    const size_t at = b.at[i];
    const float mass = b.mass[i];
    if (mode == Splat::voxel) {
      grid[at] += mass;
      return;
    }
    const size_t sy = size_t(dims[0]), sz = sy * size_t(dims[1]);
    const float wy = b.w[1][i], wz = b.w[2][i];
    const Pair wx = {1 - b.w[0][i], b.w[0][i]};
    add_pair(grid + at, mass * (1 - wy) * (1 - wz) * wx);
    add_pair(grid + at + sy, mass * wy * (1 - wz) * wx);
    add_pair(grid + at + sz, mass * (1 - wy) * wz * wx);
    add_pair(grid + at + sy + sz, mass * wy * wz * wx);
  }

  inline __attribute__((always_inline)) void add(float* __restrict grid, const Deposit& d) const {
    const float* u = d.u;
    const float mass = d.mass;
    const size_t stride[3] = {1, size_t(dims[0]), size_t(dims[0]) * dims[1]};
    if (mode == Splat::voxel) {
      size_t at = 0;
      for (int a = 0; a < 3; ++a) {
        const int i = floor_int(u[a]);
        // Inside the domain (the common case) the index needs no wrap or clamp.
        at += unsigned(i) < unsigned(cells[a]) ? size_t(i + !periodic[a]) * stride[a]
                                               : size_t(voxel(i, a)) * stride[a];
      }
      grid[at] += mass;
      return;
    }
    // Cloud-in-cell: the 8 voxel centres around the particle. On non-periodic axes the weight
    // may fall on a border voxel, which then holds the density just outside the domain.
    int k[3];
    float w[3];
    bool inside = true;  // all 8 voxels inside the domain: no wrap, no clamp
    for (int a = 0; a < 3; ++a) {
      const float v = u[a] - 0.5f;
      k[a] = floor_int(v);
      w[a] = v - float(k[a]);
      inside &= unsigned(k[a]) < unsigned(cells[a] - 1);
    }
    if (inside) {  // the common case: the x neighbours are adjacent, added as one pair
      const size_t at = size_t(k[0] + !periodic[0]) + size_t(k[1] + !periodic[1]) * stride[1] +
                        size_t(k[2] + !periodic[2]) * stride[2];
      const Pair wx = {1 - w[0], w[0]};
      add_pair(grid + at, mass * (1 - w[1]) * (1 - w[2]) * wx);
      add_pair(grid + at + stride[1], mass * w[1] * (1 - w[2]) * wx);
      add_pair(grid + at + stride[2], mass * (1 - w[1]) * w[2] * wx);
      add_pair(grid + at + stride[1] + stride[2], mass * w[1] * w[2] * wx);
      return;
    }
    size_t lo_at[3], hi_at[3];
    for (int a = 0; a < 3; ++a)
      lo_at[a] = slot(k[a], a, stride[a]), hi_at[a] = slot(k[a] + 1, a, stride[a]);
    const float wx0 = 1 - w[0], wx1 = w[0];
    for (int c = 0; c < 4; ++c) {
      const size_t row = (c & 1 ? hi_at[1] : lo_at[1]) + (c & 2 ? hi_at[2] : lo_at[2]);
      const float m = mass * (c & 1 ? w[1] : 1 - w[1]) * (c & 2 ? w[2] : 1 - w[2]);
      grid[row + lo_at[0]] += m * wx0;
      grid[row + hi_at[0]] += m * wx1;
    }
  }
};

// The volume and this frame's scratch of pack's splat, emptied (their memory kept).
void splat_bins(DensityVolume* volume, float g, int nthreads, SplatScratch& scratch,
                std::optional<Splatter>& splat) {
  splat.emplace(volume->grid, g);
  volume->density.resize(volume->grid.size());
  scratch.bins.resize(nthreads);
  for (auto& layers : scratch.bins) {
    layers.resize(size_t(volume->grid.dims()[2]));
    for (auto& bin : layers) bin.clear();
  }
}

// The z layers of the volume that thread t of `team` owns in equal ranges: [first, end), at
// least two (so that the ranges' last layers lie apart, also across a periodic wrap); none for
// threads beyond layers / 2.
std::pair<size_t, size_t> own_layers(const Splatter& splatter, int t, int team) {
  const size_t layers = size_t(splatter.dims[2]);
  const int workers = int(std::max<size_t>(1, std::min<size_t>(team, layers / 2)));
  if (t >= workers) return {layers, layers};
  return {layers * t / workers, layers * (t + 1) / workers};
}

// Which z layers each thread owns this frame, and whether the particles lie in spatial order,
// from pairs of consecutive particles sampled in each thread's range (`z_of(i)`: particle i's z,
// NaN to pass over it). In order (a simulation's, sorted by cells): 90 % of the pairs lie in the
// same or the next layer; then, where the threads' samples lie in separate slabs (in some order
// of the threads), each thread owns the layers of its slab and the boundaries fall between them;
// otherwise equal ranges.
template <typename ZOf>
void plan_layers(const Splatter& splatter, size_t count, int team, ZOf&& z_of,
                 SplatScratch& scratch) {
  constexpr size_t kPairs = 32;
  const size_t layers = size_t(splatter.dims[2]);
  std::vector<std::pair<size_t, size_t>> slab(team);  // low and high sampled layer
  size_t pairs = 0, near = 0;
  std::vector<size_t> sample;
  for (int t = 0; t < team; ++t) {
    const size_t begin = count * t / team, n = count * (t + 1) / team - begin;
    sample.clear();
    for (size_t j = 0; n >= 2 && j < kPairs; ++j) {
      const size_t i = begin + (n - 1) * j / kPairs;
      const double z0 = z_of(i), z1 = z_of(i + 1);
      if (!(std::abs(z0) < 1e30 && std::abs(z1) < 1e30)) continue;
      const size_t l0 = splatter.layer_of(float(z0)), l1 = splatter.layer_of(float(z1));
      ++pairs, near += l1 + 1 >= l0 && l1 <= l0 + 1;
      sample.push_back(l0);
    }
    std::sort(sample.begin(), sample.end());
    // The second lowest and highest: one particle off its slab does not move the boundaries.
    const size_t k = sample.size() > 4;
    slab[t] = sample.empty() ? std::pair{layers, layers}
                             : std::pair{sample[k], sample[sample.size() - 1 - k]};
  }
  scratch.in_order = near * 10 >= pairs * 9;
  scratch.first.resize(team), scratch.end.resize(team);
  std::vector<int> order(team);
  for (int t = 0; t < team; ++t) order[t] = t;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return slab[a] < slab[b]; });
  bool slabs = scratch.in_order;
  scratch.first[order[0]] = 0, scratch.end[order[team - 1]] = layers;
  for (int q = 1; q < team && slabs; ++q) {
    const auto below = slab[order[q - 1]], above = slab[order[q]];
    slabs = above.first + 1 >= below.second && above.first < layers;
    const size_t boundary = (below.second + above.first + 1) / 2;
    scratch.end[order[q - 1]] = scratch.first[order[q]] = boundary;
  }
  for (int t = 0; t < team && slabs; ++t)
    slabs = scratch.end[t] >= scratch.first[t] + 2 && scratch.end[t] <= layers;
  if (slabs) return;
  for (int t = 0; t < team; ++t)
    std::tie(scratch.first[t], scratch.end[t]) = own_layers(splatter, t, team);
}

// One thread's part of the splat, inside the parallel region of pack or splat_spheres: it zeroes
// the z layers it owns, adds a particle straight into the volume when the particles are in order
// and its splat stays inside those layers, and otherwise bins its deposit by layer; finish()
// splats the bins. The Splatter is passed to each call, never kept: the caller's private copy,
// whose address nothing holds, so that stores into the grid cannot alias it and its fields stay
// in registers.
struct ThreadSplat {
  SplatScratch& scratch;
  float* grid;  // the volume
  int t, team;
  size_t first, end;  // the layers this thread owns
  size_t direct = 0;  // particles whose splat starts in [first, first + direct) go straight in
  Block block;

  ThreadSplat(const Splatter& splatter, SplatScratch& sc, float* volume, int thread, int threads)
      : scratch(sc), grid(volume), t(thread), team(threads), first(sc.first[t]), end(sc.end[t]) {
    const size_t reach = splatter.mode == Splat::trilinear;  // the splat's layers beyond its first
    if (scratch.in_order && end > first + reach) direct = end - reach - first;
    const size_t layer = size_t(splatter.dims[0]) * splatter.dims[1];
    std::fill(grid + first * layer, grid + end * layer, 0.0f);
  }

  // Adds n spheres, a block at a time.
  inline __attribute__((always_inline)) void add(const Splatter& splatter, const Sphere* spheres,
                                                 size_t n) {
    for (size_t b = 0; b < n; b += kBlock)
      add_block(splatter, spheres + b, std::min(kBlock, n - b));
  }

  inline __attribute__((always_inline)) void add_block(const Splatter& splatter,
                                                       const Sphere* spheres, size_t n) {
    splatter.prepare(spheres, n, block);
    auto& bins = scratch.bins[t];
    // Four interleaved quarters of the block: consecutive particles in spatial order add into the
    // same voxels, and each add would wait for the one before.
    const size_t quarter = (n + 3) / 4;
    for (size_t j = 0; j < 4 * quarter; ++j) {
      const size_t i = j / 4 + (j % 4) * quarter;
      if (i >= n) continue;
      size_t layer;
      if (block.at[i] != kNotInside) {
        layer = block.layer[i];
        if (layer - first < direct) {
          splatter.add_inside(grid, block, i);
          continue;
        }
        bins[layer].push_back(
            Deposit{{block.u[0][i], block.u[1][i], block.u[2][i]}, block.mass[i]});
        continue;
      }
      const Sphere& s = spheres[i];
      const Deposit d = splatter.deposit(s.x, s.y, s.z, block.mass[i], layer);
      if (layer - first < direct)
        splatter.add(grid, d);
      else
        bins[layer].push_back(d);
    }
  }

  // After a barrier (every thread's layers zeroed and its particles added or binned): thread t
  // splats every thread's bins for its layers. A layer's splat reaches into the next layer
  // (trilinear), so each range's last layer is splatted after a second barrier, when the range
  // that follows is done.
  void finish(const Splatter& from) {
    const Splatter splatter = from;  // private, as above
    auto splat = [&](size_t z) {
      for (int k = 0; k < team; ++k) {
        const std::vector<Deposit>& bin = scratch.bins[k][z];
        for (size_t b = 0; b < bin.size(); b += kBlock) {  // a block at a time, as add_block
          const size_t n = std::min(kBlock, bin.size() - b);
          splatter.prepare(bin.data() + b, n, block);
          for (size_t i = 0; i < n; ++i)
            if (block.at[i] != kNotInside)
              splatter.add_inside(grid, block, i);
            else
              splatter.add(grid, bin[b + i]);
        }
      }
    };
    for (size_t z = first; z + 1 < end; ++z) splat(z);
#pragma omp barrier
    if (end > first) splat(end - 1);
  }
};

// One sphere's mass into the grid, serially (ellipsoid runs are small).
void deposit_sphere(const Splatter& splat, float* grid, double x, double y, double z, double r) {
  size_t layer;
  // Clamped: converting a double beyond float range is undefined.
  splat.add(grid, splat.deposit(x, y, z, float(std::min(r * r * r * splat.sphere_to_density, 1e38)),
                                layer));
}

}  // namespace
}  // namespace osao
