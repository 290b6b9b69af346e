// Occlusion culling on the CPU for software rasterizers (llvmpipe), where every sphere drawn
// costs primitive set-up and every covered pixel costs a fragment-shader run, visible or not.
// Dense MD data hides tens of layers behind each pixel; this pass finds the spheres that can
// show at least one pixel, so the GPU draws only those, and the picture stays exactly the same.
//
// Spheres are binned into cells of a view-space grid (screen columns of kColumn pixels, depth
// slices), visited front to back. A cell whose screen rectangle lies wholly behind what is drawn
// (the farthest depth per tile of pixels, a coarse level over the per-pixel depth) is skipped
// without looking at its spheres; most of a dense frame's spheres are never touched after the
// binning pass.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "camera.h"
#include "frame.h"

namespace osao {

class OcclusionCuller {
 public:
  // Appends to `visible` every sphere of `spheres` that is in front at one or more pixel centres
  // of `camera`'s image (orthographic cameras only; callers draw everything otherwise). The
  // spheres keep their order. Spheres from index `bounds_from` on are bounding spheres (of
  // ellipsoids): kept when they may show, they hide only what is behind the sphere of radius
  // inner_radius[i - bounds_from] (world units) about their centre, one inside what they bound.
  void cull(const Sphere* spheres, size_t count, const Camera& camera, std::vector<Sphere>& visible,
            size_t bounds_from = SIZE_MAX, const float* inner_radius = nullptr);
  // Pixels x0..x1, y0..y1 (inclusive; x right, y up, as GL's window) of a kept sphere.
  struct PixelRect {
    uint16_t x0, y0, x1, y1;
  };
  // Of the last cull, one per sphere appended to `visible`: the bounding rectangle of the pixel
  // centres where it was in front when offered. It cannot be in front anywhere else (a pixel it
  // lost was held by a sphere nearer there), so drawing it only there gives the same picture.
  const std::vector<PixelRect>& rects() const { return rects_; }
  // Of the last cull: whether sphere i was kept.
  bool shown(size_t i) const {
    return (shown_[i / 64].load(std::memory_order_relaxed) >> (i % 64)) & 1;
  }

  // Of the last cull: the cells that held spheres, those whose spheres were looked at (summed
  // over the threads' bands), and those spheres.
  size_t cells_filled() const { return cells_filled_; }
  size_t cells_opened() const { return cells_opened_; }
  size_t spheres_looked_at() const { return spheres_looked_at_; }

  // The view-space grid spheres are binned into (public for the helpers in occlusion.cpp).
  struct Grid {
    int columns_x = 1, columns_y = 1, slices = 1;
    float depth0 = 0, slice_depth = 1;  // slice k starts at depth0 + k * slice_depth
    float rmax = 0;                     // largest radius on screen, pixels
    size_t cells() const { return size_t(columns_x) * columns_y * slices; }
  };

 private:
  void plan_grid(const Sphere* spheres, size_t count, const Camera& camera);
  void bin(const Sphere* spheres, size_t count, const Camera& camera);
  void traverse(const Sphere* spheres, const Camera& camera, int band, int bands,
                size_t bounds_from, const float* inner_radius);
  void collect(const Sphere* spheres, size_t count, std::vector<Sphere>& visible);

  Grid grid_;
  std::vector<uint32_t> cell_of_;  // per sphere: its cell, or kOff when wholly off screen
  std::vector<uint32_t> start_;    // per cell: where its spheres begin in order_ (+1: the end)
  std::vector<uint32_t> counts_;   // per thread and cell: spheres binned (then offsets)
  std::vector<uint32_t> order_;    // sphere indices, by cell
  std::vector<float> depth_;       // nearest depth so far, per pixel
  std::vector<float> tile_far_;    // per tile of pixels: the farthest of their depths
  std::unique_ptr<std::atomic<uint64_t>[]> shown_;  // one bit per sphere: it shows a pixel
  size_t shown_words_ = 0;
  // Per band, the spheres it showed and where; then per shown sphere the union of the bands'
  // rectangles: four 16-bit fields (x0, y0, 65535 - x1, 65535 - y1), so the union is the
  // least of each field.
  std::vector<std::vector<std::pair<uint32_t, uint64_t>>> shown_by_band_;
  std::vector<uint64_t> shown_rect_;
  std::vector<PixelRect> rects_;
  size_t cells_filled_ = 0;
  size_t cells_opened_ = 0, spheres_looked_at_ = 0;
};

}  // namespace osao
