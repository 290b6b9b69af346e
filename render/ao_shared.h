// The ambient-occlusion parameters, written once for C++ and GLSL: the renderer fills AoParams
// (ao_params) and uploads it as the uniform block the shaders read (ambient.glsl, which has it
// as its prelude), and the CPU's passes (cpu/cones.h, cpu/shading.h) read the same struct, so
// that the two sides cannot drift. std140 layout: each vec3 is followed by one scalar, and the
// C++ side checks the offsets.
#ifndef OSAO_AO_SHARED_H
#define OSAO_AO_SHARED_H

#ifdef __cplusplus
#include <cstddef>

#include <glm/glm.hpp>

namespace osao {
using glm::ivec3;
using glm::vec3;
#define OSAO_AO_BLOCK struct AoParams
#else
#define OSAO_AO_BLOCK layout(std140, binding = 0) uniform AoParams
#endif

// World units throughout; texture coordinates are world * density_scale + density_offset.
OSAO_AO_BLOCK {
  vec3 density_scale;
  float ao_strength;  // the paper's modes: the factor is 1 - strength x density
  vec3 density_offset;
  float ao_offset;          // the paper's modes: distance of the fetch from the surface or the rim
  ivec3 density_periodic;   // 1 on axes where the volume repeats
  int cone_levels;          // mip levels a cone steps through (at most the volume's)
  float cone_start;         // first sample's distance from the surface
  float cone_spread;        // level 0 is read from this distance on, level l from 2^l of it
  float cone_near;          // vertex_cones' per-pixel near sample; 0: none
  float cone_attenuation;   // per unit of density times path length: strength x 3 / (4 r)
  float sphere_to_density;  // a sphere's splatted density is r^3 times this
  float cone_tilt;          // the tilted cones' angle from the normal, radians
  float cone_tilt_weight;   // each tilted cone's weight against the normal's
  int cone_count;           // tilted cones around the normal
  int splat_trilinear;      // 1: the volume was splatted trilinearly (own-splat removal)
  int pad0_, pad1_, pad2_;  // to std140's 16-byte multiple
};

#ifdef __cplusplus
struct RenderStyle;
struct VolumeGrid;
// The parameters of `style`'s AO over a volume of `grid` (ao_params.cpp).
AoParams ao_params(const RenderStyle& style, const VolumeGrid& grid);

static_assert(offsetof(AoParams, density_offset) == 16 &&
                  offsetof(AoParams, density_periodic) == 32 &&
                  offsetof(AoParams, cone_start) == 48 &&
                  offsetof(AoParams, sphere_to_density) == 64 &&
                  offsetof(AoParams, splat_trilinear) == 80 && sizeof(AoParams) == 96,
              "AoParams must keep GLSL's std140 layout");
}  // namespace osao
#endif
#endif
