#include "particles.h"

#include "huge_pages.h"
#include "splat_kernel.h"
#include "threads.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <optional>
#include <tuple>

namespace osao {

namespace {

template <typename T>
inline double load(const void* base, size_t stride, size_t i) {
  return double(*reinterpret_cast<const T*>(static_cast<const char*>(base) + i * stride));
}

// Where particles may be, given the box. They are drawn where the simulation has them: a little
// outside is common between LAMMPS reneighborings, and an atom just below a periodic face belongs
// below it, not on the far side. Beyond a side by more than the longest edge, a particle on a
// periodic axis is wrapped back (unwrapped coordinates of a dump), one on a fixed axis is skipped.
struct Placement {
  bool box = false;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0}, edge[3] = {0, 0, 0};
  bool periodic[3] = {false, false, false};
  double margin = 0;
  double max_radius;
  const std::vector<Slice>* slices = nullptr;  // Appearance::slices
  // The cell: its origin, edge lengths and tilt (a = (lx 0 0), b = (xy ly 0), c = (xz yz lz)).
  double origin[3] = {0, 0, 0}, cell[3] = {0, 0, 0}, tilt[3] = {0, 0, 0};

  Placement(const Box* b, const std::vector<Slice>& s)
      : max_radius(largest_radius(b)), slices(s.empty() ? nullptr : &s) {
    if (!b || b->empty()) return;
    box = true;
    for (int a = 0; a < 3; ++a) {
      lo[a] = b->lo[a], hi[a] = b->hi[a], edge[a] = b->hi[a] - b->lo[a];
      periodic[a] = b->periodic[a] && edge[a] > 0;
      margin = std::max(margin, edge[a]);
      tilt[a] = b->tilt[a];
    }
    // The box holds the cell's bounds: its origin and edges lie inside them by the tilts.
    const double xy = tilt[0], xz = tilt[1], yz = tilt[2];
    const double x_low = std::min({0.0, xy, xz, xy + xz}), y_low = std::min(0.0, yz);
    origin[0] = lo[0] - x_low, origin[1] = lo[1] - y_low, origin[2] = lo[2];
    cell[0] = edge[0] - (std::max({0.0, xy, xz, xy + xz}) - x_low);
    cell[1] = edge[1] - (std::max(0.0, yz) - y_low);
    cell[2] = edge[2];
  }

  // False if v lies too far beyond a fixed side; wraps it when too far beyond a periodic one.
  // The z of a triclinic cell too (its third vector's z is the box's), not its x and y.
  bool place(double& v, int a) const {
    if (v >= lo[a] - margin && v <= hi[a] + margin) return true;
    if (periodic[a]) {
      double d = std::fmod(v - lo[a], edge[a]);  // exact, even far from the box
      if (d < 0) d += edge[a];
      v = lo[a] + d;
      return true;
    }
    return false;
  }

  // The point, as place() per axis; in a triclinic cell by its fractional coordinates along c,
  // b and a (each later vector has no part along the earlier's axis): one too far beyond a
  // periodic side is taken back by whole cell vectors into the cell, as LAMMPS wraps it (by the
  // bounding box's edges axis by axis it landed where no image of it lies: unwrapped ASE or
  // OpenMM positions in a tilted water box).
  bool place(double& x, double& y, double& z) const {
    if (tilt[0] == 0 && tilt[1] == 0 && tilt[2] == 0)
      return place(x, 0) && place(y, 1) && place(z, 2);
    // Beyond a side along axis a by more than `margin`: f, the fraction along the cell's edge.
    auto far = [&](double f, int a) {
      return f * cell[a] < -margin || f * cell[a] > cell[a] + margin;
    };
    auto take_back = [&](double f, int a) {
      if (!periodic[a]) return false;  // cells checked positive above
      const double k = std::floor(f);
      if (a == 2) z -= k * cell[2], y -= k * tilt[2], x -= k * tilt[1];
      if (a == 1) y -= k * cell[1], x -= k * tilt[0];
      if (a == 0) x -= k * cell[0];
      return true;
    };
    if (!(cell[0] > 0 && cell[1] > 0 && cell[2] > 0))
      return place(x, 0) && place(y, 1) && place(z, 2);
    const double fz = (z - origin[2]) / cell[2];
    if (far(fz, 2) && !take_back(fz, 2)) return false;
    const double gz = (z - origin[2]) / cell[2];
    const double fy = (y - origin[1] - gz * tilt[2]) / cell[1];
    if (far(fy, 1) && !take_back(fy, 1)) return false;
    const double gy = (y - origin[1] - gz * tilt[2]) / cell[1];
    const double fx = (x - origin[0] - gy * tilt[0] - gz * tilt[1]) / cell[0];
    if (far(fx, 0) && !take_back(fx, 0)) return false;
    return true;
  }

  // Whether every slice keeps a particle at its centre, taken into the cell on periodic axes:
  // an atom and each of its periodic images (a ghost another rank holds for a bond) alike.
  bool sliced_in(double x, double y, double z) const {
    if (!slices) return true;
    if (box) {
      double d[3] = {x - origin[0], y - origin[1], z - origin[2]};
      if (periodic[2] && cell[2] > 0) {
        const double k = std::floor(d[2] / cell[2]);
        d[2] -= k * cell[2], d[1] -= k * tilt[2], d[0] -= k * tilt[1];
      }
      if (periodic[1] && cell[1] > 0) {
        const double k = std::floor(d[1] / cell[1]);
        d[1] -= k * cell[1], d[0] -= k * tilt[0];
      }
      if (periodic[0] && cell[0] > 0) d[0] -= std::floor(d[0] / cell[0]) * cell[0];
      x = origin[0] + d[0], y = origin[1] + d[1], z = origin[2] + d[2];
    }
    for (const Slice& s : *slices)
      if (!s.keeps(x, y, z)) return false;
    return true;
  }
};

// Colour from the scalar: a 256-entry table over [min, max], in halves so that no difference
// overflows (a range of -1e308 .. 1e308); all one value (scale 0) takes the map's middle. A value
// that is NaN or infinite is no value: colormap_no_value, never a colour of the map, which it
// would fake.
struct ScalarColors {
  std::vector<uint32_t> table;
  double min = 0, scale = 0;  // 512 / (max - min), as 256 / (max / 2 - min / 2), for v / 2
  uint32_t none = 0;
  uint32_t of(double v) const {
    if (!std::isfinite(v)) return none;
    const double t = scale > 0 ? (0.5 * v - 0.5 * min) * scale : 128;
    return table[t > 0 ? int(std::min(t, 255.0)) : 0];
  }
};

// After pack's threads: closes the gaps left by skipped particles, range by range in order (no
// range's destination reaches past its own start, so nothing is overwritten before it is
// moved), and merges the threads' bounds and counts.
Bounds merge_ranges(std::vector<Sphere>& out, size_t count, int team,
                    const std::vector<size_t>& kept, const std::vector<Bounds>& bounds,
                    const std::vector<PackCounts>& left_out, PackCounts& counts) {
  size_t packed = 0;
  for (int k = 0; k < team; ++k) {
    const size_t begin = count * k / team, n = kept[k + 1];
    if (packed != begin) std::memmove(out.data() + packed, out.data() + begin, n * sizeof(Sphere));
    packed += n;
  }
  out.resize(packed);
  counts.drawn = packed;
  Bounds all;
  for (const auto& b : bounds) all.add(b);
  for (const auto& n : left_out) {
    counts.nonfinite += n.nonfinite, counts.radius += n.radius, counts.outside += n.outside;
    counts.unknown_type += n.unknown_type, counts.transparent += n.transparent;
    counts.no_value += n.no_value;
  }
  return all;
}

// Whether particle i has a shape (not three zeros): an ellipsoid, which pack_spheres leaves to
// pack_ellipsoids. NaN semi-axes count as a shape, so that pack_ellipsoids reports them.
template <typename T>
inline bool has_shape(const ParticleView& p, size_t i) {
  const char* at = static_cast<const char*>(p.shape) + i * p.shape_stride;
  const T* s = reinterpret_cast<const T*>(at);
  return !(s[0] == 0 && s[1] == 0 && s[2] == 0) && !(s[0] == s[1] && s[1] == s[2]);
}

// The radius of a particle whose three semi-axes are one (the Gay-Berne decks' LJ spheres,
// shape 1 1 1): a sphere, drawn as one (see-through at its opacity, in the contact term), not
// as an ellipsoid, which is opaque; 0 where it has no such shape.
template <typename T>
inline double round_shape(const ParticleView& p, size_t i) {
  if (!p.shape) return 0;
  const T* s = reinterpret_cast<const T*>(static_cast<const char*>(p.shape) + i * p.shape_stride);
  return s[0] != 0 && s[0] == s[1] && s[1] == s[2] ? double(s[0]) : 0;
}

// Particle i's colour `rgb` with its opacity: its own (ParticleView::opacity) where given and not
// negative, else its type's (the alpha of `type_rgba`, make_looks'). Alpha 0: not drawn.
inline uint32_t with_opacity(const ParticleView& p, size_t i, uint32_t rgb, uint32_t type_rgba) {
  uint32_t alpha = type_rgba >> 24;
  if (p.opacity) {
    const float v = *reinterpret_cast<const float*>(reinterpret_cast<const char*>(p.opacity) +
                                                    i * p.opacity_stride);
    if (v >= 0) alpha = v >= 1 ? 255 : uint32_t(v * 255 + 0.5f);
  }
  return (rgb & 0xffffffu) | alpha << 24;
}

// Particle i's z where pack_spheres draws it, or NaN where it would leave the particle out.
template <typename T>
double placed_z(const ParticleView& p, const Placement& place, size_t i) {
  double z = load<T>(p.z, p.position_stride, i);
  if (!(std::abs(z) < 1e30) || (place.box && !place.place(z, 2))) return NAN;
  return z;
}

// Particle i as pack_spheres draws it into `s`, with its placed centre and radius in double
// (c: x y z r); false, with `n` told why, when it is left out.
template <typename T>
inline bool sphere_of(const ParticleView& p, size_t i, const std::vector<uint32_t>& color,
                      const std::vector<float>& radius, const ScalarColors* by_scalar,
                      const Placement& place, Sphere& s, double c[4], PackCounts& n) {
  const int32_t ntypes = int32_t(color.size());
  double x = load<T>(p.x, p.position_stride, i), y = load<T>(p.y, p.position_stride, i),
         z = load<T>(p.z, p.position_stride, i);
  int32_t type = p.type ? *reinterpret_cast<const int32_t*>(reinterpret_cast<const char*>(p.type) +
                                                            i * p.type_stride)
                        : 1;
  int32_t slot = type >= 1 && type < ntypes ? type : 0;
  const double round = round_shape<T>(p, i);
  const bool own = p.radius || round != 0;  // a particle's own size, not its type's
  double r = round != 0 ? round : p.radius ? load<T>(p.radius, p.radius_stride, i) : radius[slot];
  // Finite and within float range (the GPU and the splat work in float).
  constexpr double kMax = 1e30;
  if (!(std::abs(x) < kMax && std::abs(y) < kMax && std::abs(z) < kMax)) {
    ++n.nonfinite;
    return false;
  }
  // A particle's own radius larger than the box is a unit or column mistake. A type's, the
  // deck's, may be larger than a box shrink-wrapped about a molecule's centres; ten times the
  // box is still a mistake (element sizes in Angstrom under `units si`: one sphere hid the rest).
  if (!(r > 0 && r <= (own ? 1 : kTypeRadiusOverBox) * place.max_radius)) {  // NaN fails too
    ++n.radius;
    return false;
  }
  if (place.box && !place.place(x, y, z)) {
    ++n.outside;
    return false;
  }
  if (!place.sliced_in(x, y, z)) return false;  // as if masked
  // A ghost (i >= count, pack_bonds) has no scalar: its colour is its own rank's to draw.
  const bool by_value = by_scalar && i < p.count;
  const double value = by_value ? load<T>(p.scalar, p.scalar_stride, i) : 0.0;
  const uint32_t rgba =
      with_opacity(p, i, by_value ? by_scalar->of(value) : color[slot], color[slot]);
  if (rgba >> 24 == 0) return false;  // fully transparent: not drawn, as if masked
  n.unknown_type += slot == 0 && p.type;
  n.no_value += by_value && !std::isfinite(value);
  s = Sphere{float(x), float(y), float(z), float(r), rgba};
  c[0] = x, c[1] = y, c[2] = z, c[3] = r;
  return true;
}

template <typename T, bool kSplat>
Bounds pack(const ParticleView& p, const std::vector<uint32_t>& color,
            const std::vector<float>& radius, const ScalarColors* by_scalar,
            std::vector<Sphere>& out, DensityVolume* volume, float g, SplatScratch& scratch,
            const Placement& placement, PackCounts& counts) {
  const int nthreads = std::max(1, std::min<int>(thread_budget(), int(p.count / 4096) + 1));
  std::vector<Bounds> bounds(nthreads);
  std::vector<PackCounts> left_out(nthreads);
  std::vector<size_t> kept(nthreads + 1, 0);
  resize_on_huge_pages(out, p.count);

  std::optional<Splatter> splat;
  if (kSplat) splat_bins(volume, g, nthreads, scratch, splat);
  // The team may be smaller than asked for (OMP_DYNAMIC, a call from inside a parallel region):
  // ranges follow the team that runs.
  int team = 1;
  RegionFailure failure;  // bins that cannot grow
#pragma omp parallel num_threads(nthreads)
  {
    const int t = omp_get_thread_num();
#pragma omp single
    failure.run([&] {
      team = omp_get_num_threads();
      if (kSplat)
        plan_layers(
            *splat, p.count, team, [&](size_t i) { return placed_z<T>(p, placement, i); }, scratch);
    });
    std::optional<ThreadSplat> splatting;
    failure.run([&] {
      // A private copy: stores into the grid cannot alias it, so its fields stay in registers.
      const Splatter splatter = kSplat ? *splat : Splatter();
      const Placement place = placement;
      const size_t begin = p.count * t / team, end = p.count * (t + 1) / team;
      if (kSplat) splatting.emplace(splatter, scratch, volume->density.data(), t, team);
      size_t w = begin, splatted = begin;
      Bounds b;
      PackCounts n;
      for (size_t i = begin; i < end; ++i) {
        if (p.mask && !p.mask[i * p.mask_stride]) continue;
        if (p.shape && has_shape<T>(p, i)) continue;
        double c[4];
        if (!sphere_of<T>(p, i, color, radius, by_scalar, place, out[w], c, n)) continue;
        n.transparent += out[w].rgba >> 24 != 255;
        ++w;
        b.add(c[0], c[1], c[2], c[3]);
        // Splatted in blocks, from the spheres as drawn, while they are in the cache.
        if (kSplat && w - splatted == kBlock)
          splatting->add(splatter, out.data() + splatted, kBlock), splatted = w;
      }
      // data() + w, not &out[w]: without particles there is no element to take the address of.
      if (kSplat) splatting->add(splatter, out.data() + splatted, w - splatted);
      bounds[t] = b;
      left_out[t] = n;
      kept[t + 1] = w - begin;
    });
#pragma omp barrier
    failure.run([&] {
      const Splatter splatter = kSplat ? *splat : Splatter();
      if (kSplat) splatting->finish(splatter);
    });
  }
  failure.rethrow();
  return merge_ranges(out, p.count, team, kept, bounds, left_out, counts);
}

}  // namespace

double largest_radius(const Box* box) {
  // A particle's own radius larger than the whole box is a unit or column mistake; 1e30 keeps
  // floats finite.
  constexpr double kFloatRange = 1e30;
  if (!box || box->empty()) return kFloatRange;
  auto e = box->extent();
  return std::min(std::max({e[0], e[1], e[2]}), kFloatRange);
}

namespace {

// How each type looks, as lookup tables (slot 0 serves types outside them), and the scalar's
// colours when colouring by it.
struct Looks {
  std::vector<uint32_t> color;
  std::vector<float> radius;
  ScalarColors scalar_colors;
  const ScalarColors* by_scalar = nullptr;
};

void make_looks(const ParticleView& p, const Appearance& a, Looks& looks) {
  std::vector<uint32_t>& color = looks.color;
  std::vector<float>& radius = looks.radius;
  size_t ntypes = std::max(a.type_color.size(), a.type_radius.size());
  // Every type up to 1000 gets its palette colour; types beyond (or below 1) get grey.
  ntypes = std::max<size_t>(ntypes, 1001);
  color.resize(ntypes);
  radius.resize(ntypes);
  for (size_t t = 0; t < ntypes; ++t) {
    Rgb c = t < a.type_color.size() && a.type_color[t][0] >= 0 ? a.type_color[t]
                                                               : default_type_color(int(t));
    color[t] =
        pack_rgba(c[0], c[1], c[2],
                  t < a.type_opacity.size() && a.type_opacity[t] >= 0 ? a.type_opacity[t] : 1.0f);
    radius[t] =
        t < a.type_radius.size() && a.type_radius[t] > 0 ? a.type_radius[t] : a.default_radius;
  }
  Rgb fallback = {0.7f, 0.7f, 0.7f};  // types beyond the table
  color[0] = pack_rgba(fallback[0], fallback[1], fallback[2]);
  radius[0] = a.default_radius;
  ScalarColors& scalar_colors = looks.scalar_colors;
  if (a.color_by_scalar && p.scalar) {
    for (int k = 0; k < 256; ++k) {
      Rgb c = colormap_color(a.colormap, k / 255.0f);
      scalar_colors.table.push_back(pack_rgba(c[0], c[1], c[2]));
    }
    scalar_colors.min = a.scalar_min;
    scalar_colors.scale = a.scalar_max > a.scalar_min
                              ? std::min(256 / (0.5 * a.scalar_max - 0.5 * a.scalar_min), 1e300)
                              : 0;
    const Rgb none = colormap_no_value(a.colormap).rgb;
    scalar_colors.none = pack_rgba(none[0], none[1], none[2]);
    looks.by_scalar = &scalar_colors;
  }
}

// The ellipsoid of particle i, or false (and `counts` told why) when it is left out.
template <typename T>
bool ellipsoid_of(const ParticleView& p, size_t i, const Looks& looks, const Placement& place,
                  Ellipsoid& e, double c[3], PackCounts& counts) {
  c[0] = load<T>(p.x, p.position_stride, i), c[1] = load<T>(p.y, p.position_stride, i);
  c[2] = load<T>(p.z, p.position_stride, i);
  const char* shape = static_cast<const char*>(p.shape) + i * p.shape_stride;
  double a[3], q[4] = {1, 0, 0, 0}, norm = 0;
  for (int k = 0; k < 3; ++k) a[k] = load<T>(shape, sizeof(T), k);
  if (p.orientation) {
    const char* at = static_cast<const char*>(p.orientation) + i * p.orientation_stride;
    for (int k = 0; k < 4; ++k) q[k] = load<T>(at, sizeof(T), k);
  }
  for (double v : q) norm += v * v;
  norm = std::sqrt(norm);
  constexpr double kMax = 1e30;  // as pack_spheres: finite within float range
  if (!(std::abs(c[0]) < kMax && std::abs(c[1]) < kMax && std::abs(c[2]) < kMax) ||
      !(norm > 1e-12 && norm < kMax)) {
    ++counts.nonfinite;
    return false;
  }
  for (double v : a)
    if (!(v > 0 && v <= place.max_radius)) {  // NaN fails too
      ++counts.radius;
      return false;
    }
  if (place.box && !place.place(c[0], c[1], c[2])) {
    ++counts.outside;
    return false;
  }
  if (!place.sliced_in(c[0], c[1], c[2])) return false;
  const int32_t type = p.type ? *reinterpret_cast<const int32_t*>(
                                    reinterpret_cast<const char*>(p.type) + i * p.type_stride)
                              : 1;
  const int32_t slot = type >= 1 && type < int32_t(looks.color.size()) ? type : 0;
  // Drawn opaque whatever their opacity (the transparent pass draws spheres), but not at all at 0.
  const double value = looks.by_scalar ? load<T>(p.scalar, p.scalar_stride, i) : 0.0;
  const uint32_t rgba = with_opacity(
      p, i, looks.by_scalar ? looks.by_scalar->of(value) : looks.color[slot], looks.color[slot]);
  if (rgba >> 24 == 0) return false;
  counts.unknown_type += slot == 0 && p.type;
  counts.no_value += looks.by_scalar && !std::isfinite(value);
  e.sphere =
      Sphere{float(c[0]), float(c[1]), float(c[2]), float(std::cbrt(a[0] * a[1] * a[2])), rgba};
  for (int k = 0; k < 3; ++k) e.shape[k] = float(a[k]);
  for (int k = 0; k < 4; ++k) e.quat[k] = float(q[k] / norm);
  return true;
}

template <typename T>
Bounds pack_ellipsoids_of(const ParticleView& p, const Looks& looks, std::vector<Ellipsoid>& out,
                          DensityVolume* volume, float g, const Placement& place,
                          PackCounts& counts) {
  out.clear();
  Bounds b;
  std::optional<Splatter> splat;
  if (volume) splat.emplace(volume->grid, g);
  for (size_t i = 0; i < p.count; ++i) {
    if (p.mask && !p.mask[i * p.mask_stride]) continue;
    if (!has_shape<T>(p, i)) continue;
    Ellipsoid e;
    double c[3];
    if (!ellipsoid_of<T>(p, i, looks, place, e, c, counts)) continue;
    out.push_back(e);
    ++counts.drawn;  // pack_spheres counted the spheres; these are drawn too
    b.add(c[0], c[1], c[2], e.bounding_radius());
    if (splat) deposit_sphere(*splat, volume->density.data(), c[0], c[1], c[2], e.sphere.radius);
  }
  return b;
}

// The minimum image of the separation d on the box's periodic axes: c first, then b, then a, as
// LAMMPS's Domain::minimum_image does for a triclinic cell.
void minimum_image(const Box& box, double d[3]) {
  const double xy = box.tilt[0], xz = box.tilt[1], yz = box.tilt[2];
  const double lx =
      box.hi[0] - box.lo[0] - (std::max({0.0, xy, xz, xy + xz}) - std::min({0.0, xy, xz, xy + xz}));
  const double ly = box.hi[1] - box.lo[1] - (std::max(0.0, yz) - std::min(0.0, yz));
  const double lz = box.hi[2] - box.lo[2];
  if (box.periodic[2] && lz > 0) {
    const double k = std::round(d[2] / lz);
    d[2] -= k * lz, d[1] -= k * yz, d[0] -= k * xz;
  }
  if (box.periodic[1] && ly > 0) {
    const double k = std::round(d[1] / ly);
    d[1] -= k * ly, d[0] -= k * xy;
  }
  if (box.periodic[0] && lx > 0) d[0] -= std::round(d[0] / lx) * lx;
}

// One end of a bond: its atom's centre and radius (x y z r, placed as pack_spheres places
// them) and colour, and whether it is drawn (past the mask, not left out).
struct BondEnd {
  double c[4];
  uint32_t rgba;
  bool drawn;
};

// The two halves of bond k into `out` (and their bounds), or none where the bond is left out.
template <typename T>
void halves_of(const BondView& bonds, size_t k, size_t own, const std::vector<BondEnd>& ends,
               const BondLooks& style, const Box* box, std::vector<Bond>& out, Bounds& bounds,
               size_t& bad) {
  const int32_t* pair = reinterpret_cast<const int32_t*>(
      reinterpret_cast<const char*>(bonds.atoms) + k * bonds.stride);
  int32_t type = bonds.type ? *reinterpret_cast<const int32_t*>(
                                  reinterpret_cast<const char*>(bonds.type) + k * bonds.type_stride)
                            : 1;
  if (type == 0) return;  // deleted
  type = std::abs(type);
  if (pair[0] < 0 || pair[1] < 0 || size_t(pair[0]) >= ends.size() ||
      size_t(pair[1]) >= ends.size()) {
    ++bad;
    return;
  }
  const size_t a = size_t(pair[0]), b = size_t(pair[1]);
  if (a == b || !ends[a].drawn || !ends[b].drawn) return;
  const double *ca = ends[a].c, *cb = ends[b].c;
  double d[3] = {cb[0] - ca[0], cb[1] - ca[1], cb[2] - ca[2]};
  if (box) minimum_image(*box, d);
  if (d[0] == 0 && d[1] == 0 && d[2] == 0) return;  // atoms on one point: no cylinder
  const size_t t = size_t(type);
  double diameter = style.diameter;
  if (style.width == BondLooks::Width::atom) diameter = 2 * std::min(ca[3], cb[3]);
  if (style.width == BondLooks::Width::type && t < style.type_diameter.size() &&
      style.type_diameter[t] > 0)
    diameter = style.type_diameter[t];
  uint32_t type_rgba = 0;
  if (style.by_type) {
    const Rgb c = t < style.type_color.size() && style.type_color[t][0] >= 0
                      ? style.type_color[t]
                      : default_type_color(int(std::min<size_t>(t, 1000)));
    type_rgba = pack_rgba(c[0], c[1], c[2]);
  }
  const float r = float(0.5 * diameter);
  for (int end = 0; end < 2; ++end) {
    const size_t atom = end ? b : a;
    if (atom >= own) continue;  // a ghost: the rank that holds that atom draws its half
    const double* c = ends[atom].c;
    const double sign = end ? -0.5 : 0.5;
    const double far[3] = {c[0] + sign * d[0], c[1] + sign * d[1], c[2] + sign * d[2]};
    out.push_back(Bond{{float(far[0]), float(far[1]), float(far[2])},
                       r,
                       uint32_t(atom),
                       // A half is as see-through as its atom.
                       style.by_type ? (type_rgba & 0xffffffu) | (ends[atom].rgba & 0xff000000u)
                                     : ends[atom].rgba});
    // Both ends, each grown by the bond's radius: a round cap reaches that far past its atom's
    // centre, cut by the picture's window where the atom was thinner than the bond.
    bounds.add(far[0], far[1], far[2], r);
    bounds.add(c[0], c[1], c[2], r);
  }
}

// Every particle's end first (BondSet::atoms: each own particle at its index), then the halves,
// both in ranges over the threads; the halves keep the bonds' order, whatever the team.
template <typename T>
Bounds pack_bonds_of(const ParticleView& p, const BondView& bonds, const Looks& looks,
                     const BondLooks& style, const Placement& place, const Box* box, BondSet& out,
                     PackCounts& counts) {
  const size_t total = p.count + bonds.ghost_count;
  std::vector<BondEnd> ends(total);
  out.atoms.resize(p.count);
  const int nthreads =
      std::max(1, std::min<int>(thread_budget(), int((total + bonds.count) / 8192) + 1));
  std::vector<std::vector<Bond>> halves(static_cast<size_t>(nthreads));
  std::vector<Bounds> bounds(static_cast<size_t>(nthreads));
  std::vector<size_t> bad(size_t(nthreads), 0);
  RegionFailure failure;  // a bond count whose halves cannot be allocated
#pragma omp parallel num_threads(nthreads)
  {
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    PackCounts ignored;  // pack_spheres counts the particles
    for (size_t i = total * t / team; i < total * (t + 1) / team; ++i) {
      BondEnd& e = ends[i];
      Sphere s{};
      e.drawn =
          !(p.mask && !p.mask[i * p.mask_stride]) &&
          sphere_of<T>(p, i, looks.color, looks.radius, looks.by_scalar, place, s, e.c, ignored);
      e.rgba = s.rgba;
      if (i < p.count) out.atoms[i] = s;
    }
#pragma omp barrier
    failure.run([&] {
      std::vector<Bond>& mine = halves[size_t(t)];
      const size_t begin = bonds.count * t / team, end = bonds.count * (t + 1) / team;
      mine.reserve(2 * (end - begin));
      for (size_t k = begin; k < end; ++k)
        halves_of<T>(bonds, k, p.count, ends, style, box, mine, bounds[size_t(t)], bad[size_t(t)]);
    });
  }
  failure.rethrow();
  Bounds all;
  size_t n = 0;
  for (const auto& h : halves) n += h.size();
  out.halves.reserve(n);
  for (int t = 0; t < nthreads; ++t) {
    out.halves.insert(out.halves.end(), halves[size_t(t)].begin(), halves[size_t(t)].end());
    all.add(bounds[size_t(t)]);
    counts.bad_bonds += bad[size_t(t)];
  }
  counts.halves += out.halves.size();
  return all;
}

}  // namespace

Bounds pack_spheres(const ParticleView& p, const Appearance& a, std::vector<Sphere>& spheres,
                    DensityVolume* volume, float g, SplatScratch* scratch, const Box* box,
                    PackCounts* counts) {
  Looks looks;
  make_looks(p, a, looks);
  const std::vector<uint32_t>& color = looks.color;
  const std::vector<float>& radius = looks.radius;
  const ScalarColors* by_scalar = looks.by_scalar;
  SplatScratch own;
  SplatScratch& s = scratch ? *scratch : own;
  const Placement place(box, a.slices);
  PackCounts n;
  PackCounts& c = counts ? *counts : n;
  c = PackCounts{};
  if (volume) {
    return p.real == Real::f64
               ? pack<double, true>(p, color, radius, by_scalar, spheres, volume, g, s, place, c)
               : pack<float, true>(p, color, radius, by_scalar, spheres, volume, g, s, place, c);
  }
  return p.real == Real::f64
             ? pack<double, false>(p, color, radius, by_scalar, spheres, volume, g, s, place, c)
             : pack<float, false>(p, color, radius, by_scalar, spheres, volume, g, s, place, c);
}

Bounds pack_ellipsoids(const ParticleView& p, const Appearance& a,
                       std::vector<Ellipsoid>& ellipsoids, DensityVolume* volume, float g,
                       const Box* box, PackCounts* counts) {
  ellipsoids.clear();
  if (!p.shape) return Bounds();
  Looks looks;
  make_looks(p, a, looks);
  const Placement place(box, a.slices);
  PackCounts n;
  PackCounts& c = counts ? *counts : n;
  return p.real == Real::f64 ? pack_ellipsoids_of<double>(p, looks, ellipsoids, volume, g, place, c)
                             : pack_ellipsoids_of<float>(p, looks, ellipsoids, volume, g, place, c);
}

Bounds pack_bonds(const ParticleView& p, const Appearance& a, BondSet& out, const Box* box,
                  PackCounts* counts) {
  const BondView& bonds = p.bonds;
  out.atoms.clear(), out.halves.clear();
  if (!bonds.count || !bonds.atoms) return Bounds();
  PackCounts n;
  PackCounts& c = counts ? *counts : n;
  Looks looks;
  make_looks(p, a, looks);
  const Placement place(box, a.slices);
  const Box* periodic = box && !box->empty() ? box : nullptr;
  return p.real == Real::f64
             ? pack_bonds_of<double>(p, bonds, looks, a.bonds, place, periodic, out, c)
             : pack_bonds_of<float>(p, bonds, looks, a.bonds, place, periodic, out, c);
}

}  // namespace osao
