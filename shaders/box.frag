in vec3 position_view;
in float s;
flat in vec2 side;

uniform mat4 projection;
uniform float box_radius;
uniform vec3 box_color;

layout(location = 0) out vec4 frag_color;

void main() {
  // The strip lies in the cylinder's axis plane; the surface bulges towards the camera.
  float facing = sqrt(max(1.0 - s * s, 0.0));
  vec3 n = vec3(s * side, facing);
  vec4 clip = projection * vec4(position_view + vec3(0.0, 0.0, box_radius * facing), 1.0);
  gl_FragDepth = 0.5 * (clip.z / clip.w) + 0.5;
  frag_color = vec4(clamp(local_lighting(box_color, n), 0.0, 1.0), 1.0);
}
