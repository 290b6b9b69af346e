// Fixed-point sums to the float density texture.
layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;
layout(std430, binding = 1) buffer Sums { uint sums[]; };
layout(r32f, binding = 0) uniform writeonly image3D volume;

uniform ivec3 dims;
uniform float fixed_scale;

void main() {
  ivec3 v = ivec3(gl_GlobalInvocationID);
  if (any(greaterThanEqual(v, dims))) return;
  uint s = sums[v.x + dims.x * (v.y + dims.y * v.z)];
  imageStore(volume, v, vec4(float(s) / fixed_scale));
}
