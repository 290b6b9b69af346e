// What both passes of the impostors share (docs/design.md, "Deferred shading"): the pixel's
// ray, the depth of a view-space point, and the exact hit of a ray with a sphere or an
// ellipsoid. The visibility pass and the shading pass call the same functions on the same
// inputs, so they agree on every hit.
uniform mat4 projection;
uniform bool perspective;
uniform vec2 pixel_to_view_scale;   // view-space xy of a window position, in the centre plane
uniform vec2 pixel_to_view_offset;
uniform float center_plane;         // perspective: distance of that plane; ortho: unused

// The view-space ray through this pixel's centre.
void pixel_ray(out vec3 origin, out vec3 dir) {
  vec2 p = gl_FragCoord.xy * pixel_to_view_scale + pixel_to_view_offset;
  if (perspective) {
    origin = vec3(0.0);
    dir = normalize(vec3(p, -center_plane));
  } else {
    origin = vec3(p, 0.0);
    dir = vec3(0.0, 0.0, -1.0);
  }
}

// The depth of a view-space point.
float depth_of(vec3 view_point) {
  vec4 clip = projection * vec4(view_point, 1.0);
  return 0.5 * (clip.z / clip.w) + 0.5;
}

// The ray's first hit with a sphere (view space) and the outward unit normal there; false if it
// misses. The shading pass clamps the discriminant: it shades only pixels the visibility pass
// found hit, and must not lose a rim pixel to rounding.
bool sphere_hit(vec3 origin, vec3 dir, vec3 center_view, float radius, bool clamp_rim,
                out vec3 hit, out vec3 n) {
  vec3 oc = origin - center_view;
  float b = dot(oc, dir);
  float h = b * b - (dot(oc, oc) - radius * radius);
  if (clamp_rim) h = max(h, 0.0);
  hit = origin + (-b - sqrt(max(h, 0.0))) * dir;
  n = (hit - center_view) / radius;
  return h >= 0.0;
}

// The same for an ellipsoid: the ray in the unit sphere's coordinates (to_unit: view-space
// offset from the centre to them), the normal the quadric's gradient.
bool ellipsoid_hit(vec3 origin, vec3 dir, vec3 center_view, mat3 to_unit, bool clamp_rim,
                   out vec3 hit, out vec3 n) {
  vec3 o = to_unit * (origin - center_view), d = to_unit * dir;
  float a = dot(d, d), b = dot(o, d);
  float h = b * b - a * (dot(o, o) - 1.0);
  if (clamp_rim) h = max(h, 0.0);
  float t = (-b - sqrt(max(h, 0.0))) / a;
  hit = origin + t * dir;
  n = normalize(transpose(to_unit) * (o + t * d));
  return h >= 0.0;
}

// The same for a half bond: a cylinder of `radius` from `a` to `b` (view space). round: with
// round caps, as `dump image` draws bonds: where a half ends in free space (a bond across a
// periodic face) a flat cap showed as a disc of one flat colour, often the highlight's white.
// The side first (within the segment it is the capsule's first hit), else the sphere at the
// end on the ray's side of it; where two halves meet each cap lies inside the other's
// cylinder, hidden where it is opaque. See-through halves keep flat caps: each round cap showed
// through the other half as a bead at the joint. clamp_rim: the shading pass takes the nearest
// point of the surface for a ray that rounding moved just off it.
bool cylinder_hit(vec3 origin, vec3 dir, vec3 a, vec3 b, float radius, bool clamp_rim, bool round,
                  out vec3 hit, out vec3 n) {
  vec3 axis = b - a, oa = origin - a;
  float len2 = dot(axis, axis), ad = dot(axis, dir), ao = dot(axis, oa);
  if (len2 <= 0.0) return false;
  // |(oa + t dir) x axis|^2 = radius^2 |axis|^2, a quadratic k2 t^2 + 2 k1 t + k0 in t.
  float k2 = len2 - ad * ad;
  float k1 = len2 * dot(oa, dir) - ao * ad;
  float k0 = len2 * dot(oa, oa) - ao * ao - radius * radius * len2;
  float h = k1 * k1 - k2 * k0;
  if (clamp_rim) h = max(h, 0.0);
  if (h < 0.0) return false;
  float t = k2 > 0.0 ? (-k1 - sqrt(h)) / k2 : -1e30;
  float y = ao + t * ad;  // the side hit's position along the axis, times |axis|
  if (k2 > 0.0 && y >= 0.0 && y <= len2) {
    hit = origin + t * dir;
    n = (oa + t * dir - axis * (y / len2)) / radius;
    return true;
  }
  if (round) return sphere_hit(origin, dir, y < 0.0 ? a : b, radius, clamp_rim, hit, n);
  // The flat cap the ray meets first: at a when the side hit lies before it, else at b.
  float end = y < 0.0 ? 0.0 : len2;
  if (abs(ad) < 1e-20) return false;
  t = (end - ao) / ad;
  hit = origin + t * dir;
  vec3 q = hit - (end == 0.0 ? a : b);
  n = axis * (inversesqrt(len2) * (end == 0.0 ? -1.0 : 1.0));
  return clamp_rim || dot(q, q) <= radius * radius;
}
