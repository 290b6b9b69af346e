// Orthographic: a quad around each half bond's silhouette (bond.glsl), the projected axis grown
// by the radius on every side. Perspective: the box around it, its six faces as twelve
// triangles of which the rasterizer keeps those facing the eye. Either way every pixel the
// cylinder covers, once.
uniform mat4 view;
uniform mat4 projection;
uniform bool perspective;

flat out vec3 a_view, b_view;
flat out float radius;
flat out uint id;  // (index + 1) | 0x40000000: shade.frag tells half bonds by that bit

// The box's corners as bits (1: along the axis, 2: along u, 4: along v), each face counter-
// clockwise seen from outside.
const int corners[36] = int[](1, 3, 7, 1, 7, 5, 2, 0, 4, 2, 4, 6, 3, 2, 6, 3, 6, 7, 0, 1, 5, 0,
                              5, 4, 4, 5, 7, 4, 7, 6, 1, 0, 2, 1, 2, 3);

const vec2 quad[6] = vec2[](vec2(0, -1), vec2(1, -1), vec2(1, 1), vec2(0, -1), vec2(1, 1),
                            vec2(0, 1));

void main() {
  int per_bond = perspective ? 36 : 6;
  int i = gl_VertexID / per_bond;
  int atom;
  vec3 a, b;
  uint color;
  bond_of(i, atom, a, b, radius, color);
  id = (uint(i) + 1u) | 0x40000000u;
  a_view = (view * vec4(a, 1.0)).xyz;
  b_view = (view * vec4(b, 1.0)).xyz;
  vec3 axis = b_view - a_view;
  // A hair larger than the cylinder, as the spheres' quads.
  float r = 1.01 * radius;
  if (!perspective) {
    vec2 along = axis.xy;
    float l2 = length(along);
    vec2 u2 = l2 > 1e-6 * radius ? along / l2 : vec2(1, 0), v2 = vec2(-u2.y, u2.x);
    vec2 q = quad[gl_VertexID % 6];
    vec2 p2 = a_view.xy - r * u2 + q.x * (along + 2.0 * r * u2) + q.y * r * v2;
    gl_Position = projection * vec4(p2, 0.5 * (a_view.z + b_view.z), 1.0);
    return;
  }
  float len = length(axis);
  vec3 w = len > 0.0 ? axis / len : vec3(0.0, 0.0, 1.0);
  vec3 u = normalize(abs(w.y) < 0.99 ? cross(w, vec3(0, 1, 0)) : cross(w, vec3(1, 0, 0)));
  vec3 v = cross(w, u);  // (w, u, v) right-handed, as the faces' order assumes
  int c = corners[gl_VertexID % 36];
  vec3 p = a_view - r * w + float(c & 1) * (axis + 2.0 * r * w) + (float((c >> 1) & 1) * 2.0 - 1.0) * r * u +
           (float((c >> 2) & 1) * 2.0 - 1.0) * r * v;
  gl_Position = projection * vec4(p, 1.0);
}
