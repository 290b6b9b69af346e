// Transparent spheres (`opacity TYPE A`): order-independent, so that a picture does not depend on
// the particles' order or on how many ranks draw them. Weighted blended order-independent
// transparency (McGuire and Bavoil 2013) in fixed point, in two passes over the fragments in
// front of the finished opaque picture:
//   1. depths: each pixel's nearest and farthest see-through distance (integer min and max of
//      bits that order as the floats do) and the sum of its fragments' optical depths
//      a = -log2(1 - alpha);
//   2. sums: each fragment's weighted colour, its weight and its a, added into integer sums.
// Integer min, max and sums are the same in any order, so the ranks' depths are combined
// (MPI_MIN, MPI_MAX, MPI_SUM) before the second pass, their sums added onto rank 0 after it, and
// the picture is the same on 1, 2 or 3 ranks. The pixel becomes
//   mean colour x (1 - T) + opaque colour x T,   T = product of (1 - alpha) = 2^-(sum of a),
// the mean weighted by w = alpha x 2^-((A - a) x (d - front) / (back - front)): the light that a
// uniform medium holding the pixel's other see-through fragments (their optical depth A - a),
// spread evenly between its front and back, leaves at the fragment's distance d. The weights
// follow the pixel's own layers, not the frame's depth range: with every layer ~1.4x the next
// (as they once were), ten layers at A = 0.99 came out a near-even, muddy mean instead of the
// front sphere. The weights are the sorted blend's, alpha (1 - alpha)^k, for the nearest
// fragment, for two layers, and for any number of layers of one alpha evenly spaced (a crystal);
// where all see-through spheres of a pixel have one colour (a solvent) the picture is exact but
// for each layer's lighting, whatever the weights. Approximate: layers of different colours at
// different alphas or unevenly spaced (a gap between two clusters spreads the medium thinner).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "frame.h"
#include "osao_export.h"

namespace osao {

// The fixed point, as shade.frag is told it (SphereRenderer's transparent programs): a weight
// in units of 1 / kWeightUnit, an optical depth in units of 1 / kRevealUnit. A pixel holds about
// 4,000 full-weight fragments before a colour sum could wrap; only those near its front weigh
// that much.
constexpr double kWeightUnit = 4096, kRevealUnit = 65536;

// A fragment's optical depth -log2(1 - alpha) in the fixed point (alpha <= 254/255 here), as
// shade.frag rounds it.
inline uint32_t optical_depth(float alpha) {
  return uint32_t(-std::log2(1.0f - alpha) * float(kRevealUnit) + 0.5f);
}

// A float as a uint that orders as the floats do (the sign bit flipped, a negative one's other
// bits too): view distances may be negative (the view's origin need not be at the eye), and
// integer min and max of these are the floats' nearest and farthest, on GL and on the CPU alike.
inline uint32_t ordered_bits(float v) {
  uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b & 0x80000000u ? ~b : b | 0x80000000u;
}
inline float from_ordered_bits(uint32_t u) {
  const uint32_t b = u & 0x80000000u ? u & 0x7fffffffu : ~u;
  float v;
  std::memcpy(&v, &b, sizeof v);
  return v;
}

// The first pass's planes (kPlanes of width x height, rows bottom up as the sums'): the nearest
// and the farthest see-through distance of each pixel (ordered_bits; kNoFront and 0 where none)
// and the sum of its fragments' optical depths.
struct TransparentDepths {
  static constexpr int kPlanes = 3;
  static constexpr uint32_t kNoFront = 0xff800000;  // +infinity's ordered_bits
  int width = 0, height = 0;
  std::vector<uint32_t> planes;
  size_t pixels() const { return size_t(width) * height; }
  // width x height with no fragment yet.
  void clear(int w, int h) {
    width = w, height = h;
    planes.assign(kPlanes * pixels(), 0);
    std::fill_n(planes.begin(), pixels(), kNoFront);
  }
};

// The weight of a fragment at view distance `distance` with optical depth `own` in a pixel of
// depths `front`, `back` (floats) and `total` (its plane 2), in units of 1 / kWeightUnit: the
// formula above, as shade.frag computes it.
inline uint32_t fragment_weight(float alpha, uint32_t own, float distance, float front, float back,
                                uint32_t total) {
  const float x =
      back > front ? std::min(std::max((distance - front) / (back - front), 0.0f), 1.0f) : 0.0f;
  const float others = float(total > own ? total - own : 0) * float(1 / kRevealUnit);
  return uint32_t(alpha * std::exp2(-others * x) * float(kWeightUnit) + 0.5f);
}

// The sums of one picture: kPlanes planes of width x height, rows bottom up (as GL reads them):
// colour x weight (red, green, blue), weight, and optical depth.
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
