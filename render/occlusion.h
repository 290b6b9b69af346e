// Occlusion culling on the CPU for software rasterizers (llvmpipe), where every sphere drawn
// costs primitive set-up and every covered pixel costs a fragment-shader run, visible or not.
// Dense MD data hides tens of layers behind each pixel; this pass finds the spheres that can
// show at least one pixel, so the GPU draws only those, and the picture stays exactly the same.
#pragma once

#include <cstddef>
#include <vector>

#include "camera.h"
#include "frame.h"

namespace osao {

class OcclusionCuller {
 public:
  // Appends to `visible` every sphere of `spheres` that is in front at one or more pixel centres
  // of `camera`'s image (orthographic cameras only; callers draw everything otherwise).
  void cull(const Sphere* spheres, size_t count, const Camera& camera,
            std::vector<Sphere>& visible);

 private:
  std::vector<float> depth_;       // nearest depth so far, per pixel
  std::vector<float> tile_far_;    // per tile of pixels: the farthest of their depths
  std::vector<uint32_t> order_;    // sphere indices, front to back
  std::vector<uint32_t> bucket_;   // per sphere: its depth bucket
  std::vector<float> view_;        // per sphere: pixel x, pixel y, depth, radius
  std::vector<float> sorted_;      // the same, front to back
  std::vector<uint8_t> shown_[2];  // per thread: sphere shows a pixel in that thread's rows
};

}  // namespace osao
