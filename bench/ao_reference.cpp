#include "ao_reference.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace osao {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kOffset = 1e-4;  // secondary rays start this far out along the normal
constexpr int kChunk = 16;        // candidates tested per step of the occlusion loop

uint64_t splitmix(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double uniform(uint64_t& state) {
  return double(splitmix(state) >> 11) * 0x1.0p-53;
}

bool usable(const Sphere& s) {
  return std::isfinite(s.x) && std::isfinite(s.y) && std::isfinite(s.z) &&
         std::isfinite(s.radius) && s.radius > 0;
}

// Sphere centres sorted into a uniform grid of cubic cells (compressed rows).
struct Grid {
  double lo[3] = {0, 0, 0};
  double cell = 1;
  long dims[3] = {1, 1, 1};
  std::vector<size_t> start;  // dims product + 1
  std::vector<double> x, y, z, r;

  void build(const std::vector<Sphere>& spheres, double cell_size) {
    double hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = std::numeric_limits<double>::max(), hi[a] = -lo[a];
    size_t n = 0;
    for (const Sphere& s : spheres) {
      if (!usable(s)) continue;
      const double p[3] = {s.x, s.y, s.z};
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
      ++n;
    }
    if (n == 0) {
      start.assign(2, 0);
      return;
    }
    // Keep the number of cells in proportion to the spheres (sparse scenes get bigger cells).
    cell = cell_size;
    const double limit = 8.0 * double(n) + 4096;
    for (;;) {
      double cells = 1;
      for (int a = 0; a < 3; ++a) {
        dims[a] = long((hi[a] - lo[a]) / cell) + 1;
        cells *= double(dims[a]);
      }
      if (cells <= limit) break;
      cell *= 1.25;
    }
    const size_t cells = size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]);
    start.assign(cells + 1, 0);
    std::vector<size_t> where(spheres.size(), cells);
    for (size_t i = 0; i < spheres.size(); ++i) {
      const Sphere& s = spheres[i];
      if (!usable(s)) continue;
      where[i] = index(cell_of(s.x, 0), cell_of(s.y, 1), cell_of(s.z, 2));
      ++start[where[i] + 1];
    }
    for (size_t c = 0; c < cells; ++c) start[c + 1] += start[c];
    x.resize(n), y.resize(n), z.resize(n), r.resize(n);
    std::vector<size_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < spheres.size(); ++i) {
      if (where[i] == cells) continue;
      size_t k = fill[where[i]]++;
      x[k] = spheres[i].x, y[k] = spheres[i].y, z[k] = spheres[i].z, r[k] = spheres[i].radius;
    }
  }
  long cell_of(double v, int a) const {
    long c = long(std::floor((v - lo[a]) / cell));
    return std::min(std::max(c, 0L), dims[a] - 1);
  }
  size_t index(long i, long j, long k) const {
    return (size_t(k) * size_t(dims[1]) + size_t(j)) * size_t(dims[0]) + size_t(i);
  }
  bool empty() const { return x.empty(); }
};

// Spheres binned by the screen tiles their discs overlap, each tile's list sorted front first.
struct ScreenBins {
  struct Entry {
    float u, v, d, r;  // centre along right, up and back from the camera centre; radius
  };
  int tile = 1, tiles_x = 1, tiles_y = 1;
  std::vector<size_t> start;
  std::vector<Entry> entries;
  std::vector<uint32_t> sphere;  // the sphere each entry came from

  void build(const std::vector<Sphere>& spheres, const Camera& cam, double max_radius) {
    const double ps = cam.pixel_size;
    const int W = cam.width, H = cam.height;
    tile = std::max(1, int(std::ceil(2 * max_radius / ps)));
    tiles_x = (W + tile - 1) / tile;
    tiles_y = (H + tile - 1) / tile;
    const size_t tiles = size_t(tiles_x) * size_t(tiles_y);
    start.assign(tiles + 1, 0);
    // Pixel ix looks at (ix - W/2) * ps along right; row jb from the bottom at (jb - H/2) * ps.
    auto footprint = [&](const Sphere& s, int range[4], Entry& e) {
      glm::dvec3 c = glm::dvec3(s.x, s.y, s.z) - cam.center;
      e = {float(glm::dot(c, cam.right)), float(glm::dot(c, cam.up)), float(glm::dot(c, cam.back)),
           s.radius};
      double px = glm::dot(c, cam.right) / ps + W / 2, py = glm::dot(c, cam.up) / ps + H / 2;
      double rp = s.radius / ps;
      double x0 = std::max(std::ceil(px - rp), 0.0), x1 = std::min(std::floor(px + rp), W - 1.0);
      double y0 = std::max(std::ceil(py - rp), 0.0), y1 = std::min(std::floor(py + rp), H - 1.0);
      if (!(x0 <= x1 && y0 <= y1)) return false;
      range[0] = int(x0) / tile, range[1] = int(x1) / tile;
      range[2] = int(y0) / tile, range[3] = int(y1) / tile;
      return true;
    };
    int range[4];
    Entry e;
    for (const Sphere& s : spheres) {
      if (!usable(s) || !footprint(s, range, e)) continue;
      for (int ty = range[2]; ty <= range[3]; ++ty)
        for (int tx = range[0]; tx <= range[1]; ++tx) ++start[size_t(ty) * tiles_x + tx + 1];
    }
    for (size_t t = 0; t < tiles; ++t) start[t + 1] += start[t];
    entries.resize(start[tiles]);
    sphere.resize(start[tiles]);
    std::vector<size_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < spheres.size(); ++i) {
      if (!usable(spheres[i]) || !footprint(spheres[i], range, e)) continue;
      for (int ty = range[2]; ty <= range[3]; ++ty)
        for (int tx = range[0]; tx <= range[1]; ++tx) {
          size_t k = fill[size_t(ty) * tiles_x + tx]++;
          entries[k] = e;
          sphere[k] = uint32_t(i);
        }
    }
    // Front first: by the depth of the sphere's nearest point, towards the camera first.
    std::vector<size_t> order;
#pragma omp parallel for schedule(dynamic) private(order)
    for (long t = 0; t < long(tiles); ++t) {
      size_t b = start[t], n = start[t + 1] - b;
      order.resize(n);
      for (size_t k = 0; k < n; ++k) order[k] = b + k;
      std::sort(order.begin(), order.end(), [&](size_t p, size_t q) {
        float fp = entries[p].d + entries[p].r, fq = entries[q].d + entries[q].r;
        return fp > fq || (fp == fq && sphere[p] < sphere[q]);
      });
      std::vector<Entry> e2(n);
      std::vector<uint32_t> s2(n);
      for (size_t k = 0; k < n; ++k) e2[k] = entries[order[k]], s2[k] = sphere[order[k]];
      std::copy(e2.begin(), e2.end(), entries.begin() + b);
      std::copy(s2.begin(), s2.end(), sphere.begin() + b);
    }
  }
};

// The spheres near one hit point, relative to the ray origin, padded to whole chunks.
struct Candidates {
  std::vector<float> x, y, z, c;  // centre - origin; |centre - origin|^2 - radius^2
  size_t n = 0;
  void clear() { n = 0; }
  void add(float dx, float dy, float dz, float c2) {
    if (n == x.size()) {
      size_t m = std::max<size_t>(2 * n, 256);
      x.resize(m), y.resize(m), z.resize(m), c.resize(m);
    }
    x[n] = dx, y[n] = dy, z[n] = dz, c[n] = c2;
    ++n;
  }
  void pad() {
    while (n % kChunk) add(0, 0, 0, 1);  // b = 0: never a hit
  }
};

// Spheres listed in every cell of a uniform grid that their bounding boxes overlap, so that a ray
// of unbounded length needs only the cells it passes (3-D DDA, Amanatides and Woo). Any hit
// ends the walk, wherever along the ray it lies.
// Whether the ray o + t d (unit d, t > 0) enters the sphere at (x, y, z) of radius r: one behind
// the origin, or holding it (the sphere the ray leaves), is not in its way.
inline bool ray_enters(const glm::dvec3& o, const glm::dvec3& d, double x, double y, double z,
                       double r) {
  const double ox = x - o.x, oy = y - o.y, oz = z - o.z;
  const double b = ox * d.x + oy * d.y + oz * d.z;
  const double c2 = ox * ox + oy * oy + oz * oz - r * r;
  return b > 0 && c2 > 0 && b * b >= c2;
}

// Visits the cells of a uniform grid (corner lo, edge cell, dims cells per axis) that the ray
// o + t d crosses, from o's cell on (3-D DDA); true as soon as `hit(k)` is for cell index k
// (x fastest), false once the ray leaves the grid.
template <class Hit>
bool cells_along(const double lo[3], double cell, const long dims[3], const glm::dvec3& o,
                 const glm::dvec3& d, Hit hit) {
  long c[3], step[3];
  double t_max[3], t_delta[3];
  for (int a = 0; a < 3; ++a) {
    const double g = (o[a] - lo[a]) / cell;
    c[a] = std::min(std::max(long(std::floor(g)), 0L), dims[a] - 1);
    if (d[a] > 0) {
      step[a] = 1, t_delta[a] = cell / d[a];
      t_max[a] = (double(c[a] + 1) - g) * cell / d[a];
    } else if (d[a] < 0) {
      step[a] = -1, t_delta[a] = -cell / d[a];
      t_max[a] = (g - double(c[a])) * cell / -d[a];
    } else {
      step[a] = 0, t_delta[a] = t_max[a] = std::numeric_limits<double>::infinity();
    }
  }
  for (;;) {
    if (hit((size_t(c[2]) * size_t(dims[1]) + size_t(c[1])) * size_t(dims[0]) + c[0])) return true;
    const int a =
        t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    c[a] += step[a];
    if (c[a] < 0 || c[a] >= dims[a]) return false;
    t_max[a] += t_delta[a];
  }
}

// The cell edge and counts of a grid over lo..hi for `items` of mean r^3 `mean_r3`: cells about
// a diameter wide (the cube root of the mean r^3), fewer where that would mean more than four
// cells per item (sparse scenes).
double grid_cells(const double lo[3], const double hi[3], double mean_r3, size_t items,
                  long dims[3]) {
  double cell = 2 * std::cbrt(mean_r3);
  for (;;) {
    double cells = 1;
    for (int a = 0; a < 3; ++a) {
      dims[a] = long((hi[a] - lo[a]) / cell) + 1;
      cells *= double(dims[a]);
    }
    if (cells <= 4.0 * double(items) + 4096) return cell;
    cell *= 1.2;
  }
}

class CoverGrid {
 public:
  void build(const std::vector<Sphere>& spheres) {
    double hi[3], volume_sum = 0;
    size_t n = 0;
    for (int a = 0; a < 3; ++a) lo_[a] = std::numeric_limits<double>::max(), hi[a] = -lo_[a];
    for (const Sphere& s : spheres) {
      if (!usable(s)) continue;
      const double p[3] = {s.x, s.y, s.z};
      for (int a = 0; a < 3; ++a)
        lo_[a] = std::min(lo_[a], p[a] - s.radius), hi[a] = std::max(hi[a], p[a] + s.radius);
      volume_sum += double(s.radius) * s.radius * s.radius;
      ++n;
    }
    if (n == 0) return;
    cell_ = grid_cells(lo_, hi, volume_sum / double(n), n, dims_);
    fill(spheres);
  }

  bool any_hit(const glm::dvec3& o, const glm::dvec3& d) const {
    if (items_.empty()) return false;
    return cells_along(lo_, cell_, dims_, o, d, [&](size_t k) {
      for (uint32_t q = start_[k]; q < start_[k + 1]; ++q) {
        const Item& s = items_[q];
        if (ray_enters(o, d, s.x, s.y, s.z, s.r)) return true;
      }
      return false;
    });
  }

 private:
  struct Item {
    float x, y, z, r;
  };
  template <class F>
  void for_cells(const Sphere& s, F f) const {
    long a0[3], a1[3];
    const double p[3] = {s.x, s.y, s.z};
    for (int a = 0; a < 3; ++a) {
      a0[a] = std::max(0L, long(std::floor((p[a] - s.radius - lo_[a]) / cell_)));
      a1[a] = std::min(dims_[a] - 1, long(std::floor((p[a] + s.radius - lo_[a]) / cell_)));
    }
    for (long k = a0[2]; k <= a1[2]; ++k)
      for (long j = a0[1]; j <= a1[1]; ++j)
        for (long i = a0[0]; i <= a1[0]; ++i)
          f((size_t(k) * size_t(dims_[1]) + size_t(j)) * size_t(dims_[0]) + size_t(i));
  }
  void fill(const std::vector<Sphere>& spheres) {
    const size_t cells = size_t(dims_[0]) * size_t(dims_[1]) * size_t(dims_[2]);
    start_.assign(cells + 1, 0);
    for (const Sphere& s : spheres)
      if (usable(s)) for_cells(s, [&](size_t k) { ++start_[k + 1]; });
    for (size_t k = 0; k < cells; ++k) start_[k + 1] += start_[k];
    if (start_[cells] > std::numeric_limits<uint32_t>::max() / 2)
      throw std::length_error("reference_sky: too many sphere-cell pairs for the grid");
    items_.resize(start_[cells]);
    std::vector<uint32_t> at(start_.begin(), start_.end() - 1);
    for (const Sphere& s : spheres)
      if (usable(s)) for_cells(s, [&](size_t k) { items_[at[k]++] = {s.x, s.y, s.z, s.radius}; });
  }

  double lo_[3] = {0, 0, 0}, cell_ = 1;
  long dims_[3] = {1, 1, 1};
  std::vector<uint32_t> start_;
  std::vector<Item> items_;
};

// The visible sphere surface at pixel p (rows from the top): false where nothing is hit.
bool visible_point(const ScreenBins& bins, const std::vector<Sphere>& spheres, const Camera& camera,
                   long p, double& depth, glm::dvec3& origin, glm::dvec3& normal) {
  const int W = camera.width, H = camera.height, ix = int(p % W), iy = int(p / W);
  const double ps = camera.pixel_size;
  const double u = (ix - W / 2) * ps, v = ((H - 1 - iy) - H / 2) * ps;
  // Primary visibility: the largest height along `back` of a sphere surface on the ray.
  const size_t t = size_t((H - 1 - iy) / bins.tile) * bins.tiles_x + size_t(ix / bins.tile);
  double best = -std::numeric_limits<double>::infinity();
  long hit = -1;
  for (size_t k = bins.start[t]; k < bins.start[t + 1]; ++k) {
    const ScreenBins::Entry& e = bins.entries[k];
    if (double(e.d) + e.r + 1e-3 <= best) break;  // slack for the entries' float rounding
    const Sphere& s = spheres[bins.sphere[k]];
    glm::dvec3 c = glm::dvec3(s.x, s.y, s.z) - camera.center;
    double du = glm::dot(c, camera.right) - u, dv = glm::dot(c, camera.up) - v;
    double l2 = double(s.radius) * s.radius - du * du - dv * dv;
    if (l2 < 0) continue;
    double h = glm::dot(c, camera.back) + std::sqrt(l2);
    if (h > best) best = h, hit = long(bins.sphere[k]);
  }
  if (hit < 0) return false;
  depth = -best;
  const Sphere& s = spheres[size_t(hit)];
  const glm::dvec3 x = camera.center + camera.right * u + camera.up * v + camera.back * best;
  normal = x - glm::dvec3(s.x, s.y, s.z);
  normal = glm::length(normal) > 0 ? glm::normalize(normal) : camera.back;
  origin = x + normal * kOffset;
  return true;
}

// Cosine-weighted directions around a normal: stratified in cos^2, golden-ratio steps in
// azimuth, with a per-pixel random jitter and rotation.
class Hemisphere {
 public:
  Hemisphere(const glm::dvec3& n, uint32_t seed, long pixel, int samples)
      : n_(n), samples_(samples) {
    state_ = (uint64_t(seed) << 32) ^ (uint64_t(pixel) * 0xD1B54A32D192ED03ull);
    splitmix(state_);
    rotation_ = uniform(state_);
    const double sign = std::copysign(1.0, n.z), a = -1.0 / (sign + n.z), b = n.x * n.y * a;
    tx_ = glm::dvec3(1 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    ty_ = glm::dvec3(b, sign + n.y * n.y * a, -n.y);
  }
  glm::dvec3 direction(int i) {
    double u1 = (i + uniform(state_)) / samples_;
    double u2 = rotation_ + i * 0.6180339887498949;
    u2 -= std::floor(u2);
    double sin_t = std::sqrt(u1), cos_t = std::sqrt(std::max(0.0, 1 - u1));
    double phi = 2 * kPi * u2;
    return tx_ * (sin_t * std::cos(phi)) + ty_ * (sin_t * std::sin(phi)) + n_ * cos_t;
  }

 private:
  glm::dvec3 n_, tx_, ty_;
  uint64_t state_;
  double rotation_;
  int samples_;
};

// The share of the cosine-weighted sky above o (unit normal n) that no blocker of `grid` hides,
// from `samples` rays of pixel p's stratified hemisphere.
template <class Blockers>
float open_sky(const Blockers& grid, const glm::dvec3& o, const glm::dvec3& n, uint32_t seed,
               long p, int samples) {
  Hemisphere sky(n, seed, p, samples);
  int occluded = 0;
  for (int i = 0; i < samples; ++i) occluded += grid.any_hit(o, sky.direction(i));
  return float(1.0 - double(occluded) / samples);
}

// Every sphere that may be hit within max_distance from o on the side the normal n faces.
void gather_candidates(const Grid& grid, const glm::dvec3& o, const glm::dvec3& n,
                       double max_distance, double reach, Candidates& cand) {
  cand.clear();
  long lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = grid.cell_of(o[a] - reach, a);
    hi[a] = grid.cell_of(o[a] + reach, a);
  }
  for (long k = lo[2]; k <= hi[2]; ++k)
    for (long j = lo[1]; j <= hi[1]; ++j)
      for (size_t q = grid.start[grid.index(lo[0], j, k)];
           q < grid.start[grid.index(hi[0], j, k) + 1]; ++q) {
        double dx = grid.x[q] - o.x, dy = grid.y[q] - o.y, dz = grid.z[q] - o.z;
        double r = grid.r[q], d2 = dx * dx + dy * dy + dz * dz;
        if (d2 > (max_distance + r) * (max_distance + r)) continue;
        if (d2 < r * r) continue;                           // contains the origin
        if (dx * n.x + dy * n.y + dz * n.z < -r) continue;  // wholly behind the tangent plane
        cand.add(float(dx), float(dy), float(dz), float(d2 - r * r));
      }
  cand.pad();
}

// True if the ray o + t d (0 < t <= maxd) hits a candidate.
bool candidates_block(const Candidates& cand, const glm::dvec3& d, float maxd) {
  const float ddx = float(d.x), ddy = float(d.y), ddz = float(d.z);
  for (size_t j0 = 0; j0 < cand.n; j0 += kChunk) {
    int any = 0;
    for (size_t j = j0; j < j0 + kChunk; ++j) {
      float bb = cand.x[j] * ddx + cand.y[j] * ddy + cand.z[j] * ddz;
      float disc = bb * bb - cand.c[j];
      float far = bb - maxd;
      any |= int(bb > 0) & int(disc >= 0) & (int(far <= 0) | int(disc >= far * far));
    }
    if (any) return true;
  }
  return false;
}

ReferenceAO empty_reference(const Camera& camera) {
  const size_t pixels = size_t(camera.width) * size_t(camera.height);
  ReferenceAO out;
  out.ambient.assign(pixels, std::numeric_limits<float>::quiet_NaN());
  out.depth.assign(pixels, std::numeric_limits<float>::infinity());
  return out;
}

void check_camera(const Camera& camera, int samples, const char* who) {
  if (camera.projection != Projection::orthographic)
    throw std::invalid_argument(std::string(who) + ": only orthographic cameras");
  if (samples < 1) throw std::invalid_argument(std::string(who) + ": samples must be >= 1");
  if (camera.width <= 0 || camera.height <= 0 || !(camera.pixel_size > 0))
    throw std::invalid_argument(std::string(who) + ": empty camera");
}

double largest_radius_of(const std::vector<Sphere>& spheres) {
  double r = 0;
  for (const Sphere& s : spheres)
    if (usable(s)) r = std::max(r, double(s.radius));
  return r;
}

double seconds_since(std::chrono::steady_clock::time_point begin) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
}

}  // namespace

ReferenceAO reference_ambient(const std::vector<Sphere>& spheres, const Camera& camera, int samples,
                              double max_distance, uint32_t seed,
                              const std::vector<Sphere>* occluders) {
  const std::vector<Sphere>& blockers = occluders ? *occluders : spheres;
  check_camera(camera, samples, "reference_ambient");
  if (!(max_distance >= 0) || !std::isfinite(max_distance))
    throw std::invalid_argument("reference_ambient: max_distance must be finite and >= 0");
  auto begin = std::chrono::steady_clock::now();
  ReferenceAO out = empty_reference(camera);
  const double max_radius = largest_radius_of(blockers);
  if (max_radius > 0) {
    const double reach = max_distance + max_radius;  // centres farther than this cannot occlude
    Grid grid;
    grid.build(blockers, std::max(2 * max_radius, reach / 3));
    ScreenBins bins;
    bins.build(spheres, camera, max_radius);
    const float maxd = float(max_distance);
    Candidates cand;
#pragma omp parallel for schedule(dynamic, 64) private(cand)
    for (long p = 0; p < long(out.ambient.size()); ++p) {
      double depth;
      glm::dvec3 o, n;
      if (!visible_point(bins, spheres, camera, p, depth, o, n)) continue;
      out.depth[p] = float(depth);
      gather_candidates(grid, o, n, max_distance, reach, cand);
      Hemisphere sky(n, seed, p, samples);
      int occluded = 0;
      for (int i = 0; i < samples; ++i) occluded += candidates_block(cand, sky.direction(i), maxd);
      out.ambient[p] = float(1.0 - double(occluded) / samples);
    }
  }
  out.seconds = seconds_since(begin);
  return out;
}

ReferenceAO reference_sky(const std::vector<Sphere>& spheres, const Camera& camera, int samples,
                          uint32_t seed, const std::vector<Sphere>* occluders) {
  const std::vector<Sphere>& blockers = occluders ? *occluders : spheres;
  check_camera(camera, samples, "reference_sky");
  auto begin = std::chrono::steady_clock::now();
  ReferenceAO out = empty_reference(camera);
  const double max_radius = largest_radius_of(blockers);
  if (max_radius > 0) {
    CoverGrid grid;
    grid.build(blockers);
    ScreenBins bins;
    bins.build(spheres, camera, largest_radius_of(spheres));
#pragma omp parallel for schedule(dynamic, 64)
    for (long p = 0; p < long(out.ambient.size()); ++p) {
      double depth;
      glm::dvec3 o, n;
      if (!visible_point(bins, spheres, camera, p, depth, o, n)) continue;
      out.depth[p] = float(depth);
      out.ambient[p] = open_sky(grid, o, n, seed, p, samples);
    }
  }
  out.seconds = seconds_since(begin);
  return out;
}

namespace {

// A half bond as a capped cylinder: base p, unit axis a, length len, radius r.
struct Cylinder {
  glm::dvec3 p, a;
  double len = 0, r = 0;
};

std::vector<Cylinder> cylinders_of(const BondSet& bonds) {
  std::vector<Cylinder> out;
  for (const Bond& h : bonds.halves) {
    if (h.atom >= bonds.atoms.size() || !(h.radius > 0)) continue;
    const Sphere& s = bonds.atoms[h.atom];
    Cylinder c;
    c.p = glm::dvec3(s.x, s.y, s.z);
    glm::dvec3 d = glm::dvec3(h.end[0], h.end[1], h.end[2]) - c.p;
    c.len = glm::length(d);
    if (!(c.len > 0) || !std::isfinite(c.len)) continue;
    c.a = d / c.len, c.r = h.radius;
    out.push_back(c);
  }
  return out;
}

// The interval [t0, t1] of o + t d inside the cylinder; false where the ray misses it.
bool cylinder_interval(const Cylinder& c, const glm::dvec3& o, const glm::dvec3& d, double& t0,
                       double& t1, bool& cap) {
  const glm::dvec3 w = o - c.p;
  const double wa = glm::dot(w, c.a), da = glm::dot(d, c.a);
  const glm::dvec3 wp = w - wa * c.a, dp = d - da * c.a;
  const double A = glm::dot(dp, dp), B = glm::dot(wp, dp), C = glm::dot(wp, wp) - c.r * c.r;
  double s0, s1;  // inside the infinite cylinder
  if (A < 1e-14) {
    if (C > 0) return false;
    s0 = -std::numeric_limits<double>::infinity(), s1 = -s0;
  } else {
    const double disc = B * B - A * C;
    if (disc < 0) return false;
    const double q = std::sqrt(disc);
    s0 = (-B - q) / A, s1 = (-B + q) / A;
  }
  double c0, c1;  // between the caps
  if (std::abs(da) < 1e-14) {
    if (wa < 0 || wa > c.len) return false;
    c0 = -std::numeric_limits<double>::infinity(), c1 = -c0;
  } else {
    c0 = -wa / da, c1 = (c.len - wa) / da;
    if (c0 > c1) std::swap(c0, c1);
  }
  t0 = std::max(s0, c0), t1 = std::min(s1, c1);
  cap = c0 > s0;
  return t0 <= t1;
}

// Spheres and cylinders listed in the grid cells their bounding boxes overlap (as CoverGrid).
class BondedGrid {
 public:
  void build(const std::vector<Sphere>& spheres, const std::vector<Cylinder>& cyl) {
    double hi[3], volume_sum = 0;
    size_t n = 0;
    for (int a = 0; a < 3; ++a) lo_[a] = std::numeric_limits<double>::max(), hi[a] = -lo_[a];
    auto grow = [&](const double b0[3], const double b1[3]) {
      for (int a = 0; a < 3; ++a) lo_[a] = std::min(lo_[a], b0[a]), hi[a] = std::max(hi[a], b1[a]);
    };
    for (const Sphere& s : spheres) {
      if (!usable(s)) continue;
      double b0[3], b1[3];
      box_of(s, b0, b1);
      grow(b0, b1);
      volume_sum += double(s.radius) * s.radius * s.radius;
      ++n;
    }
    for (const Cylinder& c : cyl) {
      double b0[3], b1[3];
      box_of(c, b0, b1);
      grow(b0, b1);
    }
    if (n == 0) return;
    cell_ = grid_cells(lo_, hi, volume_sum / double(n), n + cyl.size(), dims_);
    const size_t cells = size_t(dims_[0]) * size_t(dims_[1]) * size_t(dims_[2]);
    fill(spheres, cells, start_, items_);
    fill(cyl, cells, cstart_, cyl_);
  }

  bool any_hit(const glm::dvec3& o, const glm::dvec3& d) const {
    if (items_.empty()) return false;
    return cells_along(lo_, cell_, dims_, o, d, [&](size_t k) {
      for (uint32_t q = start_[k]; q < start_[k + 1]; ++q) {
        const Sphere& s = items_[q];
        if (ray_enters(o, d, s.x, s.y, s.z, s.radius)) return true;
      }
      for (uint32_t q = cstart_[k]; q < cstart_[k + 1]; ++q) {
        double t0, t1;
        bool cap;
        // t0 < 0 < t1: the origin is inside (its own half, under the surface it leaves)
        if (cylinder_interval(cyl_[q], o, d, t0, t1, cap) && t0 > 0) return true;
      }
      return false;
    });
  }

 private:
  static void box_of(const Sphere& s, double b0[3], double b1[3]) {
    const double p[3] = {s.x, s.y, s.z};
    for (int a = 0; a < 3; ++a) b0[a] = p[a] - s.radius, b1[a] = p[a] + s.radius;
  }
  static void box_of(const Cylinder& c, double b0[3], double b1[3]) {
    for (int a = 0; a < 3; ++a) {
      const double e = c.p[a] + c.len * c.a[a];
      b0[a] = std::min(c.p[a], e) - c.r, b1[a] = std::max(c.p[a], e) + c.r;
    }
  }
  template <class T>
  void fill(const std::vector<T>& items, size_t cells, std::vector<uint32_t>& start,
            std::vector<T>& out) const {
    auto each = [&](const T& it, auto f) {
      double b0[3], b1[3];
      box_of(it, b0, b1);
      long a0[3], a1[3];
      for (int a = 0; a < 3; ++a) {
        a0[a] = std::max(0L, long(std::floor((b0[a] - lo_[a]) / cell_)));
        a1[a] = std::min(dims_[a] - 1, long(std::floor((b1[a] - lo_[a]) / cell_)));
      }
      for (long k = a0[2]; k <= a1[2]; ++k)
        for (long j = a0[1]; j <= a1[1]; ++j)
          for (long i = a0[0]; i <= a1[0]; ++i)
            f((size_t(k) * size_t(dims_[1]) + size_t(j)) * size_t(dims_[0]) + size_t(i));
    };
    start.assign(cells + 1, 0);
    for (const T& it : items) each(it, [&](size_t k) { ++start[k + 1]; });
    for (size_t k = 0; k < cells; ++k) start[k + 1] += start[k];
    out.resize(start[cells]);
    std::vector<uint32_t> at(start.begin(), start.end() - 1);
    for (const T& it : items) each(it, [&](size_t k) { out[at[k]++] = it; });
  }

  double lo_[3] = {0, 0, 0}, cell_ = 1;
  long dims_[3] = {1, 1, 1};
  std::vector<uint32_t> start_, cstart_;
  std::vector<Sphere> items_;
  std::vector<Cylinder> cyl_;
};

}  // namespace

ReferenceAO reference_sky_bonded(const std::vector<Sphere>& spheres, const BondSet& bonds,
                                 const Camera& camera, int samples, uint32_t seed) {
  check_camera(camera, samples, "reference_sky_bonded");
  auto begin = std::chrono::steady_clock::now();
  ReferenceAO out = empty_reference(camera);
  std::vector<Sphere> drawn;
  for (const Sphere& s : spheres)
    if (usable(s)) drawn.push_back(s);
  if (drawn.empty()) return out;
  const std::vector<Cylinder> cyl = cylinders_of(bonds);
  BondedGrid grid;
  grid.build(drawn, cyl);
  ScreenBins bins;
  bins.build(drawn, camera, largest_radius_of(drawn));
  // The cylinders binned by the screen tiles of their bounding boxes.
  const double ps = camera.pixel_size;
  const int W = camera.width, H = camera.height, tile = 16;
  const int tx = (W + tile - 1) / tile, ty = (H + tile - 1) / tile;
  std::vector<std::vector<uint32_t>> tiles(size_t(tx) * size_t(ty));
  for (size_t i = 0; i < cyl.size(); ++i) {
    const Cylinder& c = cyl[i];
    const glm::dvec3 e = c.p + c.len * c.a;
    double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
    for (const glm::dvec3& x : {c.p, e}) {
      const double u = glm::dot(x - camera.center, camera.right) / ps + W / 2;
      const double v = glm::dot(x - camera.center, camera.up) / ps + H / 2;
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
    }
    const double rp = c.r / ps + 1;
    const int x0 = std::max(0, int(std::floor(u0 - rp))) / tile;
    const int x1 = std::min(W - 1, int(std::ceil(u1 + rp))) / tile;
    const int y0 = std::max(0, int(std::floor(v0 - rp))) / tile;
    const int y1 = std::min(H - 1, int(std::ceil(v1 + rp))) / tile;
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) tiles[size_t(y) * tx + x].push_back(uint32_t(i));
  }
#pragma omp parallel for schedule(dynamic, 64)
  for (long p = 0; p < long(out.ambient.size()); ++p) {
    double depth = std::numeric_limits<double>::infinity();
    glm::dvec3 o, n;
    bool seen = visible_point(bins, drawn, camera, p, depth, o, n);
    // The cylinders on the pixel's ray: a ray down -back from far above the picture.
    const int ix = int(p % W), iy = int(p / W), jb = H - 1 - iy;
    const double u = (ix - W / 2) * ps, v = (jb - H / 2) * ps, top = 1e5;
    const glm::dvec3 from = camera.center + camera.right * u + camera.up * v + camera.back * top;
    for (uint32_t i : tiles[size_t(jb / tile) * tx + size_t(ix / tile)]) {
      double t0, t1;
      bool cap;
      if (!cylinder_interval(cyl[i], from, -camera.back, t0, t1, cap)) continue;
      const double d = t0 - top;  // depth as visible_point's: -height along back
      if (seen && d >= depth) continue;
      const Cylinder& c = cyl[i];
      const glm::dvec3 x = from - camera.back * t0;
      glm::dvec3 nn;
      if (cap) {
        nn = glm::dot(x - c.p, c.a) > 0.5 * c.len ? c.a : -c.a;
      } else {
        const glm::dvec3 w = x - c.p;
        nn = w - glm::dot(w, c.a) * c.a;
      }
      nn = glm::length(nn) > 0 ? glm::normalize(nn) : camera.back;
      if (glm::dot(nn, camera.back) < 0) nn = -nn;
      depth = d, n = nn, o = x + nn * kOffset, seen = true;
    }
    if (!seen) continue;
    out.depth[p] = float(depth);
    out.ambient[p] = open_sky(grid, o, n, seed, p, samples);
  }
  out.seconds = seconds_since(begin);
  return out;
}

namespace {

template <class F>
void both_finite(const std::vector<float>& a, const std::vector<float>& b, F f) {
  if (a.size() != b.size()) throw std::invalid_argument("images differ in size");
  for (size_t i = 0; i < a.size(); ++i)
    if (std::isfinite(a[i]) && std::isfinite(b[i])) f(double(a[i]), double(b[i]));
}

}  // namespace

double pearson(const std::vector<float>& a, const std::vector<float>& b) {
  double n = 0, sa = 0, sb = 0;
  both_finite(a, b, [&](double x, double y) { n += 1, sa += x, sb += y; });
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  const double ma = sa / n, mb = sb / n;
  double saa = 0, sbb = 0, sab = 0;
  both_finite(a, b, [&](double x, double y) {
    saa += (x - ma) * (x - ma), sbb += (y - mb) * (y - mb), sab += (x - ma) * (y - mb);
  });
  if (!(saa > 0 && sbb > 0)) return std::numeric_limits<double>::quiet_NaN();
  return sab / std::sqrt(saa * sbb);
}

double mean_abs_error(const std::vector<float>& a, const std::vector<float>& b) {
  double n = 0, s = 0;
  both_finite(a, b, [&](double x, double y) { n += 1, s += std::abs(x - y); });
  return n > 0 ? s / n : std::numeric_limits<double>::quiet_NaN();
}

std::vector<Sphere> with_periodic_images(const std::vector<Sphere>& spheres, const Box& box,
                                         double reach) {
  std::vector<Sphere> out = spheres;
  // One axis at a time: images made for x are imaged again across y and z, covering edges and
  // corners.
  for (int a = 0; a < 3; ++a) {
    if (!box.periodic[a]) continue;
    const double lo = box.lo[a], hi = box.hi[a], len = hi - lo;
    if (!(len > 0)) continue;
    const size_t n = out.size();
    for (size_t i = 0; i < n; ++i) {
      Sphere s = out[i];
      float* c = a == 0 ? &s.x : a == 1 ? &s.y : &s.z;
      const double v = *c;
      if (v - lo < reach) {
        *c = float(v + len);
        out.push_back(s);
      }
      if (hi - v < reach) {
        *c = float(v - len);
        out.push_back(s);
      }
    }
  }
  return out;
}

}  // namespace osao
