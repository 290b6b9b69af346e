// The culler's per-pixel tests (occlusion.cpp alone includes this): a band of picture rows that
// one thread owns, its nearest depths, fronts and ids, and the tests of a sphere against them,
// eight pixels of a row at a time. Internal linkage, as the vectorized clones must have.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "cpu/lanes.h"

namespace osao {
namespace {

// Pixels (in screen distance and in depth) by which the CPU's tests lean towards keeping a
// sphere; far above float rounding of either side, far below what changes a picture.
constexpr float kSlack = 0.01f;
constexpr float kInf = std::numeric_limits<float>::infinity();

// The per-pixel tests of a sphere run on kLanes neighbouring pixels of a row at once: a window
// of pixels xs.. xs + kLanes - 1 (in the picture, or a padded copy of a narrower row) of which
// only the sphere's own x0..x1 count, so that a window may start left of them (at the
// picture's right edge) or reach past them, and windows may overlap (both passes are
// idempotent). AVX2 where the CPU has it: the same arithmetic, pixel by pixel, as one pixel at a
// time, so the same result.
constexpr int kLanes = 8;
struct Window {
  int xs, x0, x1;   // the window's first pixel; the sphere's pixels of the row
  float px, dy, d;  // the sphere's centre: its x, the row's distance from it, its depth
};

// Is the sphere's front nearer than row[k] at one of its pixel centres in the window?
OSAO_LANES bool front_in_lanes(const float* __restrict row, const Window& w, float out2,
                               float r_out) {
  const int xs = w.xs, x0 = w.x0, x1 = w.x1;
  const float px = w.px, dy = w.dy, d = w.d;
  int any = 0;
  for (int k = 0; k < kLanes; ++k) {
    const float dx = float(xs + k) - px, q = dx * dx + dy * dy;
    // The nearest possible depth, then the sphere's own front there.
    const float z = row[k], s = std::sqrt(std::max(out2 - q, 0.0f));
    any |= (xs + k >= x0) & (xs + k <= x1) & (q <= out2) & (z > d - r_out - kSlack) &
           (d - s < z + kSlack);
  }
  return any;
}

// The sphere's depth into its pixels of the window: the inner sphere's front (plus kSlack) into
// the culling depth where it is nearer, the sphere's own front and id where it is the nearest
// so far.
OSAO_LANES void cover_in_lanes(float* __restrict row, float* __restrict fr,
                               uint32_t* __restrict who, const Window& w, float in2, float r2,
                               uint32_t id) {
  const int xs = w.xs, x0 = w.x0, x1 = w.x1;
  const float px = w.px, dy = w.dy, d = w.d;
  for (int k = 0; k < kLanes; ++k) {
    const float dx = float(xs + k) - px, q = dx * dx + dy * dy;
    const bool mine = (xs + k >= x0) & (xs + k <= x1);
    const float hide = d - std::sqrt(std::max(in2 - q, 0.0f)) + kSlack;
    row[k] = mine && q <= in2 ? std::min(row[k], hide) : row[k];
    const float e = d - std::sqrt(std::max(r2 - q, 0.0f));
    const bool nearest = mine && q <= r2 && e < fr[k];
    fr[k] = nearest ? e : fr[k];
    who[k] = nearest ? id : who[k];
  }
}

// A row narrower than kLanes, copied into a window padded with `pad` (and copied back).
template <typename T>
struct Lanes {
  T v[kLanes];
  Lanes(const T* row, int n, T pad) {
    std::fill_n(v, kLanes, pad);
    std::copy_n(row, n, v);
  }
  void back(T* row, int n) const { std::copy_n(v, n, row); }
};

// One thread's rows of the picture (whole tile rows): its part of the per-pixel depths, ids and
// of the tile level above them. Spheres are offered to it front to back.
template <int kTile>
struct Band {
  float* depth;
  float* front;
  uint32_t* ids;
  float* tile_far;
  int W, H, TW, row_lo, row_hi;

  // True if some tile of the pixel rectangle holds something farther than `near`.
  bool may_show(int x0, int x1, int y0, int y1, float near) const {
    for (int ty = y0 / kTile; ty <= y1 / kTile; ++ty)
      for (int tx = x0 / kTile; tx <= x1 / kTile; ++tx)
        if (tile_far[size_t(ty) * TW + tx] > near - kSlack) return true;
    return false;
  }
  // id: index + 1 of a sphere, or 0 for a bounding sphere.
  bool offer(const float v[4], float hide_radius, uint32_t id);

 private:
  bool in_front(int x0, int x1, int y0, int y1, float px, float py, float d, float out2) const;
  void cover(int x0, int x1, int y0, int y1, float px, float py, float d, float r, float r_in,
             uint32_t id);
};

// Tests a sphere against this band; if it may show a pixel, it hides what is behind the sphere
// of `hide_radius` (pixels) about its centre (its own radius, or for the bounding sphere of an
// ellipsoid the sphere inside it), and the result is true.
template <int kTile>
bool Band<kTile>::offer(const float v[4], float hide_radius, uint32_t id) {
  const float px = v[0], py = v[1], d = v[2], r = v[3];
  const float reach = r + kSlack;
  // Clamped in float first: a huge sphere's extent is beyond int range.
  const int y0 = int(std::max(float(row_lo), std::ceil(py - reach)));
  const int y1 = int(std::min(float(row_hi - 1), std::floor(py + reach)));
  if (y0 > y1) return false;
  const int x0 = int(std::max(0.0f, std::ceil(px - reach)));
  const int x1 = int(std::min(float(W - 1), std::floor(px + reach)));
  if (x0 > x1) return false;
  // The culling tests lean to "visible" (a sphere is tested over a disc a hair larger than its
  // own and at its nearest possible depth, and it hides others only over a disc a hair
  // smaller, at a depth a hair farther), so that no sphere nearest at some pixel is lost to
  // rounding; the ids then take the exact nearest.
  const float r_out = r + kSlack, r_in = std::max(hide_radius - kSlack, 0.0f);
  if (!may_show(x0, x1, y0, y1, d - r_out)) return false;
  if (!in_front(x0, x1, y0, y1, px, py, d, r_out * r_out)) return false;
  cover(x0, x1, y0, y1, px, py, d, r, r_in, id);
  return true;
}

// Is the sphere's front surface nearer than what is there, at some pixel centre?
template <int kTile>
bool Band<kTile>::in_front(int x0, int x1, int y0, int y1, float px, float py, float d,
                           float out2) const {
  const float r_out = std::sqrt(out2);
  for (int y = y0; y <= y1; ++y) {
    const float dy = y - py;
    const float* row = depth + size_t(y) * W;
    for (int x = x0; x <= x1; x += kLanes) {
      const Window w{std::max(0, std::min(x, W - kLanes)), x0, x1, px, dy, d};
      if (W >= kLanes ? front_in_lanes(row + w.xs, w, out2, r_out)
                      : front_in_lanes(Lanes<float>(row, W, -kInf).v, w, out2, r_out))
        return true;
    }
  }
  return false;
}

// The sphere's depth into the pixels it surely covers, then the tiles' farthest depths anew.
// A sphere (id > 0) takes every pixel centre of its disc where its front is the nearest so far;
// a bounding sphere (id 0) clears those where its inner sphere is nearer than the sphere there.
template <int kTile>
void Band<kTile>::cover(int x0, int x1, int y0, int y1, float px, float py, float d, float r,
                        float r_in, uint32_t id) {
  const float in2 = r_in * r_in, r2 = id ? r * r : in2;
  for (int y = y0; y <= y1; ++y) {
    const float dy = y - py;
    const size_t at = size_t(y) * W;
    float *row = depth + at, *fr = front + at;
    uint32_t* who = ids + at;
    for (int x = x0; x <= x1; x += kLanes) {
      const Window w{std::max(0, std::min(x, W - kLanes)), x0, x1, px, dy, d};
      if (W >= kLanes) {
        cover_in_lanes(row + w.xs, fr + w.xs, who + w.xs, w, in2, r2, id);
      } else {  // a picture narrower than the lanes
        Lanes<float> z(row, W, 0), f(fr, W, 0);
        Lanes<uint32_t> i(who, W, 0);
        cover_in_lanes(z.v, f.v, i.v, w, in2, r2, id);
        z.back(row, W), f.back(fr, W), i.back(who, W);
      }
    }
  }
  for (int ty = y0 / kTile; ty <= y1 / kTile; ++ty)
    for (int tx = x0 / kTile; tx <= x1 / kTile; ++tx) {
      // Column by column across the tile's rows (vector lanes), then across the columns.
      const int xb = tx * kTile, n = std::min(W - xb, kTile);
      float far[kTile];
      std::fill_n(far, kTile, -kInf);
      for (int y = ty * kTile; y < std::min(H, (ty + 1) * kTile); ++y) {
        const float* row = depth + size_t(y) * W + xb;
        if (n == kTile) {
#pragma omp simd
          for (int x = 0; x < kTile; ++x) far[x] = std::max(far[x], row[x]);
        } else {
          for (int x = 0; x < n; ++x) far[x] = std::max(far[x], row[x]);
        }
      }
      tile_far[size_t(ty) * TW + tx] = *std::max_element(far, far + kTile);
    }
}

}  // namespace
}  // namespace osao
