// The ambient-occlusion parameters, written once for C++ and GLSL: the shaders read this block
// (it is ambient.glsl's prelude), and C++ reads it through ao_params.h, which defines
// OSAO_AO_BLOCK as a struct first, fills it (ao_params) and uploads it; the CPU's passes
// (cpu/cones.h, cpu/shading.h) read the same struct, so that the two sides cannot drift. Only
// the block is here, nothing a GLSL compiler would have to skip. std140 layout: each vec3 is
// followed by one scalar (ao_params.h checks the offsets). World units throughout; texture
// coordinates are world * density_scale + density_offset.
#ifndef OSAO_AO_BLOCK
#define OSAO_AO_BLOCK layout(std140, binding = 0) uniform AoParams
#endif

OSAO_AO_BLOCK {
  vec3 density_scale;
  float ao_strength;  // the paper's modes: the factor is 1 - strength x density
  vec3 density_offset;
  float ao_offset;          // the paper's modes: distance of the fetch from the surface or rim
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
  float cone_power;         // a factor is its cones' weighted mean visibility to this power
  int pad1_, pad2_;         // to std140's 16-byte multiple
};
