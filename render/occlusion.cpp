#include "occlusion.h"

#include "threads.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace osao {

namespace {
// Pixels (in screen distance and in depth) by which the CPU's tests lean towards keeping a
// sphere; far above float rounding of either side, far below what changes a picture.
constexpr float kSlack = 0.01f;
constexpr int kTile = 8;
}  // namespace

void OcclusionCuller::cull(const Sphere* spheres, size_t count, const Camera& camera,
                           std::vector<Sphere>& visible) {
  const int W = camera.width, H = camera.height;
  const double inv_pixel = 1.0 / camera.pixel_size;
  const glm::dvec3 right = camera.right * inv_pixel, up = camera.up * inv_pixel;
  const glm::dvec3 origin = camera.center;
  const double cx = W / 2, cy = H / 2;

  // View coordinates in pixels (x right, y up, centre pixel at floor(W/2), floor(H/2)) and the
  // depth in pixels along the view direction; spheres wholly outside the image are dropped.
  view_.resize(count * 4);
  float dmin = std::numeric_limits<float>::max(), dmax = -dmin, rmax = 0;
#pragma omp parallel for num_threads(thread_budget()) reduction(min                   \
                                                                : dmin) reduction(max \
                                                                                  : dmax, rmax)
  for (size_t i = 0; i < count; ++i) {
    const Sphere& s = spheres[i];
    glm::dvec3 d(s.x - origin.x, s.y - origin.y, s.z - origin.z);
    float px = float(glm::dot(d, right) + cx), py = float(glm::dot(d, up) + cy);
    float depth = float(-glm::dot(d, camera.back) * inv_pixel);
    float r = float(s.radius * inv_pixel);
    float* v = &view_[4 * i];
    v[0] = px, v[1] = py, v[2] = depth, v[3] = r;
    if (px + r < -1 || px - r > W || py + r < -1 || py - r > H) {
      v[3] = -1;  // off screen
      continue;
    }
    dmin = std::min(dmin, depth - r);
    dmax = std::max(dmax, depth - r);
    rmax = std::max(rmax, r);
  }

  if (!(dmax >= dmin)) {  // nothing on screen
    visible.clear();
    return;
  }
  // Front to back by the nearest point (depth - r), in buckets about a radius deep: a counting
  // sort, so the order costs two passes, not a comparison sort.
  const size_t nbuckets = std::clamp<size_t>(size_t((dmax - dmin) / std::max(rmax, 0.5f)) + 1, 1,
                                             std::max<size_t>(count, 1));
  const double scale = dmax > dmin ? (nbuckets - 1) / double(dmax - dmin) : 0;
  std::vector<uint32_t> start(nbuckets + 1, 0);
  bucket_.resize(count);
  for (size_t i = 0; i < count; ++i) {
    const float* v = &view_[4 * i];
    if (v[3] < 0) {
      bucket_[i] = uint32_t(-1);
      continue;
    }
    uint32_t b = uint32_t((v[2] - v[3] - dmin) * scale);
    bucket_[i] = b;
    ++start[b + 1];
  }
  for (size_t b = 0; b < nbuckets; ++b) start[b + 1] += start[b];
  const size_t on_screen = start[nbuckets];
  order_.resize(on_screen);
  for (size_t i = 0; i < count; ++i)
    if (bucket_[i] != uint32_t(-1)) order_[start[bucket_[i]]++] = uint32_t(i);
  // The view data in that order, gathered once, so the two threads below stream through it.
  sorted_.resize(on_screen * 4);
#pragma omp parallel for num_threads(thread_budget())
  for (size_t k = 0; k < on_screen; ++k)
    std::copy_n(&view_[4 * size_t(order_[k])], 4, &sorted_[4 * k]);

  depth_.assign(size_t(W) * H, std::numeric_limits<float>::infinity());
  // Per tile of kTile x kTile pixels, the farthest depth in it: a sphere whose nearest point is
  // behind that over all its tiles is hidden without looking at single pixels, which is the
  // fate of most spheres in dense data.
  const int TW = (W + kTile - 1) / kTile, TH = (H + kTile - 1) / kTile;
  tile_far_.assign(size_t(TW) * TH, std::numeric_limits<float>::infinity());
  // Each thread owns a band of whole tile rows, so the buffers need no locks; a sphere is
  // visible if either band sees it.
  const int nthreads = std::min(2, thread_budget());
  for (int t = 0; t < nthreads; ++t) shown_[t].assign(count, 0);
#pragma omp parallel num_threads(nthreads)
  {
    // Bands follow the team that runs, which may be smaller than asked for.
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    const int row_lo = std::min(H, TH * t / team * kTile);
    const int row_hi = std::min(H, TH * (t + 1) / team * kTile);
    uint8_t* shown = shown_[t].data();
    float* depth = depth_.data();
    float* tile_far = tile_far_.data();
    for (size_t k = 0; k < on_screen; ++k) {
      const float* v = &sorted_[4 * k];
      const float px = v[0], py = v[1], d = v[2], r = v[3];
      const float reach = r + kSlack;
      // Clamped in float first: a huge sphere's extent is beyond int range.
      int y0 = int(std::max(float(row_lo), std::ceil(py - reach)));
      int y1 = int(std::min(float(row_hi - 1), std::floor(py + reach)));
      if (y0 > y1) continue;
      int x0 = int(std::max(0.0f, std::ceil(px - reach)));
      int x1 = int(std::min(float(W - 1), std::floor(px + reach)));
      if (x0 > x1) continue;
      // The GPU's float arithmetic differs from ours in the last bits, so both tests lean to
      // "visible": a sphere is tested over a disc a hair larger than its own and at its nearest
      // possible depth, and it hides others only over a disc a hair smaller, at a depth a hair
      // farther.
      const float r_out = r + kSlack, r_in = std::max(r - kSlack, 0.0f);
      const float out2 = r_out * r_out, in2 = r_in * r_in;
      const float near = d - r_out;
      bool vis = false;
      for (int ty = y0 / kTile; ty <= y1 / kTile && !vis; ++ty)
        for (int tx = x0 / kTile; tx <= x1 / kTile; ++tx)
          if (tile_far[size_t(ty) * TW + tx] > near - kSlack) {
            vis = true;
            break;
          }
      if (!vis) continue;
      vis = false;
      for (int y = y0; y <= y1 && !vis; ++y) {
        const float dy = y - py;
        const float* row = depth + size_t(y) * W;
        for (int x = x0; x <= x1; ++x) {
          const float dx = x - px;
          if (dx * dx + dy * dy <= out2 && row[x] > near - kSlack) {
            vis = true;
            break;
          }
        }
      }
      if (!vis) continue;
      // The exact test: is its front surface nearer than what is there, at some pixel?
      bool front = false;
      for (int y = y0; y <= y1 && !front; ++y) {
        const float dy = y - py;
        const float* row = depth + size_t(y) * W;
        for (int x = x0; x <= x1; ++x) {
          const float dx = x - px;
          const float q = dx * dx + dy * dy;
          if (q <= out2 && d - std::sqrt(out2 - q) < row[x] + kSlack) {
            front = true;
            break;
          }
        }
      }
      if (!front) continue;
      shown[order_[k]] = 1;
      // Only drawn spheres may hide others.
      for (int y = y0; y <= y1; ++y) {
        const float dy = y - py;
        float* row = depth + size_t(y) * W;
        for (int x = x0; x <= x1; ++x) {
          const float dx = x - px;
          const float q = dx * dx + dy * dy;
          if (q <= in2) row[x] = std::min(row[x], d - std::sqrt(in2 - q) + kSlack);
        }
      }
      for (int ty = y0 / kTile; ty <= y1 / kTile; ++ty)
        for (int tx = x0 / kTile; tx <= x1 / kTile; ++tx) {
          float far = 0;
          bool first = true;
          for (int y = ty * kTile; y < std::min(H, (ty + 1) * kTile); ++y) {
            const float* row = depth + size_t(y) * W;
            for (int x = tx * kTile; x < std::min(W, (tx + 1) * kTile); ++x) {
              far = first ? row[x] : std::max(far, row[x]);
              first = false;
            }
          }
          tile_far[size_t(ty) * TW + tx] = far;
        }
    }
  }
  visible.clear();
  for (size_t i = 0; i < count; ++i) {
    bool s = shown_[0][i];
    for (int t = 1; t < nthreads; ++t) s = s || shown_[t][i];
    if (s) visible.push_back(spheres[i]);
  }
}

}  // namespace osao
