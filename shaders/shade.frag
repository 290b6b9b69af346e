// Shading pass of the impostors (docs/design.md, "Deferred shading"): each pixel shades the one
// particle the visibility pass left nearest there, so the ambient occlusion and the lighting run
// once per pixel instead of once per rasterized fragment of every overlapping quad (six to eight
// per pixel on dense MD data, where the visibility pass cannot reject hidden fragments early:
// it writes gl_FragDepth). The hit is found again from the particle, exactly as that pass did.
layout(std430, binding = 0) readonly buffer Spheres { float spheres[]; };
#ifdef AO_VERTEX_CONES
// Six unorm8 factors per particle (sphere_ao.comp): +x +y +z, then -x -y -z.
layout(std430, binding = 2) readonly buffer SphereAmbient { uint sphere_ambient[]; };
#endif
// The program for frames with ellipsoids (ELLIPSOIDS) reads their buffers too; the one without
// has no ellipsoid code at all (llvmpipe runs both sides of a branch under a mask).
#ifdef ELLIPSOIDS
layout(std430, binding = 3) readonly buffer Shapes { vec4 shapes[]; };
layout(std430, binding = 4) readonly buffer EllipsoidSpheres { float ellipsoid_spheres[]; };
#ifdef AO_VERTEX_CONES
layout(std430, binding = 5) readonly buffer EllipsoidAmbient { uint ellipsoid_ambient[]; };
#endif
#endif
// And the one for frames with bonds (BONDS) theirs (bond.glsl).
#if defined(BONDS) && defined(AO_VERTEX_CONES)
layout(std430, binding = 8) readonly buffer BondAmbient { uint bond_ambient[]; };
#endif

// The visibility pass's: index + 1, the top bit for ellipsoids, the next for half bonds; 0 none.
uniform usampler2D ids;
uniform mat4 view;
uniform mat4 view_to_world;
uniform int shade;  // 0 lit, 1 colour, 2 ambient factor as grey
uniform float ao_gain;  // the light is scaled by min(1, ao_gain x the ambient factor)

layout(location = 0) out vec4 frag_color;
layout(location = 1) out float frag_ambient;

// The six per-particle factors, weighted by the squared world normal on the side it points to.
float axis_ambient(vec3 world_n, vec3 plus, vec3 minus) {
  vec3 w = world_n * world_n;
  vec3 side = mix(minus, plus, step(0.0, world_n));
  // Blend the occlusion, not the factor, so no occlusion gives exactly 1; normalize because
  // |n|^2 is 1 only to float rounding.
  return 1.0 - clamp(dot(w, 1.0 - side) / (w.x + w.y + w.z), 0.0, 1.0);
}

// The paper's six fetches (`ao vertex`) at `reach` along each world axis from the centre.
float paper_axis_ambient(vec3 center, vec3 reach, vec3 world_n) {
  vec3 plus, minus;
  for (int a = 0; a < 3; ++a) {
    vec3 axis = vec3(0.0);
    axis[a] = reach[a];
    plus[a] = ambient_at(center + axis);
    minus[a] = ambient_at(center - axis);
  }
  return axis_ambient(world_n, plus, minus);
}

const int kSphere = 0, kEllipsoid = 1, kBond = 2;

// The ambient factor at `hit` (view space, unit normal n) of particle i of `kind`: a sphere
// (centre and radius in the world); an ellipsoid whose world axes are `world_axes`; a half
// bond, whose cones are its atom's (sphere i of the bonds' atoms, at `center`, `radius`).
float particle_ambient(int i, int kind, vec3 center, float radius, vec3 hit, vec3 n,
                       vec3 shape, mat3 world_axes) {
  bool ellipsoid = kind == kEllipsoid;
  float ambient = 1.0;
#if defined(AO_FRAGMENT)
  // One fetch, a little outside the surface along the normal (lengths are the same in view and
  // world space, so the offset is taken in view space).
  ambient = ambient_of((view_to_texture * vec4(hit + n * ao_offset, 1.0)).xyz);
#elif defined(AO_FRAGMENT_CONES)
  // An ellipsoid's cones are its volume-equivalent sphere's, along the surface's normal.
  vec3 world_n = mat3(view_to_world) * n;
  ambient = cone_ambient(center, radius, normalize(world_n));
#elif defined(AO_VERTEX)
  vec3 world_n = mat3(view_to_world) * n;
  vec3 reach = vec3(radius + ao_offset);
#ifdef ELLIPSOIDS
  if (ellipsoid) {
    // The surface's reach along each world axis plus the offset.
    for (int a = 0; a < 3; ++a)
      reach[a] = length(vec3(world_axes[0][a] * shape.x, world_axes[1][a] * shape.y,
                             world_axes[2][a] * shape.z)) + ao_offset;
    world_n = normalize(world_n);
  }
#endif
  ambient = paper_axis_ambient(center, reach, world_n);
#elif defined(AO_VERTEX_CONES)
  vec3 world_n = mat3(view_to_world) * n;
  uint plus, minus;
#ifdef ELLIPSOIDS
  if (ellipsoid) {
    plus = ellipsoid_ambient[2 * i], minus = ellipsoid_ambient[2 * i + 1];
    world_n = normalize(world_n);
  } else
#endif
#ifdef BONDS
  if (kind == kBond) {
    plus = bond_ambient[2 * i], minus = bond_ambient[2 * i + 1];
  } else
#endif
  {
    plus = sphere_ambient[2 * i], minus = sphere_ambient[2 * i + 1];
  }
  ambient = axis_ambient(world_n, unpackUnorm4x8(plus).xyz, unpackUnorm4x8(minus).xyz);
  // See-through particles too: at opacity 0.99 their blend shows all of it.
#if defined(CONTACT_LISTS) || defined(CONTACT_GRID)
  // Spheres: the contact term in place of the near sample.
  if (kind == kSphere) {
    ambient = min(ambient * contact_factor(i, center, radius, normalize(world_n)), 1.0);
  } else
#endif
  if (cone_near > 0.0) {
#if defined(ELLIPSOIDS) || defined(BONDS)
    if (kind != kSphere) {
      // The near sample from the hit itself: the surface is not at radius from the centre.
      vec3 own;
      float mass;
      own_splat(center, radius, own, mass);
      vec3 tc = (view_to_texture * vec4(hit + n * cone_near, 1.0)).xyz;
      ambient *= exp(-cone_attenuation * max(others_density(tc, own, mass), 0.0) * cone_near);
    } else
#endif
    {
      ambient *= near_visibility(center, radius, normalize(world_n));
    }
  }
#endif
  return ambient;
}

// A particle's lit colour (RenderStyle::shade) at hit with normal n, ambient factor `ambient`.
vec3 shaded(vec3 base, vec3 n, float ambient) {
  float light = min(ao_gain * ambient, 1.0);
  return clamp(shade == 0 ? local_lighting(base, n) * light
               : shade == 1 ? base * light
                            : vec3(ambient),
               0.0, 1.0);
}

#ifdef TRANSPARENT
// The transparent spheres (render/transparency.h), or with BONDS their half bonds: drawn as
// sphere.vert's quads (bond.vert's) over the finished opaque picture, each fragment in front of
// it shaded here and added, in fixed point, into the pixel's sums: integer additions give the
// same sums in any order, on any ranks. With SPAN or LAYERS, the first two passes: each
// fragment's distance into the pixel's span (integer min and max), then its optical depth into
// the bin of the span it lies in (integer sums), which set the weights.
#ifdef BONDS
flat in vec3 a_view, b_view;
#else
flat in vec3 center_view;
#endif
flat in float radius;
flat in uint id;
uniform sampler2D opaque_depth;  // FrameImage::depth: view distance, rows top down
uniform int picture_height;
#if defined(SPAN) || defined(LAYERS)
#define DEPTHS
layout(r32ui, binding = 0) uniform coherent uimage2DArray depths;
#else
// The first two passes' planes, combined over the ranks: front, back (ordered_bits), the bins.
uniform usampler2DArray depths;
layout(r32ui, binding = 0) uniform coherent uimage2DArray sums;
#endif

// transparency.h's ordered_bits: a float as a uint that orders as the floats do.
uint ordered_bits(float v) {
  uint b = floatBitsToUint(v);
  return (b & 0x80000000u) != 0u ? ~b : b | 0x80000000u;
}
float from_ordered_bits(uint u) {
  return uintBitsToFloat((u & 0x80000000u) != 0u ? u & 0x7fffffffu : ~u);
}
// transparency.h's span_bins and bin_at.
float span_bins(float distance, float front, float back) {
  return back > front ? clamp((distance - front) / (back - front), 0.0, 1.0) * float(kLayerBins)
                      : 0.0;
}
int bin_at(float bins) { return min(int(bins), kLayerBins - 1); }

void main() {
  vec3 origin, dir, hit, n;
  pixel_ray(origin, dir);
#ifdef BONDS
  if (!cylinder_hit(origin, dir, a_view, b_view, radius, false, false, hit, n)) discard;
#else
  if (!sphere_hit(origin, dir, center_view, radius, false, hit, n)) discard;
#endif
  ivec2 p = ivec2(gl_FragCoord.xy);
  float distance = -hit.z;
  if (!(distance < texelFetch(opaque_depth, ivec2(p.x, picture_height - 1 - p.y), 0).r)) discard;
  int i = int((id & 0x3fffffffu) - 1u);
#ifdef DEPTHS
#ifdef BONDS
  int atom;
  vec3 center, far_end;
  float bond_radius;
  uint packed_color;
  bond_of(i, atom, center, far_end, bond_radius, packed_color);
  float alpha = unpackUnorm4x8(packed_color).a;
#else
  float alpha = unpackUnorm4x8(floatBitsToUint(spheres[5 * i + 4])).a;
#endif
#ifdef SPAN
  // The nearest and farthest as uint min and max of bits that order as the floats do.
  uint bits = ordered_bits(distance);
  imageAtomicMin(depths, ivec3(p, 0), bits);
  imageAtomicMax(depths, ivec3(p, 1), bits);
#else
  float front = from_ordered_bits(imageLoad(depths, ivec3(p, 0)).r);
  float back = from_ordered_bits(imageLoad(depths, ivec3(p, 1)).r);
  int bin = bin_at(span_bins(distance, front, back));
  imageAtomicAdd(depths, ivec3(p, 2 + bin), uint(-log2(1.0 - alpha) * kRevealUnit + 0.5));
#endif
#else
#ifdef BONDS
  // A half bond's occlusion is its atom's (as the opaque pass shades it).
  int atom;
  vec3 center, far_end;
  float bond_radius;
  uint packed_color;
  bond_of(i, atom, center, far_end, bond_radius, packed_color);
#ifdef AO_FRAGMENT_CONES
  own_opacity = unpackUnorm4x8(floatBitsToUint(bond_atoms[5 * atom + 4])).a;
#endif
  float ambient = particle_ambient(atom, kBond, center, bond_atoms[5 * atom + 3], hit, n,
                                   vec3(0.0), mat3(1.0));
  vec4 color = unpackUnorm4x8(packed_color);
#else
  vec3 center = vec3(spheres[5 * i], spheres[5 * i + 1], spheres[5 * i + 2]);
  vec4 color = unpackUnorm4x8(floatBitsToUint(spheres[5 * i + 4]));
#ifdef AO_FRAGMENT_CONES
  own_opacity = color.a;  // its splat's share, for the cones per pixel
#endif
  float ambient = particle_ambient(i, kSphere, center, radius, hit, n, vec3(0.0), mat3(1.0));
#endif
  uvec3 c = uvec3(shaded(color.rgb, n, ambient) * 255.0 + 0.5);
  // The product of the (1 - alpha) as a sum of their logarithms (alpha <= 254/255 here).
  uint own = uint(-log2(1.0 - color.a) * kRevealUnit + 0.5);
  // The weight (transparency.h's fragment_weight): the light the pixel's other see-through
  // fragments leave in front of this one, by the bins of its span.
  float front = from_ordered_bits(texelFetch(depths, ivec3(p, 0), 0).r);
  float back = from_ordered_bits(texelFetch(depths, ivec3(p, 1), 0).r);
  float bins = span_bins(distance, front, back);
  int b = bin_at(bins);
  uint before = 0u;
  for (int j = 0; j < b; ++j) before += texelFetch(depths, ivec3(p, 2 + j), 0).r;
  uint mine = texelFetch(depths, ivec3(p, 2 + b), 0).r, others = mine > own ? mine - own : 0u;
  float depth = (float(before) + float(others) * (bins - float(b))) * (1.0 / kRevealUnit);
  uint q = uint(color.a * exp2(-depth) * kWeightUnit + 0.5);
  imageAtomicAdd(sums, ivec3(p, 0), q * c.r);
  imageAtomicAdd(sums, ivec3(p, 1), q * c.g);
  imageAtomicAdd(sums, ivec3(p, 2), q * c.b);
  imageAtomicAdd(sums, ivec3(p, 3), q);
  imageAtomicAdd(sums, ivec3(p, 4), own);
#endif
}
#else
void main() {
  uint id = texelFetch(ids, ivec2(gl_FragCoord.xy), 0).r;
  if (id == 0u) discard;  // the background, as cleared
  int kind = (id & 0x80000000u) != 0u ? kEllipsoid : (id & 0x40000000u) != 0u ? kBond : kSphere;
  int i = int((id & 0x3fffffffu) - 1u);
  vec3 origin, dir, hit, n, shape = vec3(0.0);
  mat3 world_axes = mat3(1.0);
  pixel_ray(origin, dir);
  vec3 center;
  float radius;
  uint color;
  int ambient_index = i;  // a half bond's factors are its atom's
#ifdef BONDS
  if (kind == kBond) {
    vec3 b;
    float bond_radius;
    bond_of(i, ambient_index, center, b, bond_radius, color);
    radius = bond_atoms[5 * ambient_index + 3];
    cylinder_hit(origin, dir, (view * vec4(center, 1.0)).xyz, (view * vec4(b, 1.0)).xyz,
                 bond_radius, true, true, hit, n);
  } else
#endif
#ifdef ELLIPSOIDS
  if (kind == kEllipsoid) {
    center = vec3(ellipsoid_spheres[5 * i], ellipsoid_spheres[5 * i + 1],
                  ellipsoid_spheres[5 * i + 2]);
    radius = ellipsoid_spheres[5 * i + 3];
    color = floatBitsToUint(ellipsoid_spheres[5 * i + 4]);
    shape = shapes[2 * i].xyz;
    world_axes = rotation(normalize(shapes[2 * i + 1]));
    mat3 stretch, to_unit;
    ellipsoid_frame(mat3(view), world_axes, shape, stretch, to_unit);
    ellipsoid_hit(origin, dir, (view * vec4(center, 1.0)).xyz, to_unit, true, hit, n);
  } else
#endif
  {
    center = vec3(spheres[5 * i], spheres[5 * i + 1], spheres[5 * i + 2]);
    radius = spheres[5 * i + 3];
    color = floatBitsToUint(spheres[5 * i + 4]);
    sphere_hit(origin, dir, (view * vec4(center, 1.0)).xyz, radius, true, hit, n);
  }
  float ambient = particle_ambient(ambient_index, kind, center, radius, hit, n, shape, world_axes);
  frag_color = vec4(shaded(unpackUnorm4x8(color).rgb, n, ambient), 1.0);
  frag_ambient = ambient;
}
#endif
