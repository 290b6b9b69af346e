// Visibility pass of the ellipsoid impostors (sphere.frag's, with the ellipsoid's hit).
flat in vec3 center_view;
flat in mat3 to_unit;
flat in uint id;

layout(location = 0) out uint frag_id;

void main() {
  vec3 origin, dir, hit, n;
  pixel_ray(origin, dir);
  if (!ellipsoid_hit(origin, dir, center_view, to_unit, false, hit, n)) discard;
  gl_FragDepth = depth_of(hit);
  frag_id = id;
}
