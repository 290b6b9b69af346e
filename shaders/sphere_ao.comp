// Per-sphere multi-scale occlusion (`ao vertex_cones`): the ambient factor of each sphere for
// normals along the six world axes, which the fragment shader blends by the squared normal.
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer Spheres { float spheres[]; };
layout(std430, binding = 2) writeonly buffer SphereAmbient { uint sphere_ambient[]; };

uniform uint count;
uniform uint first;  // dispatches come in rows: the first sphere of this one

void main() {
  uint i = first + gl_GlobalInvocationID.x;
  if (i >= count) return;
  vec3 center = vec3(spheres[5 * i], spheres[5 * i + 1], spheres[5 * i + 2]);
  float radius = spheres[5 * i + 3];
  own_opacity = unpackUnorm4x8(floatBitsToUint(spheres[5 * i + 4])).a;
  vec3 plus, minus;
  axis_ambient(center, radius, plus, minus);
  sphere_ambient[2 * i] = packUnorm4x8(vec4(plus, 0.0));
  sphere_ambient[2 * i + 1] = packUnorm4x8(vec4(minus, 0.0));
}
