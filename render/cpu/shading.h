// The shading pass (shade.frag) on the CPU, for software rasterizers: where the culler has found
// each pixel's sphere (OcclusionCuller::ids), shading those pixels here costs less than giving
// them to llvmpipe, which would clear and upload its targets, run the shader over the window
// rectangle and have the picture read back (bench/RESULTS.md). The same hit, normal, ambient
// factor and lights as the shader, but for float rounding (tests/test_render.cpp compares them).
// Orthographic views of spheres with `ao off` or vertex_cones; SphereRenderer keeps the GPU's
// pass for the rest.
#pragma once

#include <cstdint>

#include "camera.h"
#include "cpu/cones.h"
#include "cpu/contact.h"
#include "density_volume.h"
#include "frame.h"
#include "lights.h"
#include "style.h"
#include "transparency.h"

namespace osao {

// What one frame's pixels are shaded from.
struct ShadingInput {
  const Sphere* spheres = nullptr;  // those the ids index
  const uint32_t* ids = nullptr;    // per pixel, rows bottom up: 1 + sphere index, 0 none
  const float* front = nullptr;     // per pixel with an id: the culler's front (OcclusionCuller)
  int x = 0, y = 0, width = 0, height = 0;  // the rectangle to shade; the rest is background
  // vertex_cones: two words of axis factors per sphere (cone_ambient), and the volume and cones
  // of the per-pixel near sample (none where cone_near is 0). Null: no ambient occlusion.
  const uint32_t* sphere_ambient = nullptr;
  const DensityVolume* volume = nullptr;
  AoParams ao{};  // ao.cone_near 0: no near sample
  // vertex_cones' contact term (cpu/contact.h): each sphere's neighbours, in place of the near
  // sample; null: none.
  const ContactLists* contacts = nullptr;
  float contact_strength = 1;
};

// The picture, as the GPU's pass would have left it and SphereRenderer reads it back: colour,
// and where the style asks, the depth and ambient factor.
void shade_on_cpu(const ShadingInput& in, const Camera& camera, const RenderStyle& style,
                  const Lights& lights, FrameImage& out);

// The transparent pass (transparency.h) on the CPU, for software rasterizers: each
// see-through sphere's pixels in front of the opaque picture, shaded as shade_on_cpu shades a
// pixel but for the near sample (orthographic views, `ao off` or vertex_cones), added into `sums`
// (its planes sized to the camera, rows bottom up) with the fixed point of shade.frag's TRANSPARENT
// program: the same sums but for float rounding. Threads take bands of rows, so no sum is shared.
struct TransparentInput {
  const Sphere* spheres = nullptr;
  size_t count = 0;
  // vertex_cones: two words per sphere; null: no AO. As ShadingInput's: the contact term where
  // `contacts` (of these spheres) are given, else the near sample from `volume`.
  const uint32_t* sphere_ambient = nullptr;
  const DensityVolume* volume = nullptr;
  AoParams ao{};
  const ContactLists* contacts = nullptr;
  float contact_strength = 1;
  const float* opaque_depth = nullptr;  // FrameImage::depth of the opaque picture, rows top down
  // The sums pass's: the depths' planes (TransparentDepths), combined over the ranks.
  const uint32_t* depths = nullptr;
};
// The first two passes of the same fragments: each taken into `depths` (its planes sized to the
// camera), into the span or into the bins of the span there, as the SPAN and LAYERS programs
// take them.
void transparent_depths_on_cpu(const TransparentInput& in, const Camera& camera, DepthsPass pass,
                               TransparentDepths& depths);
void transparent_on_cpu(const TransparentInput& in, const Camera& camera, const RenderStyle& style,
                        const Lights& lights, TransparentSums& sums);

}  // namespace osao
