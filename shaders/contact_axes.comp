// The contact term at the six points where the world axes leave each sphere (contact.glsl's
// grid), for the share of it that vertex_cones' cones took: what the CPU computes for the
// spheres it culled.
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer Spheres { float spheres[]; };

uniform uint count;
uniform uint first;  // dispatches come in rows: the first sphere of this one

void main() {
  uint i = first + gl_GlobalInvocationID.x;
  if (i >= count) return;
  vec3 center = vec3(spheres[5 * i], spheres[5 * i + 1], spheres[5 * i + 2]);
  float radius = spheres[5 * i + 3];
  for (int a = 0; a < 6; ++a) {
    vec3 n = vec3(0.0);
    n[a % 3] = a < 3 ? 1.0 : -1.0;
    contact_axes[6 * i + uint(a)] = contact_visibility(int(i), center, radius, n);
  }
}
