// Brute-force ambient occlusion by ray casting on the CPU: the ground truth that the renderer's
// object-space ambient occlusion is measured against.
#pragma once

#include <cstdint>
#include <vector>

#include "camera.h"
#include "frame.h"

namespace osao {

struct ReferenceAO {
  // Per pixel, rows from the top of the picture down as in FrameImage.
  std::vector<float> ambient;  // 1 - occluded fraction of the hemisphere; NaN where nothing is hit
  std::vector<float> depth;    // as FrameImage::depth: +infinity where nothing is hit
  double seconds = 0;          // wall time of the whole computation
};

// For each pixel of an orthographic `camera`, finds the nearest sphere on the pixel's ray and
// casts `samples` cosine-weighted rays over the hemisphere around the normal there; a ray that
// hits any sphere within `max_distance` is occluded. Deterministic for a given `seed`. Throws
// std::invalid_argument for a perspective camera or samples < 1. OpenMP over pixels.
// `occluders`, when given, are what the hemisphere rays can hit (e.g. the spheres plus their
// periodic images); `spheres` are what the camera sees.
ReferenceAO reference_ambient(const std::vector<Sphere>& spheres, const Camera& camera, int samples,
                              double max_distance, uint32_t seed = 1,
                              const std::vector<Sphere>* occluders = nullptr);

// The sky visibility of the spheres as drawn: for each pixel's visible point, `samples`
// cosine-weighted rays over the hemisphere around the normal, and a ray that hits any sphere
// anywhere is occluded (no distance limit; a uniform grid walked cell by cell along each ray).
// The same pixels, sampler and seed handling as reference_ambient. `occluders`, when given, are
// what the rays can hit (e.g. with periodic images); by default the drawn spheres alone.
ReferenceAO reference_sky(const std::vector<Sphere>& spheres, const Camera& camera, int samples,
                          uint32_t seed = 1, const std::vector<Sphere>* occluders = nullptr);

// reference_sky with half bonds (frame.h BondSet: capped cylinders from each atom's centre to the
// end) drawn and occluding too: each pixel's visible point is the nearest of the spheres' and the
// cylinders' surfaces, and a ray that hits either is occluded. No periodic images.
ReferenceAO reference_sky_bonded(const std::vector<Sphere>& spheres, const BondSet& bonds,
                                 const Camera& camera, int samples, uint32_t seed = 1);

// The spheres plus their periodic images across each periodic face of `box`, for those within
// `reach` of the face (and the images of images across edges and corners).
std::vector<Sphere> with_periodic_images(const std::vector<Sphere>& spheres, const Box& box,
                                         double reach);

// Pearson correlation and mean absolute difference over the pixels where both values are finite
// (NaN when there are none, or for pearson when either has no variance). Throws
// std::invalid_argument when the sizes differ.
double pearson(const std::vector<float>& a, const std::vector<float>& b);
double mean_abs_error(const std::vector<float>& a, const std::vector<float>& b);

}  // namespace osao
