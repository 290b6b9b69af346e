// The box around each half bond (bond.glsl), its six faces as twelve triangles of which the
// rasterizer keeps those facing the eye: every pixel the cylinder covers, once, in either
// projection.
uniform mat4 view;
uniform mat4 projection;

flat out vec3 a_view, b_view;
flat out float radius;
flat out uint id;  // (index + 1) | 0x40000000: shade.frag tells half bonds by that bit

// The box's corners as bits (1: along the axis, 2: along u, 4: along v), each face counter-
// clockwise seen from outside.
const int corners[36] = int[](1, 3, 7, 1, 7, 5, 2, 0, 4, 2, 4, 6, 3, 2, 6, 3, 6, 7, 0, 1, 5, 0,
                              5, 4, 4, 5, 7, 4, 7, 6, 1, 0, 2, 1, 2, 3);

void main() {
  int i = gl_VertexID / 36;
  int atom;
  vec3 a, b;
  uint color;
  bond_of(i, atom, a, b, radius, color);
  id = (uint(i) + 1u) | 0x40000000u;
  a_view = (view * vec4(a, 1.0)).xyz;
  b_view = (view * vec4(b, 1.0)).xyz;
  vec3 axis = b_view - a_view;
  float len = length(axis);
  vec3 w = len > 0.0 ? axis / len : vec3(0.0, 0.0, 1.0);
  vec3 u = normalize(abs(w.y) < 0.99 ? cross(w, vec3(0, 1, 0)) : cross(w, vec3(1, 0, 0)));
  vec3 v = cross(w, u);  // (w, u, v) right-handed, as the faces' order assumes
  int c = corners[gl_VertexID % 36];
  // A hair larger than the cylinder, as the spheres' quads.
  float r = 1.01 * radius;
  vec3 p = a_view - r * w + float(c & 1) * (axis + 2.0 * r * w) + (float((c >> 1) & 1) * 2.0 - 1.0) * r * u +
           (float((c >> 2) & 1) * 2.0 - 1.0) * r * v;
  gl_Position = projection * vec4(p, 1.0);
}
