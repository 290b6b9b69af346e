// The density volume on the GPU: each sphere adds its volume to the voxel of its centre, or
// shares it among the 8 voxels around it (trilinear), in fixed point: core GL has no float
// atomics, so sums are integer atomics. Mirrors Splatter in render/splat_kernel.h.
layout(local_size_x = 256) in;
layout(std430, binding = 0) readonly buffer Spheres { float spheres[]; };
layout(std430, binding = 1) buffer Sums { uint sums[]; };

uniform uint count;
uniform ivec3 cells;
uniform ivec3 border;
uniform ivec3 dims;  // of the texture: cells + 2 border + the pyramid's padding
uniform ivec3 periodic;
uniform vec3 lo;
uniform vec3 inv_voxel;
uniform float sphere_to_density;  // 4/3 pi g / voxel volume
uniform float fixed_scale;        // fixed-point units per unit of density
uniform bool trilinear;

// Wraps i into 0..n-1; GLSL leaves % undefined for negative operands.
int wrap_index(int i, int n) { return i < 0 ? n - 1 - (-i - 1) % n : i % n; }

// Coordinates are clamped (or wrapped) before conversion: int() of a huge float is undefined.
float prepare(float u, int n, int wrap) {
  if (wrap != 0 && !(u >= -1.0 && u < float(n + 1))) u -= float(n) * floor(u / float(n));
  return clamp(u, -1e9, 1e9);
}

int voxel_index(float u, int n, int wrap) {
  int i = int(floor(u));
  if (wrap != 0) return wrap_index(i, n);
  return clamp(i, 0, n - 1) + 1;
}

void add(ivec3 v, float mass) {
  atomicAdd(sums[v.x + dims.x * (v.y + dims.y * v.z)], uint(mass * fixed_scale + 0.5));
}

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= count) return;
  vec3 c = vec3(spheres[5 * i], spheres[5 * i + 1], spheres[5 * i + 2]);
  float r = spheres[5 * i + 3];
  // A see-through sphere (`opacity`) counts as much as it hides, as Splatter::prepare.
  float mass = r * r * r * sphere_to_density * unpackUnorm4x8(floatBitsToUint(spheres[5 * i + 4])).a;
  vec3 u = (c - lo) * inv_voxel;
  for (int a = 0; a < 3; ++a) u[a] = prepare(u[a], cells[a], periodic[a]);
  if (!trilinear) {
    add(ivec3(voxel_index(u.x, cells.x, periodic.x), voxel_index(u.y, cells.y, periodic.y),
              voxel_index(u.z, cells.z, periodic.z)),
        mass);
    return;
  }
  u -= 0.5;
  vec3 f = floor(u);
  vec3 w = u - f;
  ivec3 k = ivec3(f), v0, v1;
  for (int a = 0; a < 3; ++a) {
    int n = cells[a];
    if (periodic[a] != 0) {
      v0[a] = wrap_index(k[a], n);
      v1[a] = v0[a] + 1 == n ? 0 : v0[a] + 1;
    } else {
      v0[a] = clamp(k[a], -1, n) + 1;
      v1[a] = clamp(k[a] + 1, -1, n) + 1;
    }
  }
  for (int corner = 0; corner < 8; ++corner) {
    bvec3 high = bvec3((corner & 1) != 0, (corner & 2) != 0, (corner & 4) != 0);
    vec3 weight = mix(1.0 - w, w, vec3(high));
    add(mix(v0, v1, high), mass * weight.x * weight.y * weight.z);
  }
}
