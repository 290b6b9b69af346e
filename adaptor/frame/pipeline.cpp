#include "pipeline.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include "annotations.h"
#include "clock.h"
#include "outline.h"

namespace osao {

Box volume_domain(const Box* box, const Bounds& bounds, double mean_radius, bool periodic,
                  double voxel_diameters, bool* flat) {
  Box d;
  if (flat) *flat = false;
  if (box && periodic && box->triclinic() &&
      (box->periodic[0] || box->periodic[1] || box->periodic[2]))
    throw std::invalid_argument(
        "`ao_periodic yes` cannot wrap the density volume of a triclinic (tilted) box: the "
        "volume is a grid over the box's bounds, whose faces are not the cell's periodic faces; "
        "write `ao_periodic no` (the default)");
  if (box && periodic) return *box;  // `ao_periodic yes`: the box, wrapped on its periodic axes
  if (box) {
    // Everything drawn: the box and the particles a little outside it, not wrapped.
    d.lo = box->lo, d.hi = box->hi;
    const double margin = voxel_diameters * 2 * mean_radius, diameter = 2 * mean_radius;
    for (int a = 0; a < 3; ++a) {
      if (d.hi[a] - d.lo[a] > 2 * margin) {
        d.lo[a] -= margin, d.hi[a] += margin;
      } else {
        // A thin axis (the z of a 2-D run): one diameter on each side of its middle, so the
        // layer's density stays within its spheres' thickness instead of being smeared over (or
        // packed into) voxels that reach above and below it and occlude its top.
        const double mid = 0.5 * (d.lo[a] + d.hi[a]);
        d.lo[a] = mid - diameter, d.hi[a] = mid + diameter;
        if (flat) *flat = true;
      }
    }
  } else if (!bounds.empty()) {
    d.lo = bounds.lo, d.hi = bounds.hi;
  }
  return d;
}

namespace {

// Capacity in `v` for a volume and pyramid over `whole` (a crop of it is never larger).
void reserve_whole(const VolumeGrid& whole, DensityVolume& v) {
  v.density.reserve(whole.size());
  v.mips.resize(std::max(0, whole.levels - 1));
  for (int l = 1; l < whole.levels; ++l) v.mips[l - 1].reserve(whole.size(l));
}

// The volume-equivalent radius of particle i's shape, if it has one (not three zeros).
bool ellipsoid_radius(const ParticleView& p, size_t i, double& r) {
  const char* at = static_cast<const char*>(p.shape) + i * p.shape_stride;
  double a[3];
  for (int k = 0; k < 3; ++k)
    a[k] = p.real == Real::f64 ? reinterpret_cast<const double*>(at)[k]
                               : reinterpret_cast<const float*>(at)[k];
  if (a[0] == 0 && a[1] == 0 && a[2] == 0) return false;
  r = std::cbrt(a[0] * a[1] * a[2]);
  return true;
}

}  // namespace

void RadiusSum::add(double radius, int64_t times) {
  // The float's bits: its biased exponent and its 24-bit mantissa (the implicit 1 with the 23
  // stored), a few instructions where frexp and ldexp were two library calls a particle.
  const float f = float(radius);
  uint32_t bits;
  std::memcpy(&bits, &f, sizeof bits);
  const int biased = int(bits >> 23 & 0xff);
  // Not positive, zero or below the normal floats (a denormal double), infinite or NaN: none.
  if ((bits >> 31) || biased == 0 || biased == 255 || times <= 0) return;
  const int e = biased - 126;  // frexpf's: f = m 2^e, m in [0.5, 1)
  mantissas[size_t(e - kLowest)] += int64_t((bits & 0x7fffff) | 0x800000) * times;
  count += times;
}

double RadiusSum::mean(double otherwise) const {
  if (count <= 0) return otherwise;
  double sum = 0;
  for (int k = 0; k < kBuckets; ++k)
    if (mantissas[size_t(k)]) sum += std::ldexp(double(mantissas[size_t(k)]), k + kLowest - 24);
  return sum / double(count);
}

void radius_sum(const ParticleView& p, const Appearance& a, double max_radius, RadiusSum& out) {
  auto type_radius = [&](int32_t t) {
    return t >= 0 && size_t(t) < a.type_radius.size() && a.type_radius[t] > 0 ? a.type_radius[t]
                                                                              : a.default_radius;
  };
  // One size for all (no per-particle radii or shapes, and every type the default's size, as
  // without `diameter`): nothing to read per particle.
  const bool one_size = std::all_of(a.type_radius.begin(), a.type_radius.end(),
                                    [&](float r) { return !(r > 0) || r == a.default_radius; });
  if (!p.shape && !p.radius && (!p.type || one_size)) {
    // (at most 2^38 of them, so that the buckets cannot overflow: a count past it cannot be
    // allocated, which pack_spheres says, and the mean of one size is that size anyway)
    const double r = type_radius(1);
    if (r > 0 && r <= kTypeRadiusOverBox * max_radius)
      out.add(r, int64_t(std::min<size_t>(p.count, size_t(1) << 38)));
    return;
  }
  if (!p.shape && !p.radius) {
    // By type: the particles of each type counted (an increment a particle: at 2M particles
    // 11 ms a frame went into the radii one by one), then each type's radius added that often.
    const size_t n = a.type_radius.size();
    std::vector<int64_t> per_type(n + 1, 0);  // the last: types beyond the table
    const char* types = reinterpret_cast<const char*>(p.type);
    for (size_t i = 0; i < p.count; ++i) {
      const int32_t t = *reinterpret_cast<const int32_t*>(types + i * p.type_stride);
      ++per_type[t >= 0 && size_t(t) < n ? size_t(t) : n];
    }
    for (size_t t = 0; t <= n; ++t) {
      const double r = t < n ? type_radius(int32_t(t)) : a.default_radius;
      if (per_type[t] && r > 0 && r <= kTypeRadiusOverBox * max_radius) out.add(r, per_type[t]);
    }
    return;
  }
  for (size_t i = 0; i < p.count; ++i) {
    double r, limit = max_radius;  // a type's, the deck's, ten times it (pack_spheres)
    if (p.shape && ellipsoid_radius(p, i, r)) {
      // an ellipsoid: r is that of the sphere of equal volume
    } else if (p.radius) {
      const char* at = static_cast<const char*>(p.radius) + i * p.radius_stride;
      r = p.real == Real::f64 ? *reinterpret_cast<const double*>(at)
                              : *reinterpret_cast<const float*>(at);
    } else {
      r = type_radius(p.type ? *reinterpret_cast<const int32_t*>(
                                   reinterpret_cast<const char*>(p.type) + i * p.type_stride)
                             : 1);
      limit = kTypeRadiusOverBox * max_radius;
    }
    if (r > 0 && r <= limit) out.add(r);
  }
}

std::string LeftOut::message(const PackCounts& n, Colormap map, const Box* box) {
  std::string m;
  auto add = [&](size_t count, const char* why) {
    if (count) m += (m.empty() ? "" : ", ") + std::to_string(count) + " " + why;
  };
  add(n.nonfinite, "with a NaN, infinite or huge (>= 1e30) coordinate");
  add(n.radius, "with a radius that is not positive, not finite or larger than the box");
  add(n.outside, "beyond a non-periodic box side by more than the box's longest edge");
  if (!m.empty()) m = "skipped " + std::to_string(n.skipped()) + " particles: " + m;
  if (n.bad_bonds)
    m += (m.empty() ? "skipped " : "; skipped ") + std::to_string(n.bad_bonds) +
         " bonds that name a particle outside the arrays (indices run from 0 to count - 1)";
  if (n.unknown_type && !unknown_types_said_)
    m += (m.empty() ? "" : "; ") + std::to_string(n.unknown_type) +
         " particles have a type outside 1..1000 and are drawn grey with the default radius "
         "(said once per run)";
  if (n.no_value && !no_values_said_)
    m += (m.empty() ? "" : "; ") + std::to_string(n.no_value) +
         " particles have a color_by value that is NaN or infinite and are drawn " +
         colormap_no_value(map).name + ", a colour the map never takes (said once per run)";
  if (n.given && !n.drawn && !n.skipped() && !none_drawn_said_)
    m += (m.empty() ? "none of the " : "; none of the ") + std::to_string(n.given) +
         " particles is drawn: the mask (fix osao's group), a `slice` or `opacity 0` removes "
         "every one, and the picture is the background alone (said once per run)";
  if (box && !large_tilt_said_) {
    const std::string tilt = large_tilt(*box);
    large_tilt_said_ = !tilt.empty();
    if (large_tilt_said_) m += (m.empty() ? "" : "; ") + tilt;
  }
  unknown_types_said_ |= n.unknown_type > 0;
  no_values_said_ |= n.no_value > 0;
  none_drawn_said_ |= n.given && !n.drawn;
  return m;
}

namespace {

std::string g6(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

// The tilts past `edges` of their cell's edges, as "xy 40 against an edge of 6, ..." ("" none).
std::string tilts_past(const Box& box, double edges) {
  const std::array<double, 3> o = box.corner(0);
  const double lx = box.corner(1)[0] - o[0], ly = box.corner(2)[1] - o[1];
  const double edge[3] = {lx, lx, ly};  // xy and xz shear along a, yz along b
  const char* name[3] = {"xy", "xz", "yz"};
  std::string past;
  for (int a = 0; a < 3; ++a)
    if (box.tilt[a] != 0 && !(std::fabs(box.tilt[a]) <= edges * edge[a]))
      past += std::string(past.empty() ? "" : ", ") + name[a] + " " + g6(box.tilt[a]) +
              " against an edge of " + g6(edge[a]);
  return past;
}

}  // namespace

std::string large_tilt(const Box& box) {
  const std::string large = tilts_past(box, kLargeTilt);
  if (large.empty()) return large;
  return "the cell's tilt is more than " + g6(kLargeTilt) + " edges (" + large +
         "): the picture frames the whole sheared cell, so the particles wrapped into it are "
         "drawn small. LAMMPS flips a cell whose tilt passes half an edge; a tilt reduced by whole "
         "edges is the same lattice (said once per run)";
}

std::string tilt_refused(const Box& box) {
  const std::string past = tilts_past(box, kMaxTilt);
  if (past.empty()) return past;
  return "the cell's tilt is more than " + g6(kMaxTilt) + " edges (" + past +
         "), which cannot be drawn; pass the tilt reduced by whole edges (the same lattice, as "
         "LAMMPS flips it)";
}

void check_volume_size(const Settings& s, int max_edge) {
  const auto& n = s.volume_cells;
  if (n[0] <= 0) return;  // automatic: within kAutoMaxVoxels (render/density_volume.h)
  // Texture edges: the cells, the empty border, and (cone modes) the pyramid's rounding.
  const int round = uses_cones(s.style.ao) ? 1 << (s.style.cone_levels - 1) : 1;
  double voxels = 1;
  int edge = 0;
  for (int a = 0; a < 3; ++a) {
    const int e = (n[a] + 2 + round - 1) / round * round;
    edge = std::max(edge, e), voxels *= e;
  }
  const double bytes = voxels * sizeof(float) * kVolumeCopies;
  if (edge <= max_edge && bytes <= kMaxVolumeBytes) return;
  const int fits = std::max(
      8, std::min(max_edge - 2 * round,
                  int(std::cbrt(kMaxVolumeBytes / (sizeof(float) * kVolumeCopies))) - 2 * round));
  throw std::invalid_argument(
      "volume " + std::to_string(n[0]) + " " + std::to_string(n[1]) + " " + std::to_string(n[2]) +
      " needs a 3D texture " + std::to_string(edge) + " voxels wide (this GL driver allows " +
      std::to_string(max_edge) + ") and about " + std::to_string(int(bytes / (1 << 20))) +
      " MB a frame (at most " + std::to_string(int(kMaxVolumeBytes / (1 << 20))) +
      " MB); write `volume auto` or at most " + std::to_string(fits) + " voxels per axis");
}

FramePipeline::FramePipeline(const Settings& settings, int device_index, bool renders)
    : settings_(settings) {
  settings_.style.read_depth = settings_.depth_channel;
  settings_.style.read_ambient = settings_.ambient_channel;
  if (!renders) return;
  renderer_.emplace(device_index);
  check_volume_size(settings_, renderer_->max_volume_edge());
}

const FrameImage& FramePipeline::render(const ParticleView& particles, const Box* box,
                                        Collectives* collectives) {
  prepare(particles, box, collectives);
  return draw(settings_.view);
}

std::vector<std::pair<const char*, double>> FrameTimes::parts(bool with_volume) const {
  std::vector<std::pair<const char*, double>> named;
  if (with_volume)
    named = {{"pack", pack}, {"reduce", reduce}, {"mips", mips}, {"volume_upload", gpu.volume}};
  for (auto part : {std::pair{"cull", gpu.cull},
                    {"upload", gpu.upload},
                    {"ambient", gpu.ambient},
                    {"raster", gpu.draw},
                    {"read_back", gpu.read_back}})
    named.push_back(part);
  return named;
}

// Work of this rank that may fail runs guarded; the failure is rethrown after the next
// collective, which every rank reaches.
struct FramePipeline::Guard {
  std::exception_ptr failure;
  template <typename F>
  void operator()(F&& work) {
    if (failure) return;
    try {
      work();
    } catch (...) {
      failure = std::current_exception();
    }
  }
  bool ok() const { return !failure; }
  void agreed(bool all_ok) const {
    if (failure) std::rethrow_exception(failure);
    if (!all_ok) throw OtherRankFailed();
  }
};

void FramePipeline::set_type_look_where_unset(int type, const Rgb& color, float radius) {
  osao::set_type_look_where_unset(settings_.appearance, type, color, radius);
}

void set_type_look_where_unset(Appearance& a, int type, const Rgb& color, float radius) {
  if (type < 0) return;
  const size_t t = size_t(type);
  if (a.type_color.size() <= t) a.type_color.resize(t + 1, Rgb{-1, -1, -1});
  if (a.type_radius.size() <= t) a.type_radius.resize(t + 1, 0.f);
  if (a.type_color[t][0] < 0) a.type_color[t] = color;
  if (!(a.type_radius[t] > 0)) a.type_radius[t] = radius;
}

void FramePipeline::prepare(const ParticleView& particles, const Box* box,
                            Collectives* collectives) {
  const Settings& s = settings_;
  const bool ao = s.style.ao != AoMode::off;
  const bool cpu_volume = ao && s.volume_gen == VolumeGenerator::cpu;
  Guard guarded;
  times_ = FrameTimes();
  // Each part of prepare on its own clock, so that they add up to the whole (bench/RESULTS.md).
  auto clock = Clock::now();
  auto lap = [&clock](double& into) {
    const auto now = Clock::now();
    into += std::chrono::duration<double, std::milli>(now - clock).count();
    clock = now;
  };
  range_found_.clear();
  if (s.appearance.scalar_auto && !range_set_) scalar_range(particles, collectives, guarded);
  // First pass: this rank's spheres and bounds (and, with AO on the CPU and a box, the volume in
  // the same pass: the domain follows from the box, known before the bounds).
  const bool splat_now = cpu_volume && box && !collectives;
  RadiusSum radius;
  Bounds bounds;
  guarded([&] {
    radius_sum(particles, s.appearance, largest_radius(box), radius);
    if (splat_now) {
      whole_.grid = volume_grid(box, Bounds(), mean_of(radius));
      bounds =
          pack_spheres(particles, s.appearance, spheres_, &whole_, 1, &scratch_, box, &counts_);
      bounds.add(pack_ellipsoids(particles, s.appearance, ellipsoids_, &whole_, 1, box, &counts_));
    } else {
      bounds = pack_spheres(particles, s.appearance, spheres_, nullptr, 1, nullptr, box, &counts_);
      bounds.add(pack_ellipsoids(particles, s.appearance, ellipsoids_, nullptr, 1, box, &counts_));
    }
    // Bonds are splatted only with `bond_ao yes`, after the atoms (docs/deck.md, "Bonds").
    if (s.appearance.bonds.draw)
      bounds.add(pack_bonds(particles, s.appearance, bonds_, box, &counts_));
    else
      bonds_.atoms.clear(), bonds_.halves.clear();
  });
  counts_.given = particles.count;
  lap(times_.pack);
  Bounds global = bounds;
  guarded.agreed(
      collectives ? collectives->reduce_bounds(guarded.ok(), global, radius, counts_, box) : true);
  // Every rank packed: the rendering rank takes its ranks' particles (a rank that cannot take
  // them still joins the volume's reduction below, failed, so that no rendering rank waits).
  if (collectives) guarded([&] { collectives->hand_over(spheres_, ellipsoids_, bonds_); });
  lap(times_.reduce);
  if (!renderer_) {  // drawn by its rendering rank
    guarded.agreed(true);
    return;
  }

  const double mean_radius = mean_of(radius);
  const VolumeGrid grid = volume_grid(box, global, mean_radius);
  const bool have_volume = ao && !global.empty();
  if (have_volume && cpu_volume && !splat_now) {
    guarded([&] {
      volume_.grid = grid;
      splat_spheres(spheres_, volume_, 1, scratch_);  // the spheres packed above, not the arrays
      splat_ellipsoids(ellipsoids_, volume_, 1);
      if (s.bond_ao) splat_bonds(bonds_, volume_, 1);
    });
    lap(times_.pack);
    if (collectives) guarded.agreed(collectives->reduce_volume(guarded.ok(), volume_.density));
    lap(times_.reduce);
  }
  if (have_volume && splat_now) {
    // Splatted over the whole grid before the bounds were known: the occupied part of it. The
    // buffers (whole_'s, volume_'s and the renderer's, which trade places) keep their memory
    // from frame to frame (no fresh pages to fault in).
    guarded([&] {
      // Room for the whole grid, so that a crop that grows with the particles (a gas filling
      // its box) does not move to fresh pages frame after frame; its pyramid's too.
      reserve_whole(whole_.grid, volume_);
      if (grid.size() < whole_.grid.size())
        crop_density(whole_, grid, volume_.density);
      else
        volume_.density.swap(whole_.density);
      volume_.grid = grid;
      if (s.bond_ao) splat_bonds(bonds_, volume_, 1);
    });
    lap(times_.pack);
  }
  // Under MPI, the contact term's occluders from the other drawing ranks, and the radius that
  // sets its grid's lattice on every rank alike (render/cpu/contact.h; one rank: 0, the renderer
  // finds its own). The exchange is the ranks' agreement here: a rank that failed above comes to
  // it too, and every rank hears.
  neighbours_.clear();
  max_radius_ = 0;
  bool all_ok = true;
  const bool contact = have_volume && s.style.ao == AoMode::vertex_cones && s.style.contact > 0;
  if (contact) {  // the see-through spheres too: they occlude by their opacity
    for (const Sphere& p : spheres_) max_radius_ = std::max(max_radius_, p.radius);
    if (collectives && collectives->composites())
      all_ok = collectives->exchange_neighbours(guarded.ok(), spheres_, 2 * s.style.contact,
                                                max_radius_, neighbours_);
  }
  guarded.agreed(all_ok);
  if (have_volume && cpu_volume) build_mip_pyramid(volume_);
  lap(times_.mips);
  if (have_volume && cpu_volume)
    renderer_->exchange_volume(volume_);  // volume_ gets the last frame's buffers to fill anew
  else if (have_volume)
    gpu_volume(grid, collectives, guarded);
  // Transparent spheres were splatted with the rest (by their opacity); they are drawn after the
  // opaque picture, over it. One pass, only for frames that have them.
  transparent_.clear(), transparent_bonds_.halves.clear(), transparent_bonds_.atoms.clear();
  if (counts_.transparent) {
    auto see_through = [](uint32_t rgba) { return rgba >> 24 != 255; };
    const auto opaque = std::stable_partition(
        spheres_.begin(), spheres_.end(), [&](const Sphere& s) { return !see_through(s.rgba); });
    transparent_.assign(opaque, spheres_.end());
    spheres_.erase(opaque, spheres_.end());
    auto& halves = bonds_.halves;
    const auto opaque_halves = std::stable_partition(
        halves.begin(), halves.end(), [&](const Bond& h) { return !see_through(h.rgba); });
    if (opaque_halves != halves.end()) {
      transparent_bonds_.halves.assign(opaque_halves, halves.end());
      transparent_bonds_.atoms = bonds_.atoms;  // the halves index them
      halves.erase(opaque_halves, halves.end());
    }
  }
  // Besides the opaque spheres it draws, the contact term's occluders are the other ranks' and
  // this rank's see-through ones: every drawn sphere occludes, by its opacity, in both passes.
  if (contact) neighbours_.insert(neighbours_.end(), transparent_.begin(), transparent_.end());
  renderer_->set_neighbours(neighbours_);
  keep(box, global, mean_radius, have_volume, collectives && collectives->composites());
}

// The volume built by the GPU; under MPI each GPU holds its own rank's: sum them, then shade
// with the global one (a sole rendering rank's is the global one already).
void FramePipeline::gpu_volume(const VolumeGrid& grid, Collectives* collectives, Guard& guarded) {
  if (collectives && !collectives->composites()) collectives = nullptr;
  guarded([&] {
    if (ellipsoids_.empty()) {
      renderer_->build_volume(spheres_.data(), spheres_.size(), grid);
    } else {  // the ellipsoids' volume-equivalent spheres too
      std::vector<Sphere> all(spheres_);
      // Drawn opaque whatever their opacity, ellipsoids count whole, as splat_ellipsoids has it.
      for (const Ellipsoid& e : ellipsoids_)
        all.push_back(Sphere{e.sphere.x, e.sphere.y, e.sphere.z, e.sphere.radius,
                             e.sphere.rgba | 0xff000000u});
      renderer_->build_volume(all.data(), all.size(), grid);
    }
    if (collectives) volume_.grid = grid, volume_.density = renderer_->read_volume();
  });
  if (collectives) {
    guarded.agreed(collectives->reduce_volume(guarded.ok(), volume_.density));
    build_mip_pyramid(volume_);
    renderer_->set_volume(volume_);
  }
  guarded.agreed(true);
}

double FramePipeline::mean_of(const RadiusSum& radius) const {
  return radius.mean(settings_.appearance.default_radius);
}

// The grid of this frame's volume: over volume_domain, a pyramid for the cone modes, cropped to
// the part the spheres' `bounds` can fill (none given: the whole) where that is under half of it:
// one rank with a box copies the crop out of the whole (see prepare), which costs about what the
// smaller pyramid and upload save at 60 %.
VolumeGrid FramePipeline::volume_grid(const Box* box, const Bounds& bounds,
                                      double mean_radius) const {
  const Settings& s = settings_;
  bool flat = false;
  const Box domain = volume_domain(box, bounds, mean_radius, s.ao_periodic, auto_voxel(s), &flat);
  // A volume that wraps (`ao_periodic yes` on a periodic box) is an infinite medium: a cone
  // through it meets matter at every step, and from the second level on every factor was 0, a
  // black picture. It has no pyramid, so the cones step through its first level alone (ao_params
  // clamps them to the grid's levels): the bulk look of the nearest shells.
  const bool wraps = domain.periodic[0] || domain.periodic[1] || domain.periodic[2];
  const int levels = uses_cones(s.style.ao) && !wraps ? s.style.cone_levels : 1;
  VolumeGrid whole =
      make_volume_grid(domain, mean_radius, s.volume_cells, s.splat, levels, auto_voxel(s));
  whole.flat = flat;
  const VolumeGrid crop = crop_volume_grid(whole, bounds);
  return 2 * crop.size() < whole.size() ? crop : whole;
}

// What prepare leaves for draw.
void FramePipeline::keep(const Box* box, const Bounds& global, double mean_radius, bool have_volume,
                         bool parallel) {
  mean_radius_ = mean_radius;
  frame(box, global);
  global_ = global;
  has_box_ = box != nullptr;
  if (box) box_ = *box;
  have_volume_ = have_volume;
  parallel_ = parallel;
  times_.gpu = StageTimes();  // nothing drawn yet
  times_.gpu.volume = have_volume ? renderer_->times().volume : 0;
}

// What the camera frames. The box (as `dump image`, which keeps the camera it set up from the
// box it first saw: no jitter on shrink-wrapped boxes) is kept from the first frame. The particles
// (`zoom fit`, or no box) of the first frame that has any are kept too, but grown to take in
// particles that leave them (a pour falls out of its first frame's bounds): the picture zooms
// out, never in. `follow` or `center d`: framed anew every frame.
// With `zoom box` (the default of LAMMPS's 2-D runs) the box fills the picture, and what moves
// across a non-periodic side (a shrink-wrapped surface's adatom, a crack's edge) is given room:
// each such side is framed a twentieth of the box's longest edge further out.
// A box shrink-wrapped about a few atoms' centres (a molecule in vacuum) is smaller than the
// atoms: what spheres reach beyond a non-periodic side past a tenth of the box's longest edge
// is framed with it, or the picture would be a close-up of part of one atom.
void FramePipeline::frame(const Box* box, const Bounds& global) {
  const ViewSettings& v = settings_.view;
  const bool anew = !framed_ || v.follow || v.center_follows;
  // The overlays' bands, from what every rank agrees on (the settings, the colour map's range),
  // so that all ranks frame alike; kept with the framing, which they would otherwise move.
  if (anew && overlays_)
    room_ = overlays_->room(settings_.width, settings_.height, settings_.appearance,
                            v.projection == Projection::orthographic);
  // `axes yes` stands off the box's first corner: `zoom box` and `zoom fit` frame it too (it ran
  // off the picture's edge); `zoom Z` frames as dump image, which cuts it the same way.
  auto axes = [&] {
    Bounds b;
    if (!box || !settings_.style.axes) return b;
    RenderStyle only = settings_.style;
    only.box_outline = false;
    for (const Segment& s : outline_segments(*box, only))
      b.add(s.from.x, s.from.y, s.from.z, s.radius), b.add(s.to.x, s.to.y, s.to.z, s.radius);
    return b;
  };
  if (box && v.framing != Framing::fit) {
    if (!anew) return;
    framing_ = *box, framed_ = true, framed_bounds_ = global;
    framed_bounds_.add(axes());
    const auto extent = box->extent();
    const double longest = std::max({extent[0], extent[1], extent[2]});
    // Grown by what reaches past that tenth, not switched on beyond it: a molecule 1 % longer
    // zoomed out 17 % at once where each frame is framed anew (`center d`, `follow`).
    for (int a = 0; a < 3 && !global.empty() && !box->periodic[a]; ++a)
      framing_.lo[a] = std::min(box->lo[a], global.lo[a] + 0.1 * longest),
      framing_.hi[a] = std::max(box->hi[a], global.hi[a] - 0.1 * longest);
    if (v.framing != Framing::box) return;
    const double room = 0.05 * longest;
    for (int a = 0; a < 3; ++a)
      if (!box->periodic[a] && extent[a] > 0) framing_.lo[a] -= room, framing_.hi[a] += room;
    return;
  }
  if (global.empty()) return;  // nothing to frame yet
  Bounds wanted = global;
  wanted.add(axes());
  if (anew) {
    framing_ = Box(), framed_ = true, framed_bounds_ = Bounds();
    framing_.lo = wanted.lo, framing_.hi = wanted.hi;
    return;
  }
  for (int a = 0; a < 3; ++a)
    framing_.lo[a] = std::min(framing_.lo[a], wanted.lo[a]),
    framing_.hi[a] = std::max(framing_.hi[a], wanted.hi[a]);
}

// `color_by NAME MAP auto`: the 1st to 99th percentile of the drawn particles' finite values
// (over every rank), so that one fast atom does not leave all the others the map's darkest
// colour. From a histogram of kBins between the least and the greatest value, then of the bins
// that hold the percentiles, four times (outliers on both sides leave the bulk in one bin of the
// first); each round one small allreduce, on the one frame that finds the range. Until a frame
// has two distinct values, every particle takes the map's middle (one pass and allreduce).
void FramePipeline::scalar_range(const ParticleView& p, Collectives* collectives, Guard& guarded) {
  constexpr int kBins = 4096;
  constexpr double kTail = 0.01;  // left out at each end
  auto value = [&](size_t i) {
    const char* at = static_cast<const char*>(p.scalar) + i * p.scalar_stride;
    return p.real == Real::f64 ? *reinterpret_cast<const double*>(at)
                               : double(*reinterpret_cast<const float*>(at));
  };
  auto drawn = [&](size_t i) { return !p.mask || p.mask[i * p.mask_stride]; };
  double lo = INFINITY, hi = -INFINITY;
  std::vector<double> counts;
  guarded([&] {
    for (size_t i = 0; p.scalar && i < p.count; ++i)
      if (drawn(i) && std::isfinite(value(i)))
        lo = std::min(lo, value(i)), hi = std::max(hi, value(i));
  });
  if (collectives) guarded.agreed(collectives->reduce_range(guarded.ok(), lo, hi, counts));
  Appearance& a = settings_.appearance;
  // Two distinct values, relative to their size only (SI forces are 1e-10, energies 1e-20); in
  // halves, which do not overflow where the values span more than the double range.
  const double scale = std::max({std::fabs(lo), std::fabs(hi), DBL_MIN});
  if (!(std::isfinite(lo) && std::isfinite(hi) && 0.5 * hi - 0.5 * lo > 0.5e-9 * scale)) {
    // Nothing yet, or all one value: the map's middle for all (min = max), the legend that value.
    a.scalar_min = a.scalar_max = std::isfinite(lo) ? lo : 0;
    return;
  }
  // Each round bins the window between the bins that held the percentiles (values outside it
  // counted at its ends).
  double p_lo = lo, p_hi = hi, width = 0;
  bool alike = false;
  // Four rounds, and more while the percentiles stay in one or two bins: outliers of a far
  // larger magnitude (a sentinel 1e300 among values of 1) leave the bulk within one bin round
  // after round, until the bins are as fine as the bulk (each round 2^12 finer: 180 span the
  // double range; values all alike end it sooner, when the window has no width left).
  for (int round = 0; round < 180; ++round) {
    counts.assign(kBins + 2, 0);  // the bins, then the values below and above the window
    width = (0.5 * p_hi - 0.5 * p_lo) / kBins * 2;
    if (!(width > 0)) break;
    // A window no wider than the values' rounding (as for two distinct values above): the bulk
    // is one value, 1 and 1 + 1e-16 alike (a lattice's c_pe), which finer bins would only split.
    if (0.5 * p_hi - 0.5 * p_lo <= 0.5e-9 * std::max(std::fabs(p_lo), std::fabs(p_hi))) {
      alike = true;
      break;
    }
    guarded([&] {
      for (size_t i = 0; p.scalar && i < p.count; ++i) {
        const double v = value(i);
        if (!drawn(i) || !std::isfinite(v)) continue;
        if (v < p_lo)
          counts[kBins] += 1;
        else if (v > p_hi)
          counts[kBins + 1] += 1;
        else
          counts[int(std::min(kBins - 1.0, (0.5 * v - 0.5 * p_lo) / (0.5 * width)))] += 1;
      }
    });
    double unused_lo = lo, unused_hi = hi;
    if (collectives)
      guarded.agreed(collectives->reduce_range(guarded.ok(), unused_lo, unused_hi, counts));
    double total = 0;
    for (double c : counts) total += c;
    int first = 0, last = kBins - 1;
    for (double below = counts[kBins]; first < kBins - 1 && below + counts[first] <= kTail * total;
         ++first)
      below += counts[first];
    for (double above = counts[kBins + 1]; last > first && above + counts[last] <= kTail * total;
         --last)
      above += counts[last];
    const double next_lo = p_lo + first * width, next_hi = p_lo + (last + 1) * width;
    p_lo = next_lo, p_hi = next_hi;
    if (round >= 3 && last - first > 1) break;
  }
  // Both percentiles in one or two of the finest bins: nearly all values alike (a lattice with
  // one atom displaced). Their whole range, which the next frames fill, not a sliver of it.
  if (alike || !(p_hi - p_lo > 2 * width)) p_lo = lo, p_hi = hi;
  a.scalar_min = p_lo, a.scalar_max = p_hi;
  range_set_ = true;
  char numbers[160];
  std::snprintf(numbers, sizeof numbers,
                "range %.6g .. %.6g (1st to 99th percentile; all values %.6g .. %.6g)", p_lo, p_hi,
                lo, hi);
  range_found_ = "color_by " + settings_.color_by + " auto: " + numbers + ", kept for the run";
}

const FrameImage& FramePipeline::draw(const ViewSettings& view) {
  return *draw_with(view, /*later=*/false);
}

void FramePipeline::draw_later(const ViewSettings& view) {
  draw_with(view, /*later=*/true);
}

// The camera and style of `view` for this frame.
void FramePipeline::view_camera(const ViewSettings& view, Camera& camera,
                                RenderStyle& style) const {
  // Supersampled: drawn at the factor times the size (resolve_samples averages it down).
  const int f = sample_factor(settings_);
  camera = make_camera(view, framing_, f * settings_.width, f * settings_.height, &framed_bounds_,
                       room_);
  style = settings_.style;
  style.mean_radius = float(mean_radius_);
  style.max_radius = max_radius_;
  if (!have_volume_) style.ao = AoMode::off;
  if (parallel_ || transparent()) style.read_depth = true;  // compositing, transparency need it
}

void FramePipeline::transparent_depths(DepthsPass pass, const ViewSettings& view,
                                       const std::vector<float>& depth, TransparentDepths& depths) {
  const auto t = Clock::now();
  Camera camera;
  RenderStyle style;
  view_camera(view, camera, style);
  renderer_->transparent_depths(pass, transparent_.data(), transparent_.size(), &transparent_bonds_,
                                global_, camera, style, depth, depths);
  // The view's first pass starts its time.
  transparent_ms_ = (pass == DepthsPass::span ? 0 : transparent_ms_) + ms_since(t);
}

void FramePipeline::transparent_sums(const ViewSettings& view, const std::vector<float>& depth,
                                     const TransparentDepths& depths, TransparentSums& sums) {
  const auto t = Clock::now();
  Camera camera;
  RenderStyle style;
  view_camera(view, camera, style);
  renderer_->transparent_sums(transparent_.data(), transparent_.size(), spheres_.data(),
                              spheres_.size(), &transparent_bonds_, global_, camera, style, depth,
                              depths, sums);
  transparent_ms_ += ms_since(t);
}

void FramePipeline::transparent_sums(const ViewSettings& view, const std::vector<float>& depth,
                                     TransparentSums& sums) {
  transparent_depths(DepthsPass::span, view, depth, depths_);
  transparent_depths(DepthsPass::layers, view, depth, depths_);
  transparent_sums(view, depth, depths_, sums);
}

// The picture (null: left on the GPU, `later`).
const FrameImage* FramePipeline::draw_with(const ViewSettings& view, bool later) {
  Camera camera;
  RenderStyle style;
  view_camera(view, camera, style);
  pixel_size_ = camera.projection == Projection::orthographic
                    ? sample_factor(settings_) * camera.pixel_size
                    : 0;
  const Ellipsoid* ellipsoids = ellipsoids_.data();
  const Box* box = has_box_ ? &box_ : nullptr;
  const FrameImage* image = nullptr;
  if (later)
    renderer_->render_later(spheres_.data(), spheres_.size(), global_, camera, style, box,
                            ellipsoids, ellipsoids_.size(), &bonds_);
  else
    image = &renderer_->render(spheres_.data(), spheres_.size(), global_, camera, style, box,
                               ellipsoids, ellipsoids_.size(), &bonds_);
  const double volume_ms = times_.gpu.volume;
  times_.gpu = renderer_->times();
  times_.gpu.volume = volume_ms;
  return image;
}

}  // namespace osao
