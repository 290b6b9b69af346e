// Object-space ambient occlusion from the density volume: a 3D texture with trilinear filtering
// and a mip pyramid (repeating on periodic axes, reading zero outside the volume elsewhere). Its
// parameters are the uniform block AoParams of ao_shared.h, this file's prelude.
uniform sampler3D density;
uniform mat4 view_to_texture; // world position to texture coordinate, from view space

// The paper's factor: one fetch of level 0.
float ambient_of(vec3 texture_coordinate) {
  float rho = textureLod(density, texture_coordinate, 0.0).r;
  return 1.0 - clamp(ao_strength * rho, 0.0, 1.0);
}

float ambient_at(vec3 world) { return ambient_of(world * density_scale + density_offset); }

#if defined(AO_FRAGMENT_CONES) || defined(AO_VERTEX_CONES)
// Multi-scale occlusion: cones from the surface, sampled at distances cone_start * 2^k. A sample
// reads the coarsest level whose voxels, seen from that distance, do not reach back to the
// surface it starts from (a level-l voxel is sampled no nearer than cone_spread * 2^l), so a flat
// face does not occlude itself through coarse voxels that straddle it. A sample of density rho
// (the volume fraction of spheres) stands for a path of its distance's length; a path L through
// spheres of radius r at volume fraction rho lets light through with probability
// exp(-3 rho L / (4 r)) (random packing), so the cone's visibility is exp(-attenuation * sum).

// Along one axis: the share of a particle splatted at level-0 texel coordinate c in a trilinear
// sample of level 0 at texel coordinate q, so that a sphere does not occlude itself. n0 is the
// axis's texel count; `wrap`: it repeats. The splat covers texels k, k + 1 with weights
// 1 - wk, wk, the sample reads j, j + 1 with 1 - wj, wj; the share sums the pairs that are one
// texel. Selects, no loop or branch: llvmpipe runs both sides of a branch, and a loop for the
// rare axes of one or two repeating texels cost every sample.
float own_share(float c, float q, int n0, bool wrap) {
  float k = splat_trilinear != 0 ? floor(c - 0.5) : floor(c);
  float wk = splat_trilinear != 0 ? c - 0.5 - k : 0.0;
  float s = q - 0.5;
  float j = floor(s), wj = s - j;
  float d = j - k;
  if (wrap) d -= float(n0) * round(d / float(n0));
  float same = (1.0 - wk) * (1.0 - wj) + wk * wj;  // k is j, k + 1 is j + 1
  float next = wk * (1.0 - wj), prev = (1.0 - wk) * wj;  // k + 1 is j; k is j + 1
  // Repeating over two texels, the pairs that are one alternate with d; over one, all are.
  float two = d == 0.0 ? same : next + prev;
  float many = d == 0.0 ? same : d == 1.0 ? next : d == -1.0 ? prev : 0.0;
  return wrap && n0 == 1 ? 1.0 : wrap && n0 == 2 ? two : many;
}

// The opacity of the sphere whose occlusion is being found: a see-through one (`opacity`) was
// splatted at that share of its mass. Set by the caller where it is not 1.
float own_opacity = 1.0;

// Where a sphere's own splat lies (level-0 texel coordinates of its centre) and how much it
// holds.
void own_splat(vec3 center, float radius, out vec3 own, out float mass) {
  own = (center * density_scale + density_offset) * vec3(textureSize(density, 0));
  mass = radius * radius * radius * sphere_to_density * own_opacity;
}

// Level 0 at texture coordinate tc without the sphere's own splat.
float others_density(vec3 tc, vec3 own, float own_mass) {
  ivec3 n0 = textureSize(density, 0);
  vec3 q = tc * vec3(n0);
  return textureLod(density, tc, 0.0).r -
         own_mass * own_share(own.x, q.x, n0.x, density_periodic.x != 0) *
             own_share(own.y, q.y, n0.y, density_periodic.y != 0) *
             own_share(own.z, q.z, n0.z, density_periodic.z != 0);
}

// Visibility along one cone from `start` (world, on the surface) in direction `dir`, which rises
// from the surface by `rise` (the cosine to the normal; levels follow the height above it);
// `own` is the sphere's centre in level-0 texel coordinates, `own_mass` its splatted density.
float cone_visibility(vec3 start, vec3 dir, float rise, vec3 own, float own_mass) {
  float depth = 0.0;  // sum of density times path length
  float t = cone_start;
  int k = 0;
  // Only level 0 is read near enough to hold the sphere's own density: a level-l sample lies
  // 2^l * cone_spread above the surface, beyond the reach of its splat and filter. Two loops,
  // not one with a choice per sample: the choice would read both ways on llvmpipe.
  for (; k < 24 && t * rise < 2.0 * cone_spread; ++k, t *= 2.0) {
    vec3 tc = (start + dir * t) * density_scale + density_offset;
    depth += max(others_density(tc, own, own_mass), 0.0) * t;
  }
  for (; k < 24; ++k, t *= 2.0) {
    int l = int(log2(t * rise / cone_spread));
    if (l >= cone_levels) break;
    vec3 tc = (start + dir * t) * density_scale + density_offset;
    depth += max(textureLod(density, tc, float(l)).r, 0.0) * t;
  }
  return exp(-cone_attenuation * depth);
}

// A per-pixel level-0 sample at `cone_near` (world) from the surface for the near field, which
// the per-sphere cones of vertex_cones (blended over six directions) cannot resolve; 0: none.

float near_visibility(vec3 center, float radius, vec3 n) {
  vec3 own;
  float mass;
  own_splat(center, radius, own, mass);
  vec3 tc = (center + n * (radius + cone_near)) * density_scale + density_offset;
  return exp(-cone_attenuation * max(others_density(tc, own, mass), 0.0) * cone_near);
}


// Ambient factor at a point of the sphere (centre, radius, world) with outward normal n: the
// normal's cone and cone_count cones tilted about it, their weighted mean to cone_power.
float cone_ambient(vec3 center, float radius, vec3 n) {
  vec3 own;
  float mass;
  own_splat(center, radius, own, mass);
  vec3 start = center + n * radius;
  float sum = cone_visibility(start, n, 1.0, own, mass), weight = 1.0;
  vec3 t1 = normalize(abs(n.x) < 0.9 ? cross(n, vec3(1, 0, 0)) : cross(n, vec3(0, 1, 0)));
  vec3 t2 = cross(n, t1);
  float c = cos(cone_tilt), s = sin(cone_tilt);
  for (int i = 0; i < cone_count; ++i) {
    float phi = 6.28318530718 * float(i) / float(cone_count);
    vec3 d = c * n + s * (cos(phi) * t1 + sin(phi) * t2);
    sum += cone_tilt_weight * cone_visibility(center + d * radius, d, c, own, mass);
    weight += cone_tilt_weight;
  }
  return pow(sum / weight, cone_power);
}

uniform int axis_cone_count;  // 18: the count of axis_cones, as a uniform (see below)
const float h = 0.70710678;
const vec3 axis_cones[18] = vec3[](
    vec3(1, 0, 0), vec3(-1, 0, 0), vec3(0, 1, 0), vec3(0, -1, 0), vec3(0, 0, 1), vec3(0, 0, -1),
    vec3(h, h, 0), vec3(-h, h, 0), vec3(h, -h, 0), vec3(-h, -h, 0), vec3(h, 0, h),
    vec3(-h, 0, h), vec3(h, 0, -h), vec3(-h, 0, -h), vec3(0, h, h), vec3(0, -h, h),
    vec3(0, h, -h), vec3(0, -h, -h));

// The six axis factors of one sphere (sphere_ao.comp). With four cones tilted 45 degrees, the
// tilted cones of neighbouring axes coincide (the twelve edge directions), so 18 cones serve all
// six instead of 30.
void axis_ambient(vec3 center, float radius, out vec3 plus, out vec3 minus) {
  if (cone_count != 4 || abs(cone_tilt - 0.785398163) > 1e-4) {
    for (int a = 0; a < 3; ++a) {
      vec3 axis = vec3(0.0);
      axis[a] = 1.0;
      plus[a] = cone_ambient(center, radius, axis);
      minus[a] = cone_ambient(center, radius, -axis);
    }
    return;
  }
  vec3 own;
  float mass;
  own_splat(center, radius, own, mass);
  // One call site in a loop the compiler cannot unroll (its count is a uniform): llvmpipe
  // inlines the whole texture fetch at every call site, and 18 unrolled cones ran 3x slower.
  plus = vec3(0.0);
  minus = vec3(0.0);
  for (int c = 0; c < axis_cone_count; ++c) {
    vec3 d = axis_cones[c];
    float rise = c < 6 ? 1.0 : 0.70710678;
    float v = cone_visibility(center + d * radius, d, rise, own, mass);
    float w = c < 6 ? v : cone_tilt_weight * v;
    plus += w * vec3(greaterThan(d, vec3(0.1)));
    minus += w * vec3(lessThan(d, vec3(-0.1)));
  }
  float weight = 1.0 + 4.0 * cone_tilt_weight;
  plus = pow(plus / weight, vec3(cone_power));
  minus = pow(minus / weight, vec3(cone_power));
}
#endif
