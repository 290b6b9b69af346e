// Box edges as camera-facing strips, shaded like cylinders of the given radius.
layout(location = 0) in vec4 vertex;  // view-space position xyz, across-coordinate w in [-1, 1]
layout(location = 1) in vec2 across;  // view-space unit direction across the strip

uniform mat4 projection;

out vec3 position_view;
out float s;
flat out vec2 side;

void main() {
  position_view = vertex.xyz;
  s = vertex.w;
  side = across;
  gl_Position = projection * vec4(vertex.xyz, 1.0);
}
