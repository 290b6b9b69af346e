// The contact term's grid (contact.glsl's CONTACT_GRID) built on the GPU from the spheres it
// draws, as the CPU builds its own (render/cpu/contact.cpp): cells on a lattice of multiples of
// the edge, each's spheres in position order. Stages, one dispatch each:
//   0 per sphere: count it in its cell;
//   1 per block of kBlock cells: the block's total (the counts' scan, first half);
//   2 one group: the blocks' totals scanned into their offsets;
//   3 per block: each cell's start, from its block's offset (second half);
//   4 per sphere: into its cell's next slot (atomic, so in no order), with its opacity;
//   5 per cell: its spheres sorted by position (a few each: insertion), so that every frame
//     multiplies the same neighbours in the same order.
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer Spheres { float spheres[]; };
layout(std430, binding = 12) buffer ContactCells { uint contact_cells[]; };  // cells + 1 starts
layout(std430, binding = 13) buffer ContactSpheres { vec4 contact_spheres[]; };
layout(std430, binding = 14) buffer CellCounts { uint cell_counts[]; };  // zeroed by the caller
layout(std430, binding = 15) buffer BlockSums { uint block_sums[]; };
layout(std430, binding = 16) readonly buffer Halo { float halo[]; };  // other ranks' spheres
layout(std430, binding = 17) buffer ContactOpacity { float contact_opacity[]; };

uniform int stage;
uniform uint count;       // the spheres drawn
uniform uint halo_count;  // and the other occluders (contact_grid in render/sphere_renderer.cpp)
uniform uint cells;
uniform uint first;  // dispatches come in rows: the first item of this one
uniform ivec3 contact_first;
uniform float contact_inv_cell;
uniform ivec3 contact_counts;

const uint kBlock = 1024u;

// Sphere i of the drawn ones, then of the halo's.
vec4 sphere(uint i) {
  if (i < count) return vec4(spheres[5 * i], spheres[5 * i + 1], spheres[5 * i + 2], spheres[5 * i + 3]);
  uint h = i - count;
  return vec4(halo[5 * h], halo[5 * h + 1], halo[5 * h + 2], halo[5 * h + 3]);
}
// Its opacity: the drawn ones' 1 (drawn opaque, whatever their alpha), the halo's its alpha.
float opacity(uint i) {
  return i < count ? 1.0 : float(floatBitsToUint(halo[5 * (i - count) + 4]) >> 24) / 255.0;
}

// The cell of a point, or `cells` outside the grid (or no radius).
uint cell_of(vec4 s) {
  ivec3 c = ivec3(floor(s.xyz * contact_inv_cell)) - contact_first;
  if (any(lessThan(c, ivec3(0))) || any(greaterThanEqual(c, contact_counts)) || !(s.w > 0.0))
    return cells;
  return uint((c.z * contact_counts.y + c.y) * contact_counts.x + c.x);
}

// The CPU's order (render/cpu/contact.cpp): position, radius, opacity.
bool before(vec4 p, float p_opacity, vec4 q, float q_opacity) {
  if (p.x != q.x) return p.x < q.x;
  if (p.y != q.y) return p.y < q.y;
  if (p.z != q.z) return p.z < q.z;
  if (p.w != q.w) return p.w < q.w;
  return p_opacity < q_opacity;
}

void main() {
  uint i = first + gl_GlobalInvocationID.x;
  if (stage == 0 || stage == 4) {
    if (i >= count + halo_count) return;
    vec4 s = sphere(i);
    uint c = cell_of(s);
    if (c == cells) return;
    uint k = atomicAdd(cell_counts[c], 1u);
    if (stage == 4) {
      contact_spheres[contact_cells[c] + k] = s;
      contact_opacity[contact_cells[c] + k] = opacity(i);
    }
  } else if (stage == 1 || stage == 3) {
    // Block i's cells, one thread each block: kBlock cells in order.
    uint lo = i * kBlock;
    if (lo >= cells) return;
    uint hi = min(lo + kBlock, cells), at = stage == 3 ? block_sums[i] : 0u;
    for (uint c = lo; c < hi; ++c) {
      if (stage == 3) contact_cells[c] = at;
      at += cell_counts[c];
    }
    if (stage == 1) block_sums[i] = at;
    if (stage == 3 && hi == cells) contact_cells[cells] = at;
  } else if (stage == 2) {
    if (i != 0u) return;
    uint at = 0u;
    for (uint b = 0u; b * kBlock < cells; ++b) {
      uint here = block_sums[b];
      block_sums[b] = at;
      at += here;
    }
  } else if (stage == 5) {
    if (i >= cells) return;
    uint lo = contact_cells[i], hi = contact_cells[i + 1u];
    for (uint a = lo + 1u; a < hi; ++a) {
      vec4 v = contact_spheres[a];
      float o = contact_opacity[a];
      uint b = a;
      for (; b > lo && before(v, o, contact_spheres[b - 1u], contact_opacity[b - 1u]); --b) {
        contact_spheres[b] = contact_spheres[b - 1u];
        contact_opacity[b] = contact_opacity[b - 1u];
      }
      contact_spheres[b] = v;
      contact_opacity[b] = o;
    }
  }
}
