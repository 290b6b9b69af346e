// Visibility pass of the half bonds (sphere.frag's, with the cylinder's hit).
flat in vec3 a_view, b_view;
flat in float radius;
flat in uint id;

layout(location = 0) out uint frag_id;

void main() {
  vec3 origin, dir, hit, n;
  pixel_ray(origin, dir);
  if (!cylinder_hit(origin, dir, a_view, b_view, radius, false, true, hit, n)) discard;
  gl_FragDepth = depth_of(hit);
  frag_id = id;
}
