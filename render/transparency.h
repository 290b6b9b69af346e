// Transparent spheres (`opacity TYPE A`): order-independent, so that a picture does not depend on
// the particles' order or on how many ranks draw them. Weighted blended order-independent
// transparency (McGuire and Bavoil 2013, as OVITO's OpenGL renderer does it) in fixed point:
// each fragment in front of the finished opaque picture adds its weighted colour, its weight and
// the logarithm of its (1 - alpha) into integer sums per pixel. Integer sums are the same in any
// order, so a rank's sums can be added to another's (MPI_SUM) and the blend over the composited
// opaque picture is the same on 1, 2 or 3 ranks. The pixel becomes
//   mean colour x (1 - T) + opaque colour x T,   T = product of (1 - alpha),
// with the mean weighted towards the nearer fragments; where all transparent spheres of a pixel
// have one colour this is exact but for the lighting of each layer.
#pragma once

#include <cstdint>
#include <vector>

#include "frame.h"
#include "osao_export.h"

namespace osao {

// The fixed point, as shade.frag is told it (SphereRenderer's transparent program): a weight
// (alpha x 2^(-kWeightFalloff x normalized depth)) in units of 1 / kWeightUnit, a logarithm in
// units of 1 / kRevealUnit. A pixel holds about 4,000 full-weight layers before a colour sum
// could wrap; far layers weigh up to 2^6 less.
constexpr double kWeightUnit = 4096, kWeightFalloff = 6, kRevealUnit = 65536;

// The sums of one picture: kPlanes planes of width x height, rows bottom up (as GL reads them):
// colour x weight (red, green, blue), weight, and -log2(1 - alpha).
struct TransparentSums {
  static constexpr int kPlanes = 5;
  int width = 0, height = 0;
  std::vector<uint32_t> planes;
  size_t pixels() const { return size_t(width) * height; }
};

// The transparent fragments blended over `image` (rows top down, as FrameImage). Its depth and
// ambient channels stay the opaque picture's.
OSAO_EXPORT void blend_transparent(const TransparentSums& sums, FrameImage& image);

}  // namespace osao
