// One level of the density volume's mip pyramid from the level below: the mean of the children
// (2 per axis, 1 on an axis already down to one voxel), as build_mip_pyramid does on the CPU.
layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;
layout(r32f, binding = 0) uniform readonly image3D child;
layout(r32f, binding = 1) uniform writeonly image3D parent;

void main() {
  ivec3 v = ivec3(gl_GlobalInvocationID);
  ivec3 pd = imageSize(parent);
  if (any(greaterThanEqual(v, pd))) return;
  ivec3 k = imageSize(child) / pd;
  float sum = 0.0;
  for (int z = 0; z < k.z; ++z)
    for (int y = 0; y < k.y; ++y)
      for (int x = 0; x < k.x; ++x) sum += imageLoad(child, k * v + ivec3(x, y, z)).r;
  imageStore(parent, v, vec4(sum / float(k.x * k.y * k.z)));
}
