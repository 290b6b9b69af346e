// Transparent spheres (`opacity TYPE A`): order-independent, so that a picture does not depend on
// the particles' order or on how many ranks draw them. Weighted blended order-independent
// transparency (McGuire and Bavoil 2013) in fixed point, in three passes over the fragments in
// front of the finished opaque picture:
//   1. span: each pixel's nearest and farthest see-through distance (integer min and max of
//      bits that order as the floats do);
//   2. layers: each fragment's optical depth a = -log2(1 - alpha) added into one of kLayerBins
//      bins of its pixel's span, by its distance;
//   3. sums: each fragment's weighted colour, its weight and its a, added into integer sums.
// Integer min, max and sums are the same in any order, so the ranks' planes are combined after
// each of the first two passes (MPI_MIN, MPI_MAX; MPI_SUM), their sums added onto rank 0 after
// the third, and the picture is the same on 1, 2 or 3 ranks. The pixel becomes
//   mean colour x (1 - T) + opaque colour x T,   T = product of (1 - alpha) = 2^-(sum of a),
// the mean weighted by w = alpha x 2^-(the others' optical depth in front of the fragment), that
// depth read off the bins: all of the bins in front of the fragment's and, of its own bin, the
// others' share as far into the bin as it lies (as if spread evenly across it). The weights follow
// the pixel's own layers, not the frame's depth range: with every layer ~1.4x the next (as they
// once were), ten layers at A = 0.99 came out a near-even, muddy mean instead of the front
// sphere. They are the sorted blend's, alpha (1 - alpha)^k, for the nearest fragment, wherever
// the layers of a pixel fall in bins of their own (up to about kLayerBins layers, any alphas,
// gaps or not), and for evenly spaced layers of one alpha (a crystal); where all see-through
// spheres of a pixel have one colour (a solvent) the picture is exact but for each layer's
// lighting, whatever the weights. Approximate: more layers than bins of different colours at
// different alphas, unevenly spaced within a bin.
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
constexpr int kLayerBins = 8;  // a pixel's span in bins of its layers' optical depth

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

// The first two passes (TransparentDepths): the span's, then the layers'.
enum class DepthsPass { span, layers };

// The planes of the first two passes (kPlanes of width x height, rows bottom up as the sums'):
// the nearest and the farthest see-through distance of each pixel (ordered_bits; kNoFront and 0
// where none), then the optical depth of its fragments in each of kLayerBins bins, front first.
struct TransparentDepths {
  static constexpr int kPlanes = 2 + kLayerBins;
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

// A fragment's place in its pixel's span [front, back], in bins: 0 at the front, kLayerBins at
// the back; and the bin it counts in (the last one takes the back).
inline float span_bins(float distance, float front, float back) {
  return back > front
             ? std::min(std::max((distance - front) / (back - front), 0.0f), 1.0f) * kLayerBins
             : 0.0f;
}
inline int bin_at(float bins) {
  return std::min(int(bins), kLayerBins - 1);
}

// The weight of a fragment at `bins` (span_bins) with optical depth `own`, in a pixel whose bins
// are bin[0], bin[stride], ... (TransparentDepths' planes from 2), in units of 1 / kWeightUnit:
// the formula above, as shade.frag computes it. Continuous across a bin's edge (a fragment there
// finds all of the bin in front of it either way), so float rounding that puts a fragment in the
// next bin moves its weight a little, not by a bin.
inline uint32_t fragment_weight(float alpha, uint32_t own, float bins, const uint32_t* bin,
                                size_t stride) {
  const int b = bin_at(bins);
  uint32_t before = 0;
  for (int j = 0; j < b; ++j) before += bin[j * stride];
  const uint32_t mine = bin[b * stride], others = mine > own ? mine - own : 0;
  const float depth = (float(before) + float(others) * (bins - float(b))) * float(1 / kRevealUnit);
  return uint32_t(alpha * std::exp2(-depth) * float(kWeightUnit) + 0.5f);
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
