// The simulation's particle arrays as the renderer reads them, without copying: pointers, byte
// strides and element types; and the one pass that packs them into the GPU's sphere buffer.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "density_volume.h"
#include "frame.h"
#include "osao_export.h"
#include "palette.h"
#include "splat.h"

namespace osao {

enum class Real { f64, f32 };

// Borrowed bonds: `count` pairs of 0-based indices into a ParticleView's arrays, pair k the two
// int32 at byte k x `stride` of `atoms`; optional bond types (0: a deleted bond, not drawn; a
// negative type, LAMMPS's bond turned off, is drawn as its positive one). Indices from the
// view's count up to count + ghost_count are ghosts: copies of other ranks' particles that the
// arrays hold after the rank's own (as LAMMPS keeps them), read for the bond's direction only.
// A bond's half is drawn at each of its own atoms, so a bond across ranks is passed by both.
struct BondView {
  size_t count = 0;
  size_t ghost_count = 0;
  const int32_t* atoms = nullptr;
  size_t stride = 2 * sizeof(int32_t);
  const int32_t* type = nullptr;  // absent: every bond is type 1
  size_t type_stride = sizeof(int32_t);
};

// Borrowed arrays of `count` particles. Positions: x, y and z each at their own pointer and
// byte stride (AoS like LAMMPS x[i][3]: y = x + 8 bytes, z = x + 16, stride 24). Optional arrays
// are null when absent.
struct ParticleView {
  size_t count = 0;
  Real real = Real::f64;  // element type of positions and radii
  const void* x = nullptr;
  const void* y = nullptr;
  const void* z = nullptr;
  size_t position_stride = 0;
  const int32_t* type = nullptr;  // 1-based types; absent: every particle is type 1
  size_t type_stride = sizeof(int32_t);
  const void* radius = nullptr;  // per-particle radius; absent: by type
  size_t radius_stride = 0;
  const void* scalar = nullptr;  // the value Appearance::color_by_scalar maps to colour
  size_t scalar_stride = 0;
  const uint8_t* mask = nullptr;  // non-zero: draw; absent: draw all
  size_t mask_stride = 1;
  // Ellipsoids: three semi-axes per particle (element type `real`); a particle whose three are
  // all zero is a sphere. Absent: all are spheres.
  const void* shape = nullptr;
  size_t shape_stride = 0;
  const void* orientation = nullptr;  // unit quaternions w, x, y, z; absent: the identity
  size_t orientation_stride = 0;
  // Per-particle opacity, 0 (not drawn) to 1 (opaque); a negative or NaN value, or none: the
  // type's (Appearance::type_opacity). With bonds it covers the ghosts too, as the mask does.
  const float* opacity = nullptr;
  size_t opacity_stride = sizeof(float);
  BondView bonds;  // drawn where Appearance::bonds says; absent: none
};

// How bonds look: `dump image`'s `bond COLOR WIDTH`, `bcolor` and `bdiam`.
struct BondLooks {
  bool draw = false;     // `bond none`, osao's default (docs/deck.md)
  bool by_type = false;  // `bond type ...`: each bond the colour of its type; else each half
                         // its atom's (`bond atom ...`)
  enum class Width { number, atom, type } width = Width::number;
  double diameter = 0.5;             // `bond ... D` (dump image's default)
  std::vector<Rgb> type_color;       // `bcolor T C` (index 0 unused); unset entries: palette
  std::vector<float> type_diameter;  // `bdiam T D`; <= 0: `diameter`
};

// `slice`: a plane through `point` with unit `normal`. Width 0 keeps the particles whose centre
// lies on the side the normal points to (LAMMPS's `region plane`), a width the ones within half
// of it of the plane. What a slice removes is neither drawn nor counted in the AO, as `opacity 0`.
struct Slice {
  double point[3] = {0, 0, 0};
  double normal[3] = {0, 0, 1};
  double width = 0;
  bool keeps(double x, double y, double z) const {
    const double d =
        (x - point[0]) * normal[0] + (y - point[1]) * normal[1] + (z - point[2]) * normal[2];
    return width > 0 ? std::abs(d) <= 0.5 * width : d >= 0;
  }
};

// How types look: colour and radius per type (index 0 unused), with defaults beyond the tables.
struct Appearance {
  std::vector<Rgb> type_color;     // empty entries fall back to default_type_color
  std::vector<float> type_radius;  // <= 0: default_radius
  // `opacity TYPE A`: 1 opaque (unset entries, < 0, are), 0 not drawn; between, the sphere is
  // drawn see-through (transparency.h) and counts that much in the density volume.
  std::vector<float> type_opacity;
  float default_radius = 0.5f;   // `dump image`'s default diameter is 1
  bool color_by_scalar = false;  // `color_by scalar MAP MIN MAX`: colour from the scalar
  Colormap colormap = Colormap::viridis;
  double scalar_min = 0, scalar_max = 1;
  // `color_by NAME MAP auto`: MIN and MAX from the first frame whose values are not all one
  // (FramePipeline::scalar_range); until then every particle takes the map's middle.
  bool scalar_auto = false;
  BondLooks bonds;
  std::vector<Slice> slices;  // all of them keep a particle that is drawn
};

// What pack_spheres left out or drew differently, by reason (docs/reliability.md).
struct PackCounts {
  size_t nonfinite = 0;     // a coordinate NaN, infinite or beyond float range: skipped
  size_t radius = 0;        // radius <= 0, non-finite, or larger than the box: skipped
  size_t outside = 0;       // beyond a non-periodic box axis by more than a box edge: skipped
  size_t unknown_type = 0;  // type outside the colour table: drawn grey, default radius
  size_t no_value = 0;      // `color_by` value NaN or infinite: colormap_no_value
  size_t drawn = 0;         // what was drawn: past the mask, and not skipped
  size_t bad_bonds = 0;     // bonds naming a particle outside the arrays: skipped
  size_t transparent = 0;   // drawn spheres less than opaque (of `drawn`): a transparent pass
  size_t halves = 0;        // half bonds drawn (two for each bond whose atoms are both drawn)
  size_t given = 0;         // particles handed over, drawn or not (the caller's count)
  size_t skipped() const { return nonfinite + radius + outside; }
};

// The largest radius of a particle's own (its radius or shape) drawn in `box`: the box's longest
// edge; without a box the float range. A type's (the deck's) may be kTypeRadiusOverBox times it.
constexpr double kTypeRadiusOverBox = 10;
OSAO_EXPORT double largest_radius(const Box* box);

// Packs the particles into `spheres` (resized to fit) and returns their bounds. Particles with a
// non-finite coordinate or a radius that is not positive and finite are left out. With `box`,
// particles are drawn where they are, also a little outside the box; beyond a side by more than
// the box's longest edge they are wrapped back on periodic axes and left out on the others (a
// fixed boundary has lost them; drawing them would stretch the depth range over the rest); radii
// above that edge are left out too. `counts`, if given, receives what was left out and why. With
// `volume` (its grid set), the same pass splats each particle's sphere volume (4/3 pi r^3), times
// `g`, over the voxel volume, into the grid: wrapped on the grid's periodic axes, clamped into
// its domain on the others. The arrays are read once: one OpenMP pass packs the spheres and
// splats them from the packed buffer in small blocks, as SplatScratch says (no grid per thread,
// no sum of grids).
OSAO_EXPORT Bounds pack_spheres(const ParticleView& particles, const Appearance& appearance,
                                std::vector<Sphere>& spheres, DensityVolume* volume = nullptr,
                                float g = 1, SplatScratch* scratch = nullptr,
                                const Box* box = nullptr, PackCounts* counts = nullptr);

// The ellipsoids of `particles` (those with a non-zero shape; pack_spheres leaves them out) into
// `ellipsoids` (resized to fit), with their bounds (centres grown by the largest semi-axis). A
// semi-axis that is not positive and finite, or larger than the box, leaves the particle out
// (counted as a radius), so does a quaternion that is not finite or zero (counted as a
// non-finite coordinate); placement as pack_spheres. With `volume`, each ellipsoid's volume is
// added to its grid as that of a sphere of equal volume. `counts` is added to, not reset: call
// after pack_spheres. One serial pass (ellipsoid runs are small); nothing when there is no shape.
OSAO_EXPORT Bounds pack_ellipsoids(const ParticleView& particles, const Appearance& appearance,
                                   std::vector<Ellipsoid>& ellipsoids,
                                   DensityVolume* volume = nullptr, float g = 1,
                                   const Box* box = nullptr, PackCounts* counts = nullptr);

// The bonds of `particles` (ParticleView::bonds) as half bonds (frame.h) into `out`: each bond
// between two particles that pack_spheres draws (both past the mask) is two halves, each from
// its atom to the midpoint of the minimum image on the box's periodic axes, so that a bond across
// a periodic face is drawn at both of its atoms and never across the box (a ghost atom's half is
// its own rank's). Returns the halves' bounds; a bond naming an index outside the arrays is left
// out and counted in `counts` (added to, as pack_ellipsoids).
OSAO_EXPORT Bounds pack_bonds(const ParticleView& particles, const Appearance& appearance,
                              BondSet& out, const Box* box = nullptr, PackCounts* counts = nullptr);

}  // namespace osao
