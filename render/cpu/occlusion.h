// Occlusion culling and visibility on the CPU for software rasterizers (llvmpipe), where every
// sphere drawn costs primitive set-up and every covered pixel a fragment-shader run, visible or
// not. Dense MD data hides tens of layers behind each pixel; this pass finds the spheres that
// show at least one pixel and, per pixel, the one in front (the visibility pass the GPU would
// otherwise rasterize), so that the GPU only shades.
//
// Spheres are binned into cells of a view-space grid (screen columns of kColumn pixels, depth
// slices), visited front to back. A cell whose screen rectangle lies wholly behind what is drawn
// (the farthest depth per tile of pixels, a coarse level over the per-pixel depth) is skipped
// without looking at its spheres; most of a dense frame's spheres are never touched after the
// binning pass.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "camera.h"
#include "frame.h"
#include "huge_pages.h"

namespace osao {

class OcclusionCuller {
 public:
  // Appends to `visible` every sphere of `spheres` that is nearest at one or more pixel centres
  // of `camera`'s image (orthographic cameras only; callers draw everything otherwise), and
  // finds which one that is at each pixel (ids, window_depths): on a software rasterizer this
  // replaces the GPU's visibility pass. The spheres keep their order. Spheres from index
  // `bounds_from` on are bounding spheres (of ellipsoids): kept when they may show; they hide
  // only what is behind the sphere of radius inner_radius[i - bounds_from] (world units) about
  // their centre, one inside what they bound, and leave their pixels to the GPU.
  void cull(const Sphere* spheres, size_t count, const Camera& camera, std::vector<Sphere>& visible,
            size_t bounds_from = SIZE_MAX, const float* inner_radius = nullptr);
  // Of the last cull, per pixel (rows bottom up, as GL's window): 1 + the index in `visible` of
  // the sphere nearest at its centre; 0 where none covers it, or where a bounding sphere's inner
  // sphere is nearer than every sphere there (the ellipsoid decides that pixel on the GPU).
  const HugePageVector<uint32_t>& ids() const { return ids_; }
  // Of the last cull, per pixel where ids is not 0: the front of that sphere, in pixel sizes
  // beyond the plane through the camera's centre (away from the camera).
  const HugePageVector<float>& fronts() const { return front_; }
  // Of the last cull, for the pixels of the rectangle x0.. x0 + width - 1, y0.. y0 + height - 1
  // (row by row): GL's window depth of that sphere's front for an orthographic projection
  // between view distances `near` and `far` (1, the far plane, where ids is 0).
  void window_depths(const Camera& camera, double near, double far, int x0, int y0, int width,
                     int height, std::vector<float>& out) const;
  // Of the last cull: whether sphere i was kept.
  bool shown(size_t i) const {
    return (shown_[i / 64].load(std::memory_order_relaxed) >> (i % 64)) & 1;
  }

  // Of the last cull: the cells that held spheres, and those whose spheres were looked at
  // (summed over the threads' bands): how well the cells cull (tests/test_occlusion.cpp).
  size_t cells_filled() const { return cells_filled_; }
  size_t cells_opened() const { return cells_opened_; }

  // The view-space grid spheres are binned into (public for the helpers in occlusion.cpp).
  struct Grid {
    int columns_x = 1, columns_y = 1, slices = 1;
    float depth0 = 0, slice_depth = 1;  // slice k starts at depth0 + k * slice_depth
    float rmax = 0;                     // largest radius on screen, pixels
    int tile = 8;                       // pixels per edge of a tile of the depth's coarse level
    size_t cells() const { return size_t(columns_x) * columns_y * slices; }
  };
  // Of the last cull.
  const Grid& grid() const { return grid_; }

 private:
  void plan_grid(const Sphere* spheres, size_t count, const Camera& camera);
  void bin(const Sphere* spheres, size_t count, const Camera& camera);
  template <int kTile>
  void traverse(const Sphere* spheres, const Camera& camera, int band, int bands,
                size_t bounds_from, const float* inner_radius);
  void mark_shown(int row_lo, int row_hi, size_t W);
  void collect(const Sphere* spheres, size_t count, std::vector<Sphere>& visible);

  struct Rect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // pixels x0..x1 - 1, rows y0..y1 - 1
    bool empty() const { return x0 >= x1 || y0 >= y1; }
    // The smallest rectangle holding both.
    Rect with(const Rect& o) const {
      if (empty()) return o;
      if (o.empty()) return *this;
      return {std::min(x0, o.x0), std::min(y0, o.y0), std::max(x1, o.x1), std::max(y1, o.y1)};
    }
  };
  Grid grid_;
  Rect covered_;  // the pixels this cull's spheres can reach, in whole tiles
  Rect stale_;    // where ids_ may hold the last cull's ids (beyond it they are 0)
  int width_ = 0;
  HugePageVector<uint32_t> cell_of_;  // per sphere: its cell, or kOff when wholly off screen
  HugePageVector<uint32_t> start_;    // per cell: where its spheres begin in order_ (+1: the end)
  HugePageVector<uint32_t> counts_;   // per thread and cell: spheres binned (then offsets)
  HugePageVector<uint32_t> order_;    // sphere indices, by cell
  // Per pixel: the nearest depth so far, leaning to "visible" (what culls), and the exact
  // front of the sphere whose index + 1 is in ids_ (during the walk, the index in `spheres`).
  HugePageVector<float> depth_, front_;
  HugePageVector<uint32_t> ids_;
  std::vector<float> tile_far_;  // per tile of pixels: the farthest of their depths
  std::unique_ptr<std::atomic<uint64_t>[]> shown_;  // one bit per sphere: it shows a pixel
  size_t shown_words_ = 0;
  HugePageVector<uint32_t> kept_index_;  // per kept sphere: its index in `visible`
  size_t cells_filled_ = 0;
  size_t cells_opened_ = 0;
};

}  // namespace osao
