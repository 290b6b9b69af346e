#include "cpu/occlusion.h"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include "cpu/lanes.h"
#include "cpu/occlusion_band.h"
#include "huge_pages.h"
#include "threads.h"

namespace osao {

namespace {
// Pixels per edge of a tile, the coarse level of the depth: 4 for spheres under kSmall pixels in
// radius, else 8: a tile with a gap between spheres stays open, so small spheres want small
// tiles and larger ones fewer (bench/RESULTS.md, "Numbers that were in comments"). Bands and the
// covered rectangle are whole rows and columns of kTileMax.
constexpr int kTileMax = 8;
constexpr float kSmall = 2;
constexpr int kColumn = 16;  // pixels per edge of a cell's column
// Spheres wider than this go to one cell per slice that is always opened, so that one large
// sphere does not widen the rectangles of every cell.
constexpr float kBig = kColumn / 2;
// Slice depth in sphere diameters: a cell then holds a layer or two of dense data, so that the
// first cells in a column hide the ones behind them (1, 2 and 4 measured alike; 2 halves the
// cells of 1, and so the counts the binning pass touches).
constexpr float kSliceDiameters = 2;
constexpr size_t kMaxCells = 1u << 20;   // bounds the per-thread counts
constexpr uint32_t kOff = uint32_t(-1);  // a sphere wholly outside the image

// World to pixels: x right, y up (centre pixel at floor(W/2), floor(H/2)), depth in pixels
// along the view direction, radius in pixels.
// Float arithmetic: the 0.001 pixels it may differ from the GPU's are within kSlack.
struct ViewMap {
  float rx, ry, rz, ux, uy, uz, bx, by, bz, ox, oy, oz, cx, cy, inv_pixel;
  int W, H;
  explicit ViewMap(const Camera& c)
      : rx(float(c.right.x / c.pixel_size)),
        ry(float(c.right.y / c.pixel_size)),
        rz(float(c.right.z / c.pixel_size)),
        ux(float(c.up.x / c.pixel_size)),
        uy(float(c.up.y / c.pixel_size)),
        uz(float(c.up.z / c.pixel_size)),
        bx(float(-c.back.x / c.pixel_size)),
        by(float(-c.back.y / c.pixel_size)),
        bz(float(-c.back.z / c.pixel_size)),
        ox(float(c.center.x)),
        oy(float(c.center.y)),
        oz(float(c.center.z)),
        cx(float(c.width / 2)),
        cy(float(c.height / 2)),
        inv_pixel(float(1.0 / c.pixel_size)),
        W(c.width),
        H(c.height) {}
  // Returns false when the sphere covers no pixel.
  bool map(const Sphere& s, float v[4]) const {
    const float x = s.x - ox, y = s.y - oy, z = s.z - oz;
    v[0] = x * rx + y * ry + z * rz + cx, v[1] = x * ux + y * uy + z * uz + cy;
    v[2] = x * bx + y * by + z * bz, v[3] = s.radius * inv_pixel;
    return !(v[0] + v[3] < -1 || v[0] - v[3] > W || v[1] + v[3] < -1 || v[1] - v[3] > H);
  }
};

// The cell of spheres s[0..n) into cell (kOff: wholly off screen; the cells of a slice are its
// columns_x * columns_y columns, then the one for large spheres), from ViewMap::map, and
// their largest on-screen radius below kBig into rmax, and the on-screen spheres' extent (pixel
// coordinates, not clamped) into extent (x low, y low, x high, y high, widened only): only
// arithmetic, so that it runs in vector
// lanes (the counting sort's scattered increments follow in a scalar loop); AVX2 where the CPU has
// it, without FMA: the same cells as the scalar code.
OSAO_LANES void cells_of(const Sphere* __restrict s, size_t n, const ViewMap& view,
                         const OcclusionCuller::Grid& g, uint32_t* __restrict cell, float& rmax,
                         float extent[4]) {
  const ViewMap m = view;
  const float depth0 = g.depth0, slice_depth = g.slice_depth;
  const int slices = g.slices, cx = g.columns_x, cy = g.columns_y;
  const uint32_t per_slice = uint32_t(cx * cy + 1);
  float r_max = rmax, x_lo = extent[0], y_lo = extent[1], x_hi = extent[2], y_hi = extent[3];
#pragma omp simd reduction(max : r_max, x_hi, y_hi) reduction(min : x_lo, y_lo)
  for (size_t i = 0; i < n; ++i) {
    float v[4];
    const bool on = m.map(s[i], v);
    const int k = std::clamp(int((v[2] - depth0) / slice_depth), 0, slices - 1);
    const int col_x = std::clamp(int(std::floor(v[0] / kColumn)), 0, cx - 1);
    const int col_y = std::clamp(int(std::floor(v[1] / kColumn)), 0, cy - 1);
    const uint32_t in_slice = v[3] > kBig ? per_slice - 1 : uint32_t(col_y * cx + col_x);
    cell[i] = on ? uint32_t(k) * per_slice + in_slice : kOff;
    r_max = on && v[3] <= kBig ? std::max(r_max, v[3]) : r_max;
    x_lo = on ? std::min(x_lo, v[0] - v[3]) : x_lo, x_hi = on ? std::max(x_hi, v[0] + v[3]) : x_hi;
    y_lo = on ? std::min(y_lo, v[1] - v[3]) : y_lo, y_hi = on ? std::max(y_hi, v[1] + v[3]) : y_hi;
  }
  rmax = r_max;
  extent[0] = x_lo, extent[1] = y_lo, extent[2] = x_hi, extent[3] = y_hi;
}

}  // namespace

// The grid from a sample of the spheres: its depth range and how many are on screen. Spheres
// outside the sampled range fall into the first or last slice, whose bounds allow for that.
void OcclusionCuller::plan_grid(const Sphere* spheres, size_t count, const Camera& camera) {
  const ViewMap view(camera);
  const size_t step = std::max<size_t>(1, count / 8192);
  float dmin = kInf, dmax = -kInf;
  double radii = 0;
  size_t on_screen = 0;
  for (size_t i = 0; i < count; i += step) {
    float v[4];
    if (!view.map(spheres[i], v)) continue;
    ++on_screen;
    radii += std::min(v[3], kBig);
    dmin = std::min(dmin, v[2]), dmax = std::max(dmax, v[2]);
  }
  Grid g;
  g.columns_x = (camera.width + kColumn - 1) / kColumn;
  g.columns_y = (camera.height + kColumn - 1) / kColumn;
  if (on_screen && dmax > dmin) {
    const size_t columns = size_t(g.columns_x) * g.columns_y + 1;
    // No more cells than twice the spheres: zeroing and summing the counts must not outweigh
    // the spheres they sort (a small scene seen large would otherwise get 1M cells).
    const size_t max_cells = std::min(kMaxCells, 2 * count);
    const double thick = std::max(2 * kSliceDiameters * radii / on_screen, 1e-3);
    g.slices = int(std::clamp<double>(std::ceil((dmax - dmin) / thick), 1,
                                      std::max<size_t>(1, max_cells / columns)));
    g.depth0 = dmin;
    g.slice_depth = (dmax - dmin) / g.slices;
  }
  g.tile = on_screen && radii < kSmall * on_screen ? 4 : kTileMax;
  grid_ = g;
}

// A counting sort of the spheres by cell (two passes over the spheres, on every thread), and
// the largest radius of those in column cells.
void OcclusionCuller::bin(const Sphere* spheres, size_t count, const Camera& camera) {
  const ViewMap view(camera);
  const size_t cells = grid_.cells() + grid_.slices;  // with the large spheres' cells
  const int nt = thread_budget();
  cell_of_.resize(count);
  order_.resize(count);
  counts_.assign(size_t(nt) * cells, 0);
  start_.resize(cells + 1);
  float rmax = 0, x_lo = kInf, y_lo = kInf, x_hi = -kInf, y_hi = -kInf;
#pragma omp parallel num_threads(nt) reduction(max : rmax, x_hi, y_hi) reduction(min : x_lo, y_lo)
  {
    float extent[4] = {kInf, kInf, -kInf, -kInf};
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    const size_t lo = count * t / team, hi = count * (t + 1) / team;
    uint32_t* mine = &counts_[size_t(t) * cells];
    // In blocks that stay in cache between the two loops.
    for (size_t b = lo; b < hi; b += 4096) {
      const size_t n = std::min<size_t>(4096, hi - b);
      cells_of(spheres + b, n, view, grid_, &cell_of_[b], rmax, extent);
      for (size_t i = b; i < b + n; ++i)
        if (cell_of_[i] != kOff) ++mine[cell_of_[i]];
    }
    x_lo = extent[0], y_lo = extent[1], x_hi = extent[2], y_hi = extent[3];
#pragma omp barrier
#pragma omp single
    {
      // Offsets per cell, then per thread within it: every cell's spheres keep their order.
      uint32_t at = 0;
      for (size_t c = 0; c < cells; ++c) {
        start_[c] = at;
        for (int u = 0; u < team; ++u) {
          uint32_t n = counts_[size_t(u) * cells + c];
          counts_[size_t(u) * cells + c] = at;
          at += n;
        }
      }
      start_[cells] = at;
    }
    for (size_t i = lo; i < hi; ++i)
      if (cell_of_[i] != kOff) order_[mine[cell_of_[i]]++] = uint32_t(i);
  }
  grid_.rmax = rmax;
  // The pixels any sphere can reach (the tests' slack included), in whole tiles, clamped.
  const int W = camera.width, H = camera.height;
  auto tile_lo = [](float p, int n) {
    return int(std::clamp(p - 1, 0.0f, float(n))) / kTileMax * kTileMax;
  };
  auto tile_hi = [](float p, int n) {
    return std::min(n, (int(std::clamp(p + 1, 0.0f, float(n))) / kTileMax + 1) * kTileMax);
  };
  covered_ = x_lo <= x_hi
                 ? Rect{tile_lo(x_lo, W), tile_lo(y_lo, H), tile_hi(x_hi, W), tile_hi(y_hi, H)}
                 : Rect{};
}

// One band's walk: slices front to back, in each the large spheres, then the columns whose
// rectangle (grown by the largest radius) meets the band and is not wholly behind the depth.
template <int kTile>
void OcclusionCuller::traverse(const Sphere* spheres, const Camera& camera, int band, int bands,
                               size_t bounds_from, const float* inner_radius) {
  const ViewMap view(camera);
  const Grid& g = grid_;
  const int W = camera.width, H = camera.height, rows = (H + kTileMax - 1) / kTileMax;
  Band<kTile> b{depth_.data(),
                front_.data(),
                ids_.data(),
                tile_far_.data(),
                W,
                H,
                (W + kTile - 1) / kTile,
                std::min(H, rows * band / bands * kTileMax),
                std::min(H, rows * (band + 1) / bands * kTileMax)};
  if (b.row_lo >= b.row_hi) return;
  // The band's own rows, filled by its own thread: the depths where spheres can reach (nothing
  // reads them elsewhere), the ids also where the last cull may have left some.
  const Rect& c = covered_;
  for (int y = std::max(b.row_lo, c.y0); y < std::min(b.row_hi, c.y1); ++y) {
    std::fill_n(depth_.begin() + size_t(y) * W + c.x0, c.x1 - c.x0, kInf);
    std::fill_n(front_.begin() + size_t(y) * W + c.x0, c.x1 - c.x0, kInf);
  }
  const Rect ids = c.with(stale_);
  for (int y = std::max(b.row_lo, ids.y0); y < std::min(b.row_hi, ids.y1); ++y)
    std::fill_n(ids_.begin() + size_t(y) * W + ids.x0, ids.x1 - ids.x0, 0u);
  std::fill(tile_far_.begin() + size_t(b.row_lo / kTile) * b.TW,
            tile_far_.begin() + size_t((b.row_hi + kTile - 1) / kTile) * b.TW, kInf);
  const float reach = g.rmax + kSlack;
  auto lo_edge = [&](int c) { return c == 0 ? -kInf : float(c * kColumn) - reach; };
  auto hi_edge = [&](int c, int n) { return c == n - 1 ? kInf : float((c + 1) * kColumn) + reach; };
  const size_t per_slice = size_t(g.columns_x) * g.columns_y + 1;
  size_t opened = 0;
  // A cell's spheres front to back, by their nearest point, so that fewer are drawn in vain;
  // spheres under 2 pixels (tiles of 4) cost less to draw in vain than to sort (measured both
  // ways: bench/RESULTS.md, "Numbers that were in comments").
  std::vector<std::pair<float, uint32_t>> near_first;  // (nearest depth, place in the cell)
  std::vector<std::array<float, 4>> mapped;            // the cell's spheres, ViewMap::map'ed
  auto open = [&](size_t c) {
    ++opened;
    const uint32_t first = start_[c], n = start_[c + 1] - first;
    near_first.resize(n);
    mapped.resize(n);
    for (uint32_t k = 0; k < n; ++k) {
      view.map(spheres[order_[first + k]], mapped[k].data());
      near_first[k] = {mapped[k][2] - mapped[k][3], k};
    }
    constexpr bool kSmallSpheres = kTile < kTileMax;  // plan_grid's choice for them
    if (!kSmallSpheres) std::sort(near_first.begin(), near_first.end());
    for (auto [near, k] : near_first) {
      const float* v = mapped[k].data();
      const uint32_t i = order_[first + k];
      if (i < bounds_from) {
        b.offer(v, v[3], i + 1);
      } else if (b.offer(v, inner_radius[i - bounds_from] * view.inv_pixel, 0)) {
        shown_[i / 64].fetch_or(uint64_t(1) << (i % 64), std::memory_order_relaxed);
      }
    }
  };
  // The columns that meet the band and are still open. A column whose cell fails may_show in
  // one slice fails it in every later slice (the depths only come nearer, each slice's nearest
  // depth is farther), so it is closed for the rest of the walk.
  struct Column {
    uint32_t at;  // cy * columns_x + cx
    int x0, x1, y0, y1;
  };
  std::vector<Column> columns;
  for (int cy = 0; cy < g.columns_y; ++cy) {
    const float ylo = lo_edge(cy), yhi = hi_edge(cy, g.columns_y);
    if (yhi < b.row_lo || ylo > b.row_hi - 1) continue;
    const int y0 = int(std::max(float(b.row_lo), std::ceil(ylo)));
    const int y1 = int(std::min(float(b.row_hi - 1), std::floor(yhi)));
    for (int cx = 0; cx < g.columns_x; ++cx) {
      const int x0 = int(std::max(0.0f, std::ceil(lo_edge(cx))));
      const int x1 = int(std::min(float(W - 1), std::floor(hi_edge(cx, g.columns_x))));
      if (y0 <= y1 && x0 <= x1)
        columns.push_back({uint32_t(cy * g.columns_x + cx), x0, x1, y0, y1});
    }
  }
  for (int k = 0; k < g.slices; ++k) {
    const size_t base = k * per_slice;
    if (start_[base + per_slice - 1] < start_[base + per_slice]) open(base + per_slice - 1);
    // Nearest depth of a sphere in this slice; the first slice also holds those nearer than
    // the sample's range. The margin covers the rounding of the slice index.
    const float near =
        k == 0 ? -kInf : g.depth0 + k * g.slice_depth * (1 - 1e-5f) - g.rmax - 4 * kSlack;
    size_t kept = 0;
    for (const Column& col : columns) {
      const size_t c = base + col.at;
      if (start_[c] < start_[c + 1]) {
        if (!b.may_show(col.x0, col.x1, col.y0, col.y1, near)) continue;  // closed
        open(c);
      }
      columns[kept++] = col;
    }
    columns.resize(kept);
  }
  mark_shown(std::max(b.row_lo, c.y0), std::min(b.row_hi, c.y1), size_t(W));
#pragma omp atomic
  cells_opened_ += opened;
}

// The spheres that hold a pixel of rows row_lo..row_hi - 1 (within the covered columns) are
// shown (a band's, after its walk).
void OcclusionCuller::mark_shown(int row_lo, int row_hi, size_t W) {
  uint32_t last = 0;
  for (int y = row_lo; y < row_hi; ++y)
    for (size_t p = y * W + covered_.x0; p < y * W + covered_.x1; ++p) {
      const uint32_t id = ids_[p];
      if (id == last || id == 0) continue;  // neighbouring pixels mostly show the same sphere
      last = id;
      shown_[(id - 1) / 64].fetch_or(uint64_t(1) << ((id - 1) % 64), std::memory_order_relaxed);
    }
}

void OcclusionCuller::collect(const Sphere* spheres, size_t count, std::vector<Sphere>& visible) {
  visible.clear();
  if (kept_index_.size() < count) kept_index_.resize(count);  // read only where written
  for (size_t w = 0; w < (count + 63) / 64; ++w)
    for (uint64_t bits = shown_[w].load(std::memory_order_relaxed); bits; bits &= bits - 1) {
      const size_t i = w * 64 + size_t(__builtin_ctzll(bits));
      kept_index_[i] = uint32_t(visible.size());
      visible.push_back(spheres[i]);
    }
}

void OcclusionCuller::cull(const Sphere* spheres, size_t count, const Camera& camera,
                           std::vector<Sphere>& visible, size_t bounds_from,
                           const float* inner_radius) {
  const int W = camera.width, H = camera.height;
  plan_grid(spheres, count, camera);
  bin(spheres, count, camera);
  cells_filled_ = 0;
  for (size_t c = 0; c + 1 < start_.size(); ++c) cells_filled_ += start_[c] < start_[c + 1];

  // Filled by the bands that own their rows.
  const size_t pixels = size_t(W) * H;
  depth_.resize(pixels);
  front_.resize(pixels);
  if (ids_.size() != pixels || W != width_) {
    ids_.resize(pixels);
    stale_ = Rect{0, 0, W, H}, width_ = W;
  }
  const int tile = grid_.tile, TW = (W + tile - 1) / tile, TH = (H + tile - 1) / tile;
  tile_far_.resize(size_t(TW) * TH);
  const size_t words = (count + 63) / 64;
  if (words > shown_words_) {
    shown_ = std::make_unique<std::atomic<uint64_t>[]>(words);
    shown_words_ = words;
  }
  for (size_t w = 0; w < words; ++w) shown_[w].store(0, std::memory_order_relaxed);
  // Each thread owns a band of whole tile rows, so the depths need no locks; a sphere is shown
  // if it holds a pixel of any band. A band of fewer than 4 tile rows would mostly repeat the
  // cells of its neighbours.
  const int bands = std::clamp(thread_budget(), 1, std::max(1, H / (4 * kTileMax)));
  cells_opened_ = 0;
#pragma omp parallel num_threads(bands)
  {
    // Bands follow the team that runs, which may be smaller than asked for.
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    if (tile == 4)
      traverse<4>(spheres, camera, t, team, bounds_from, inner_radius);
    else
      traverse<kTileMax>(spheres, camera, t, team, bounds_from, inner_radius);
  }
  collect(spheres, count, visible);
  // The ids from indices in `spheres` to indices in `visible` (0 outside the covered pixels).
  const Rect& c = covered_;
#pragma omp parallel for num_threads(bands) schedule(static)
  for (int y = c.y0; y < c.y1; ++y)
    for (size_t p = size_t(y) * W + c.x0; p < size_t(y) * W + c.x1; ++p)
      if (ids_[p]) ids_[p] = kept_index_[ids_[p] - 1] + 1;
  stale_ = c;
}

void OcclusionCuller::window_depths(const Camera& camera, double near, double far, int x0, int y0,
                                    int width, int height, std::vector<float>& out) const {
  // A front at depth e (pixels beyond the centre plane) lies e * pixel_size + distance from
  // the eye; orthographic window depth is linear in that distance.
  const float scale = float(camera.pixel_size / (far - near));
  const float offset = float((camera.distance - near) / (far - near));
  out.resize(size_t(width) * height);
#pragma omp parallel for num_threads(thread_budget()) schedule(static)
  for (int y = 0; y < height; ++y) {
    const size_t from = size_t(y0 + y) * camera.width + x0;
    float* row = out.data() + size_t(y) * width;
    for (int x = 0; x < width; ++x)
      row[x] = ids_[from + x] ? front_[from + x] * scale + offset : 1.0f;
  }
}

}  // namespace osao
