in vec3 position_view;
in vec2 local;
flat in vec2 side;
flat in vec4 cylinder;  // colour, radius
flat in float cap;
flat in vec3 facing;  // the normal at the strip's middle (across the axis, towards the camera)

uniform mat4 projection;

layout(location = 0) out vec4 frag_color;

void main() {
  vec3 n;
  if (cap > 0.5) {
    // A sphere of the cylinder's radius at the end: the disc of its silhouette.
    float r2 = dot(local, local);
    if (r2 > 1.0) discard;
    n = vec3(local, sqrt(1.0 - r2));
  } else {
    // Across the strip the normal turns from -side through `facing` to +side: both are normal
    // to the cylinder's axis, also when the axis leans towards the camera.
    n = local.x * vec3(side, 0.0) + sqrt(max(1.0 - local.x * local.x, 0.0)) * facing;
  }
  vec4 clip = projection * vec4(position_view + vec3(0.0, 0.0, cylinder.w * n.z), 1.0);
  gl_FragDepth = 0.5 * (clip.z / clip.w) + 0.5;
  frag_color = vec4(clamp(local_lighting(cylinder.rgb, n), 0.0, 1.0), 1.0);
}
