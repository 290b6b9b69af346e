// The density volume on the GPU: each sphere adds its volume to the voxel of its centre, in
// fixed point (core GL has no float atomics), summed with integer atomics.
layout(local_size_x = 256) in;
layout(std430, binding = 0) readonly buffer Spheres { float spheres[]; };
layout(std430, binding = 1) buffer Sums { uint sums[]; };

uniform uint count;
uniform ivec3 cells;
uniform ivec3 border;
uniform ivec3 periodic;
uniform vec3 lo;
uniform vec3 inv_voxel;
uniform float sphere_to_density;  // 4/3 pi g / voxel volume
uniform float fixed_scale;        // fixed-point units per unit of density

int voxel_index(float u, int n, int wrap) {
  int i = int(floor(u));
  if (wrap != 0) return ((i % n) + n) % n;
  return clamp(i, 0, n - 1) + 1;
}

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= count) return;
  vec3 c = vec3(spheres[5 * i], spheres[5 * i + 1], spheres[5 * i + 2]);
  float r = spheres[5 * i + 3];
  vec3 u = (c - lo) * inv_voxel;
  ivec3 dims = cells + 2 * border;
  int x = voxel_index(u.x, cells.x, periodic.x);
  int y = voxel_index(u.y, cells.y, periodic.y);
  int z = voxel_index(u.z, cells.z, periodic.z);
  atomicAdd(sums[x + dims.x * (y + dims.y * z)], uint(r * r * r * sphere_to_density * fixed_scale + 0.5));
}
