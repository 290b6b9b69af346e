// What the sphere and ellipsoid impostors share: the pixel's ray, the ambient factor of the
// per-particle AO modes, and the shaded colour.
flat in uint color;
#if defined(AO_FRAGMENT_CONES) || defined(AO_VERTEX_CONES)
flat in vec3 center_world;
#endif
#if defined(AO_VERTEX) || defined(AO_VERTEX_CONES)
flat in vec3 ambient_plus;
flat in vec3 ambient_minus;
#endif

uniform mat4 projection;
uniform bool perspective;
uniform vec2 pixel_to_view_scale;   // view-space xy of a window position, in the centre plane
uniform vec2 pixel_to_view_offset;
uniform float center_plane;         // perspective: distance of that plane; ortho: unused
uniform mat4 view_to_world;
uniform int shade;                  // 0 lit, 1 colour, 2 ambient factor as grey

layout(location = 0) out vec4 frag_color;
layout(location = 1) out float frag_ambient;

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

#if defined(AO_VERTEX) || defined(AO_VERTEX_CONES)
// The six per-particle factors, weighted by the squared world normal on the side it points to.
float axis_ambient(vec3 world_n) {
  vec3 w = world_n * world_n;
  vec3 side = mix(ambient_minus, ambient_plus, step(0.0, world_n));
  // Blend the occlusion, not the factor, so no occlusion gives exactly 1; normalize because
  // |n|^2 is 1 only to float rounding.
  return 1.0 - clamp(dot(w, 1.0 - side) / (w.x + w.y + w.z), 0.0, 1.0);
}
#endif

// The fragment's colour and ambient factor; n is the view-space unit normal.
void write_shaded(vec3 n, float ambient) {
  vec3 base = unpackUnorm4x8(color).rgb;
  vec3 c = shade == 0 ? local_lighting(base, n) * ambient
         : shade == 1 ? base * ambient
                      : vec3(ambient);
  frag_color = vec4(clamp(c, 0.0, 1.0), 1.0);
  frag_ambient = ambient;
}
