// Ray-cast sphere impostor: the exact hit of the pixel's ray, its depth and its normal.
flat in vec3 center_view;
flat in float radius;
flat in uint color;

uniform mat4 projection;
uniform bool perspective;
uniform vec2 pixel_to_view_scale;   // view-space xy of a window position, in the centre plane
uniform vec2 pixel_to_view_offset;
uniform float center_plane;         // perspective: distance of that plane; ortho: unused

layout(location = 0) out vec4 frag_color;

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
  vec3 base = unpackUnorm4x8(color).rgb;
  frag_color = vec4(clamp(local_lighting(base, n), 0.0, 1.0), 1.0);
}
