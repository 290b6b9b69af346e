// Ray-cast ellipsoid impostor: the pixel's ray in the unit sphere's coordinates, its exact hit,
// depth and normal (the gradient of the quadric), shaded as the spheres are.
flat in vec3 center_view;
flat in mat3 to_unit;
flat in float radius;  // of the volume-equivalent sphere: the AO modes' own splat

void main() {
  vec3 origin, dir;
  pixel_ray(origin, dir);
  vec3 o = to_unit * (origin - center_view), d = to_unit * dir;
  float a = dot(d, d), b = dot(o, d);
  float h = b * b - a * (dot(o, o) - 1.0);
  if (h < 0.0) discard;
  float t = (-b - sqrt(h)) / a;
  vec3 hit = origin + t * dir;
  vec3 n = normalize(transpose(to_unit) * (o + t * d));
  gl_FragDepth = depth_of(hit);

  float ambient = 1.0;
#if defined(AO_FRAGMENT)
  ambient = ambient_of((view_to_texture * vec4(hit + n * ao_offset, 1.0)).xyz);
#elif defined(AO_FRAGMENT_CONES)
  // The cones of the volume-equivalent sphere, in the direction of the surface's normal.
  ambient = cone_ambient(center_world, radius, normalize(mat3(view_to_world) * n));
#elif defined(AO_VERTEX) || defined(AO_VERTEX_CONES)
  vec3 world_n = normalize(mat3(view_to_world) * n);
  ambient = axis_ambient(world_n);
#ifdef AO_VERTEX_CONES
  // The near sample from the hit itself: the surface is not at radius from the centre.
  if (cone_near > 0.0) {
    vec3 own;
    float mass;
    own_splat(center_world, radius, own, mass);
    vec3 tc = (view_to_texture * vec4(hit + n * cone_near, 1.0)).xyz;
    ambient *= exp(-cone_attenuation * max(others_density(tc, own, mass), 0.0) * cone_near);
  }
#endif
#endif
  write_shaded(n, ambient);
}
