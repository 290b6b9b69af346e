// The contact term of vertex_cones on the CPU: per pixel, the occlusion of the few spheres that
// touch or nearly touch the pixel's sphere, in closed form. Where spheres touch, most of a
// picture's shading varies inside each sphere (the dark ring where it meets its neighbours),
// which neither the per-sphere cones nor a density sample one voxel out can follow; the
// neighbours' own geometry can, at any voxel size.
//
// A sphere of radius R whose centre lies at v from a surface point with unit normal n blocks
// the cosine-weighted share F = g(s) (R / |v|)^3 of the point's sky, s = n.v / R: g(s) = s while
// the sphere is wholly above the horizon (s >= 1: the exact form factor cos(theta) sin^2(alpha)),
// (s + 1)^2 / 4 while the horizon cuts it (-1 < s < 1; the exact form needs acos and atan, this
// one meets it with the same value and slope at s = 1 and vanishes with zero slope at s = -1), 0
// below. Several neighbours: the product of what each lets through.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "cpu/lanes.h"
#include "frame.h"

namespace osao {

// Neighbours go through the lanes this many at a time; each sphere's list is padded to it.
constexpr int kContactLanes = 8;

// How the term joins the cones: the cones read the neighbours too, blurred over a voxel, so a
// pixel's ambient factor is multiplied by its visibility V over the share of it the cones saw
// already, estimated as V at the six axis points, blended as the cones' six factors are, to this
// power (0: the cones saw none of it, 1: all of it). 0.5 scored best on the AO suite, and alone
// kept the mean error at most ssao's on every deck (bench/RESULTS.md, "The contact term").
constexpr float kContactShare = 0.5f;

// A neighbour's weight falls from 1 to 0 over this share of its range (the far end).
constexpr float kContactFade = 0.25f;
// Cells are the reach / kContactSpan wide, and a sphere's neighbours lie within kContactSpan
// cells of its own: 5^3 cells of half the reach hold 0.58 of the candidates of 3^3 of the whole.
constexpr int kContactSpan = 2;

// A grid of cubic cells on a lattice of multiples of its edge (set by the reach, so the same on
// every rank), holding copies of the spheres near the ones whose neighbours are sought, cell by
// cell and in position order within each: scans read memory in order, and any rank finds a
// sphere's neighbours in the same order.
struct ContactGrid {
  float lo[3] = {0, 0, 0}, inv_cell = 1;  // lo: where cell 0 starts
  int first[3] = {0, 0, 0};  // cell 0's lattice cell: a point's is floor(x x inv_cell) - first
  int n[3] = {1, 1, 1};
  std::vector<uint32_t> start;  // cell c's spheres: spheres[start[c] .. start[c + 1])
  std::vector<Sphere> spheres;
  size_t cells() const { return size_t(n[0]) * n[1] * n[2]; }
};

// At most this many cells: a scene far wider than its spheres gets cells wider than the reach.
constexpr size_t kContactMaxCells = size_t(1) << 22;

// The grid's lattice (its lo, edge and counts; no spheres) over centres from lo to hi for
// `range` and the largest radius: cells of range x 2 max_radius / kContactSpan, kContactSpan
// more on each side, on multiples of the edge (doubled until at most kContactMaxCells).
void set_contact_lattice(const float lo[3], const float hi[3], float range, float max_radius,
                         ContactGrid& grid);

// Neighbours as columns.
struct ContactColumns {
  std::vector<float> u[3];   // each neighbour's centre less the sphere's (world)
  std::vector<float> reach;  // |u|^2 + r^2: a surface point's squared distance is this - 2 r n.u
  std::vector<float> inv_radius, radius, weight;  // 1 / R, R, the fade (0: padding)
  void resize(size_t n);
};

// For each of a frame's visible spheres, its neighbours: the spheres whose centres lie within
// `range` x (r + R) of its centre (r its radius, R theirs), itself left out, each weighted from 1
// down to 0 over the last quarter of that distance so that a neighbour moving out of range fades
// (and by its opacity: find_contacts).
// In a fixed order (cells of a lattice, by position in each), so that the same neighbours
// multiply to the same bits on any rank, whatever order the arrays hold them in.
struct ContactLists {
  // Visible sphere k's neighbours are first[k] .. last[k] - 1 of parts[part[k]], a multiple of
  // kContactLanes: one part per thread that listed them, as it wrote them (one array would cost
  // a copy of all of them, 2 ms a frame at 500,000 fcc atoms).
  std::vector<uint32_t> first, last;
  std::vector<uint16_t> part;
  std::vector<ContactColumns> parts;
  const ContactColumns& columns(uint32_t k) const { return parts[part[k]]; }
  // Per visible sphere: the term at the six points where the axes leave it, +x +y +z -x -y -z.
  std::vector<float> axes;

  // Working buffers, kept from frame to frame: fresh pages cost more than the work done in them.
  struct Work {
    ContactGrid grid;
    std::vector<uint8_t> wanted, widening;
    // Per thread: the spheres the grid keeps, as (cell, index) pairs, and how many.
    std::vector<std::vector<uint32_t>> kept;
    std::vector<size_t> kept_count;
    std::vector<uint32_t> counts;
    std::vector<uint32_t> key, by_cell, sorting;  // the visible spheres' cells, and their order
  } work;
};

// Finds the neighbours of visible[0..visible_count) among all[0..count) and more[0..more_count)
// (which hold the visible ones too, and the hidden spheres that may occlude them), and their six
// axis terms. all's spheres occlude whole (drawn opaque), more's by their opacity, the alpha
// byte (other ranks' spheres, see-through ones): a neighbour's weight is its fade times that.
// The grid's lattice follows the largest radius: `max_radius` (under MPI every rank's, so that
// each lists a sphere's neighbours in the same order), or all's and more's where it is 0. OpenMP
// over the visible spheres.
// `lattice_lo`, `lattice_hi`: the box the grid's lattice covers (the frame's bounds: the same on
// every rank, so that its cells, capped at kContactMaxCells, are too); null: the visible
// spheres' centres.
void find_contacts(const Sphere* all, size_t count, const Sphere* visible, size_t visible_count,
                   float range, float max_radius, ContactLists& out,
                   const float* lattice_lo = nullptr, const float* lattice_hi = nullptr,
                   const Sphere* more = nullptr, size_t more_count = 0);

// The share of the sky that sphere k (of radius r) keeps at the surface point with world unit
// normal n: the product over its neighbours of 1 - weight x F. Inline, for a caller's vector
// lanes (cpu/shading.cpp): the neighbours kContactLanes at a time, each lane's product kept
// apart and the lanes multiplied in a fixed order at the end, so that no product is reordered.
inline float contact_visibility(const ContactLists& lists, uint32_t k, float r, const float n[3]) {
  float keep[kContactLanes];
  for (float& v : keep) v = 1;
  const ContactColumns& c = lists.columns(k);
  for (size_t j = lists.first[k]; j < lists.last[k]; j += kContactLanes) {
    // Columns from j on, indexed by the lane: j + l in uint32_t could wrap, and GCC then built
    // each vector from eight loads.
    const float *ux = c.u[0].data() + j, *uy = c.u[1].data() + j, *uz = c.u[2].data() + j;
    const float *reach = c.reach.data() + j, *inv_radius = c.inv_radius.data() + j;
    const float *radius = c.radius.data() + j, *weight = c.weight.data() + j;
    for (int l = 0; l < kContactLanes; ++l) {
      const float along = n[0] * ux[l] + n[1] * uy[l] + n[2] * uz[l];  // n.u
      const float s = (along - r) * inv_radius[l];                     // n.v / R, v = u - r n
      const float d2 = std::max(reach[l] - 2 * r * along, 1e-30f);     // |v|^2
      const float cut = std::min(std::max(s + 1, 0.0f), 2.0f);
      const float g = s >= 1 ? s : 0.25f * cut * cut;
      const float q = radius[l] * inverse_sqrt(d2);  // R / |v|
      keep[l] *= 1 - weight[l] * std::min(g * q * q * q, 1.0f);
    }
  }
  float v = 1;
  for (float x : keep) v *= x;
  return v;
}

}  // namespace osao
