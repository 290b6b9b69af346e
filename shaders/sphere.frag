// Visibility pass of the sphere impostors: the exact hit of the pixel's ray and its depth; the
// nearest sphere's id stays in the pixel, and shade.frag shades it once.
flat in vec3 center_view;
flat in float radius;
flat in uint id;

layout(location = 0) out uint frag_id;

void main() {
  vec3 origin, dir, hit, n;
  pixel_ray(origin, dir);
  if (!sphere_hit(origin, dir, center_view, radius, false, hit, n)) discard;
  gl_FragDepth = depth_of(hit);
  frag_id = id;
}
