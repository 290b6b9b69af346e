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
