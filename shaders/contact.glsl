// vertex_cones' contact term (render/cpu/contact.h, whose comments give the form factor): the
// share of a surface point's sky that the spheres touching its sphere leave, in one of two
// ways. CONTACT_LISTS: the neighbours the CPU listed for each culled sphere (software
// rasterizers, whose CPU culls). CONTACT_GRID: a grid of all spheres (contact_grid.comp builds
// it as the CPU builds its own), searched here: a GPU draws without culling. Both take the
// neighbours in the order of the CPU's lists, one at a time (the CPU eight lanes at a time, and
// its inverse square root to 5e-6): the paths agree to within one 8-bit step, not bit for bit.

// What a neighbour at u from the centre of a sphere of radius r (|u|^2 + r^2: `reach`) of
// radius R (1 / R: inv_radius) lets through at the surface point of world normal n.
float contact_kept(vec3 u, float reach, float inv_radius, float radius, float weight, float r,
                   vec3 n) {
  float along = dot(n, u);
  float s = (along - r) * inv_radius;
  float d2 = max(reach - 2.0 * r * along, 1e-30);
  float c = clamp(s + 1.0, 0.0, 2.0);
  float g = s >= 1.0 ? s : 0.25 * c * c;
  float q = radius * inversesqrt(d2);
  return 1.0 - weight * min(g * q * q * q, 1.0);
}

#ifdef CONTACT_LISTS
// Per sphere the range of its neighbours; two vec4 per neighbour: (u, reach), (1 / R, R,
// weight, 0).
layout(std430, binding = 9) readonly buffer ContactRange { uint contact_range[]; };
layout(std430, binding = 10) readonly buffer ContactNear { vec4 contact_near[]; };

float contact_visibility(int i, vec3 center, float r, vec3 n) {
  float keep = 1.0;
  for (uint j = contact_range[2 * i]; j < contact_range[2 * i + 1]; ++j) {
    vec4 a = contact_near[2 * j], b = contact_near[2 * j + 1];
    keep *= contact_kept(a.xyz, a.w, b.x, b.y, b.z, r, n);
  }
  return keep;
}
#endif

#ifdef CONTACT_GRID
// Cells on a lattice (1 / edge; the lattice cell of cell 0, contact_first; counts), each's
// spheres (x, y, z, R) in position order, and their opacities; a sphere's neighbours lie within
// contact_span cells of its own.
layout(std430, binding = 12) readonly buffer ContactCells { uint contact_cells[]; };
layout(std430, binding = 13) readonly buffer ContactSpheres { vec4 contact_spheres[]; };
layout(std430, binding = 17) readonly buffer ContactOpacity { float contact_opacity[]; };
uniform ivec3 contact_first;
uniform float contact_inv_cell;
uniform ivec3 contact_counts;
uniform int contact_span;
uniform float contact_range;  // RenderStyle::contact
uniform float contact_fade;   // contact.h's kContactFade

float contact_visibility(int i, vec3 center, float r, vec3 n) {
  ivec3 c = ivec3(floor(center * contact_inv_cell)) - contact_first;
  if (any(lessThan(c, ivec3(0))) || any(greaterThanEqual(c, contact_counts))) return 1.0;
  ivec3 lo = max(c - contact_span, ivec3(0)), hi = min(c + contact_span, contact_counts - 1);
  float keep = 1.0;
  for (int z = lo.z; z <= hi.z; ++z)
    for (int y = lo.y; y <= hi.y; ++y) {
      int row = (z * contact_counts.y + y) * contact_counts.x;
      for (uint at = contact_cells[row + lo.x]; at < contact_cells[row + hi.x + 1]; ++at) {
        vec4 o = contact_spheres[at];
        vec3 u = o.xyz - center;
        float d2 = dot(u, u), cut = contact_range * (r + o.w);
        float w = min((cut - sqrt(d2)) / (contact_fade * cut), 1.0);
        if (w > 0.0 && !(d2 == 0.0 && o.w == r))  // near, and not itself
          keep *= contact_kept(u, d2 + r * r, 1.0 / o.w, o.w, w * contact_opacity[at], r, n);
      }
    }
  return keep;
}
#endif

#if defined(CONTACT_LISTS) || defined(CONTACT_GRID)
// Per sphere the term at its six axis points, +x +y +z -x -y -z (the CPU's, or contact_axes.comp's).
layout(std430, binding = 11) buffer ContactAxes { float contact_axes[]; };
uniform float contact_strength;  // RenderStyle::contact_strength
uniform float contact_share;     // contact.h's kContactShare

// The factor on sphere i's ambient factor at world normal n: its visibility over the share of
// it the cones took (the six axis terms blended as the cones' six factors are).
float contact_factor(int i, vec3 center, float r, vec3 n) {
  float keep = contact_visibility(i, center, r, n);
  vec3 w = n * n;
  vec3 plus = vec3(contact_axes[6 * i], contact_axes[6 * i + 1], contact_axes[6 * i + 2]);
  vec3 minus = vec3(contact_axes[6 * i + 3], contact_axes[6 * i + 4], contact_axes[6 * i + 5]);
  float seen = max(dot(w, mix(minus, plus, step(0.0, n))) / (w.x + w.y + w.z), 1e-6);
  return exp2(contact_strength * (log2(max(keep, 1e-6)) - contact_share * log2(seen)));
}
#endif
