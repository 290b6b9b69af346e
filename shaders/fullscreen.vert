// One triangle over the whole picture (shade.frag's pass): corners (-1,-1), (3,-1), (-1,3), on
// the far plane, so that a "greater" depth test passes only where a particle was drawn.
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  gl_Position = vec4(2.0 * p - 1.0, 1.0, 1.0);
}
