// Ray-cast sphere impostor: the exact hit of the pixel's ray, its depth, normal and shading.
flat in vec3 center_view;
flat in float radius;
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

void main() {
  vec2 p = gl_FragCoord.xy * pixel_to_view_scale + pixel_to_view_offset;
  vec3 origin, dir;
  if (perspective) {
    origin = vec3(0.0);
    dir = normalize(vec3(p, -center_plane));
  } else {
    origin = vec3(p, 0.0);
    dir = vec3(0.0, 0.0, -1.0);
  }
  vec3 oc = origin - center_view;
  float b = dot(oc, dir);
  float h = b * b - (dot(oc, oc) - radius * radius);
  if (h < 0.0) discard;
  vec3 hit = origin + (-b - sqrt(h)) * dir;
  vec3 n = (hit - center_view) / radius;
  vec4 clip = projection * vec4(hit, 1.0);
  gl_FragDepth = 0.5 * (clip.z / clip.w) + 0.5;

  float ambient = 1.0;
#if defined(AO_FRAGMENT)
  // One fetch, a little outside the surface along the normal (lengths are the same in view and
  // world space, so the offset is taken in view space).
  ambient = ambient_of((view_to_texture * vec4(hit + n * ao_offset, 1.0)).xyz);
#elif defined(AO_FRAGMENT_CONES)
  vec3 world_n = mat3(view_to_world) * n;
  ambient = cone_ambient(center_world, radius, normalize(world_n));
#elif defined(AO_VERTEX) || defined(AO_VERTEX_CONES)
  // The six per-sphere fetches, weighted by the squared normal on the side it points to.
  vec3 world_n = mat3(view_to_world) * n;
  vec3 w = world_n * world_n;
  vec3 side = mix(ambient_minus, ambient_plus, step(0.0, world_n));
  // Blend the occlusion, not the factor, so no occlusion gives exactly 1; normalize because
  // |n|^2 is 1 only to float rounding.
  ambient = 1.0 - clamp(dot(w, 1.0 - side) / (w.x + w.y + w.z), 0.0, 1.0);
#ifdef AO_VERTEX_CONES
  if (cone_near > 0.0)
    ambient *= near_visibility(center_world, radius, normalize(world_n));
#endif
#endif
  vec3 base = unpackUnorm4x8(color).rgb;
  vec3 c = shade == 0 ? local_lighting(base, n) * ambient
         : shade == 1 ? base * ambient
                      : vec3(ambient);
  frag_color = vec4(clamp(c, 0.0, 1.0), 1.0);
  frag_ambient = ambient;
}
