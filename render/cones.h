// vertex_cones' per-sphere pass (ambient.glsl's axis_ambient) on the CPU, for software
// rasterizers: llvmpipe's generic 3D sampler costs ~20 ns of a core per trilinear read, which
// made this pass the largest of a frame; here the reads of many spheres go through vector lanes
// from the CPU's own copy of the volume. The same cones, samples, levels and own-splat removal
// as the shader, so the same factors but for float rounding (tests/test_cones.cpp compares them).
#pragma once

#include <cstddef>
#include <cstdint>

#include "density_volume.h"
#include "frame.h"

namespace osao {

// The cone uniforms of ambient.glsl, in world units (SphereRenderer sets both from these).
struct ConeParams {
  int levels = 1;               // mip levels a cone steps through (at most the volume's)
  float start = 1, spread = 1;  // first sample's distance; level l is read from 2^l spread on
  float attenuation = 1;        // per unit of density times path length
  float sphere_to_density = 1;  // a sphere's splatted density is r^3 times this
  float tilt_weight = 1;        // each tilted cone's weight against the normal's
  float scale[3] = {1, 1, 1};   // world to texture coordinate: p * scale + offset
  float offset[3] = {0, 0, 0};
};

// The 18-cone case of axis_ambient (four cones tilted 45 degrees: the twelve edge directions
// serve all six axes), for spheres s[0..n): two words per sphere, +x +y +z then -x -y -z as
// packUnorm4x8 packs them. OpenMP over blocks of spheres.
void cone_ambient(const DensityVolume& volume, const ConeParams& p, const Sphere* s, size_t n,
                  uint32_t* out);

// Points on spheres' surfaces, as arrays: the spheres' centres and radii and the outward unit
// normals there (world).
struct SurfacePoints {
  const float* center[3];
  const float* radius;
  const float* normal[3];
};

// ambient.glsl's near_visibility, vertex_cones' per-pixel near sample, for n points: the
// visibility through the others' density (the sphere's own splat taken out) at `cone_near`
// (world units) beyond the surface, into out[0..n).
void near_visibility(const DensityVolume& volume, const ConeParams& p, float cone_near,
                     const SurfacePoints& at, size_t n, float* out);

}  // namespace osao
