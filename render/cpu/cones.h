// vertex_cones' per-sphere pass (ambient.glsl's axis_ambient) on the CPU, for software
// rasterizers: llvmpipe's generic 3D sampler costs ~20 ns of a core per trilinear read, which
// made this pass the largest of a frame; here the reads of many spheres go through vector lanes
// from the CPU's own copy of the volume. The same cones, samples, levels and own-splat removal
// as the shader, so the same factors but for float rounding (tests/test_cones.cpp compares them).
#pragma once

#include <cstddef>
#include <cstdint>

#include "ao_params.h"
#include "density_volume.h"
#include "frame.h"

namespace osao {

// The 18-cone case of axis_ambient (four cones tilted 45 degrees: the twelve edge directions
// serve all six axes), for spheres s[0..n): two words per sphere, +x +y +z then -x -y -z as
// packUnorm4x8 packs them. OpenMP over blocks of spheres.
void cone_ambient(const DensityVolume& volume, const AoParams& p, const Sphere* s, size_t n,
                  uint32_t* out);

// Points on spheres' surfaces, as arrays: the spheres' centres and radii and the outward unit
// normals there (world).
struct SurfacePoints {
  const float* center[3];
  const float* radius;
  const float* normal[3];
};

// ambient.glsl's near_visibility, vertex_cones' per-pixel near sample, for n points: the
// visibility through the others' density (the sphere's own splat taken out) at p.cone_near
// beyond the surface, into out[0..n).
void near_visibility(const DensityVolume& volume, const AoParams& p, const SurfacePoints& at,
                     size_t n, float* out);

}  // namespace osao
