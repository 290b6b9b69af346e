// Box edges and axes as camera-facing strips shaded like cylinders, and their round ends as
// camera-facing squares shaded like spheres (dump image caps every cylinder with spheres).
layout(location = 0) in vec4 vertex;  // view-space position xyz, cap flag w (0 or 1)
layout(location = 1) in vec4 across;  // strip: unit direction across it; local (s, t) in [-1, 1]
layout(location = 2) in vec4 color_radius;  // the cylinder's colour and radius
layout(location = 3) in vec3 toward;  // strip: unit normal across the axis, towards the camera

uniform mat4 projection;

out vec3 position_view;
out vec2 local;
flat out vec2 side;
flat out vec4 cylinder;
flat out float cap;
flat out vec3 facing;

void main() {
  position_view = vertex.xyz;
  cap = vertex.w;
  side = across.xy;
  local = across.zw;
  cylinder = color_radius;
  facing = toward;
  gl_Position = projection * vec4(vertex.xyz, 1.0);
}
