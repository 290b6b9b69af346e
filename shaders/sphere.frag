// Ray-cast sphere impostor: the exact hit of the pixel's ray, its depth, normal and shading.
flat in vec3 center_view;
flat in float radius;

void main() {
  vec3 origin, dir;
  pixel_ray(origin, dir);
  vec3 oc = origin - center_view;
  float b = dot(oc, dir);
  float h = b * b - (dot(oc, oc) - radius * radius);
  if (h < 0.0) discard;
  vec3 hit = origin + (-b - sqrt(h)) * dir;
  vec3 n = (hit - center_view) / radius;
  gl_FragDepth = depth_of(hit);

  float ambient = 1.0;
#if defined(AO_FRAGMENT)
  // One fetch, a little outside the surface along the normal (lengths are the same in view and
  // world space, so the offset is taken in view space).
  ambient = ambient_of((view_to_texture * vec4(hit + n * ao_offset, 1.0)).xyz);
#elif defined(AO_FRAGMENT_CONES)
  vec3 world_n = mat3(view_to_world) * n;
  ambient = cone_ambient(center_world, radius, normalize(world_n));
#elif defined(AO_VERTEX) || defined(AO_VERTEX_CONES)
  vec3 world_n = mat3(view_to_world) * n;
  ambient = axis_ambient(world_n);
#ifdef AO_VERTEX_CONES
  if (cone_near > 0.0)
    ambient *= near_visibility(center_world, radius, normalize(world_n));
#endif
#endif
  write_shaded(n, ambient);
}
