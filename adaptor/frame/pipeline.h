// One frame from particle arrays to a picture: pack (and splat the density volume) in one pass,
// volume to the GPU (or built there), camera, draw, read back. Shared by osao-render and the
// in-situ adaptor, so both make the same picture from the same settings.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "config/settings.h"
#include "particles.h"
#include "sphere_renderer.h"

namespace osao {

class Annotations;

struct FrameTimes {
  double pack = 0;    // the pack passes over the particles, with the CPU volume splat
  double reduce = 0;  // the collectives: bounds and volume summed over ranks (waits included)
  double mips = 0;    // the mip pyramid of a CPU volume
  StageTimes gpu;  // volume upload or build (of prepare), cull, upload, draw, read back (of draw)
  double volume() const { return pack + reduce + mips + gpu.volume; }  // all of prepare
  // The parts by name, as the manifest lists them: those of prepare (only where `with_volume`:
  // a frame's first view), then those of this view's draw.
  std::vector<std::pair<const char*, double>> parts(bool with_volume) const;
};

// The radii of the particles, summed exactly: each radius as a float, its 24-bit mantissa added
// into the bucket of its exponent (integers), so that the sum, and the mean that sets the
// automatic volume resolution, are the same for any split of the particles over ranks and any
// order. A sum of doubles was not: on 1 rank and on 4 it differed in its last bits, and the
// grid with it (the voxel count is rounded from it), when the radii were not all alike.
struct RadiusSum {
  static constexpr int kLowest = -148, kHighest = 128;  // frexpf's exponents of positive floats
  static constexpr int kBuckets = kHighest - kLowest + 1;
  std::array<int64_t, kBuckets> mantissas{};
  int64_t count = 0;
  void add(double radius, int64_t times = 1);
  // The mean radius (the sum rounded once, from the buckets in their order), or `otherwise`
  // where none was added.
  double mean(double otherwise) const;
};

// What the ranks of a parallel run agree on within a frame (implemented with MPI by the
// adaptor; absent for one process). Each call also tells whether this rank's part so far
// succeeded, and returns whether every rank's did, so that no rank is left waiting in a
// collective for one that failed.
class Collectives {
 public:
  virtual ~Collectives() = default;
  // The union of the bounds, and sums of `radius` (exact: integers) and of the particles left
  // out (`counts`). Every rank must pass the same `box` (or none): std::invalid_argument on
  // every rank if they differ.
  virtual bool reduce_bounds(bool ok, Bounds& bounds, RadiusSum& radius, PackCounts& counts,
                             const Box* box) = 0;
  // The sum of every rank's density volume, in place.
  virtual bool reduce_volume(bool ok, VolumeData& density) = 0;
  // The least `lo` and the greatest `hi` of every rank's, and the sums of `counts`, in place.
  virtual bool reduce_range(bool ok, double& lo, double& hi, std::vector<double>& counts) = 0;
  // This rank's packed particles to the rank that draws them (`renderers`), which appends them
  // to its own in rank order (the halves' atom indices shifted with their atoms); nothing moves
  // where every rank draws. Collective over the ranks of one renderer, called once every rank
  // has packed. A rendering rank that cannot take them all releases its ranks and throws; they
  // throw OtherRankFailed.
  virtual void hand_over(std::vector<Sphere>&, std::vector<Ellipsoid>&, BondSet&) {}
  // For the contact term (render/cpu/contact.h), over the ranks that draw, once they hold the
  // frame's spheres: into `near`, the spheres (of any opacity) of every other such rank within the
  // reach of this rank's (`reach` x the largest radius of any rank's spheres), and into
  // max_radius that radius (this rank's, `own`'s largest, in; every rank's out). Nothing where
  // one rank draws. False on every rank if one passed ok false.
  virtual bool exchange_neighbours(bool ok, const std::vector<Sphere>& own, float reach,
                                   float& max_radius, std::vector<Sphere>& near) {
    (void)own, (void)reach, (void)max_radius;
    near.clear();
    return ok;
  }
  // Whether a rank's picture is composited with other ranks' (its depth then read back).
  virtual bool composites() const { return true; }
};

// Thrown on every rank when another rank failed in a frame.
struct OtherRankFailed : std::runtime_error {
  OtherRankFailed() : std::runtime_error("another MPI rank failed this frame (it reports why)") {}
};

class FramePipeline {
 public:
  // `renders` false: a rank whose particles another rank draws (NodeRenderers); it packs and
  // hands them over in prepare, and makes no GL context (draw, fetch: nothing to do).
  explicit FramePipeline(const Settings& settings, int device_index = 0, bool renders = true);

  // Renders this frame's particles. `box`: the simulation box, if there is one (framing,
  // volume domain, periodic wrap, outline); else the particles' bounds frame the picture.
  // With `collectives`, the bounds and the volume are global (every rank's particles), so all
  // ranks use the same camera and depth range and shade with the same occlusion; the picture
  // holds this rank's particles only, with depth, ready for compositing. The picture stays
  // valid until the next call. The same as prepare, then draw from the settings' view.
  const FrameImage& render(const ParticleView& particles, const Box* box,
                           Collectives* collectives = nullptr);
  // The part of a frame that does not depend on the camera: packing, bounds and the density
  // volume (on the CPU or the GPU, as `volume_gen` says), handed to the renderer; nothing is
  // drawn (bench/table10's "volume only" is this alone). `box` is copied; the particles are not
  // read after the call.
  void prepare(const ParticleView& particles, const Box* box, Collectives* collectives = nullptr);
  // Draws the prepared frame from `view` (any number of times per prepare: one per view).
  const FrameImage& draw(const ViewSettings& view);
  // The same, with the picture left on the GPU until fetch() (SphereRenderer::render_later):
  // returns without waiting for the GPU to draw. times() are this call's; the wait is fetch's.
  void draw_later(const ViewSettings& view);
  // The oldest picture of draw_later (valid until the next draw or fetch); fetch_ms() is the time
  // it waited for the GPU and copied the pixels.
  const FrameImage& fetch() { return renderer_->fetch(); }
  double fetch_ms() const { return renderer_->fetch_ms(); }
  bool renders() const { return renderer_.has_value(); }
  // `zoom fit` and `zoom box` leave the bands that `overlays` take (legend, corner labels, scale
  // bar) free of particles, from the next framing on; null: the whole picture is theirs. Every
  // rank that draws must be given alike, so that all frame the same.
  void leave_room_for(Annotations* overlays) { overlays_ = overlays; }
  // The renderer's picture left on the GPU: finished already (a software rasterizer's), and
  // dropped; false and nothing on a rank that does not draw.
  bool pending_ready() const { return renderer_ && renderer_->pending_ready(); }
  void drop_pending() {
    if (renderer_) renderer_->drop_pending();
  }

  const FrameTimes& times() const { return times_; }

  // Whether the frame has transparent spheres (`opacity`), on any rank: each view's picture then
  // takes transparent_sums and blend_transparent (transparency.h), on every rank. They are left
  // out of draw's picture, which has the depth they are tested against.
  bool transparent() const { return counts_.transparent > 0; }
  // This rank's transparent spheres seen from `view` in front of `depth`, the view distances of
  // the finished opaque picture (rank 0's composited one under MPI), in transparency.h's three
  // passes: their span, their layers, their sums, each with the depths of every rank's before it
  // (combined by the caller). Milliseconds of the last view's three in transparent_ms().
  void transparent_depths(DepthsPass pass, const ViewSettings& view,
                          const std::vector<float>& depth, TransparentDepths& depths);
  void transparent_sums(const ViewSettings& view, const std::vector<float>& depth,
                        const TransparentDepths& depths, TransparentSums& sums);
  // All three, for one process (no other rank's depths to combine).
  void transparent_sums(const ViewSettings& view, const std::vector<float>& depth,
                        TransparentSums& sums);
  double transparent_ms() const { return transparent_ms_; }

  // What the last frame left out or drew grey, over all ranks with `collectives`.
  const PackCounts& counts() const { return counts_; }
  // `color_by ... auto`: the range found by this frame (the first whose values are not all one),
  // as a line for the log; "" on every other frame.
  const std::string& scalar_range_found() const { return range_found_; }
  // The colours as the frames use them (color_by auto: with the range found).
  const Appearance& appearance() const { return settings_.appearance; }
  // Type `type`'s colour and radius for the frames from now on, each where the settings give
  // none (a `color` or `radius` of theirs stays): osao-render's XYZ names that are elements,
  // which a frame may name first at any point of the files.
  void set_type_look_where_unset(int type, const Rgb& color, float radius);
  // World units per pixel of the last view's written picture (averaged down from the drawn
  // one's); 0 for a perspective view, whose scale changes with depth.
  double pixel_size() const { return pixel_size_; }
  SphereRenderer& renderer() { return *renderer_; }
  // The last frame's volume (the renderer holds it where its CPU cone pass reads it).
  const DensityVolume& volume() const {
    const DensityVolume* held = renderer_ ? renderer_->cpu_volume() : nullptr;
    return held ? *held : volume_;
  }

 private:
  struct Guard;
  double mean_of(const RadiusSum& radius) const;  // their mean, or the default radius
  VolumeGrid volume_grid(const Box* box, const Bounds& bounds, double mean_radius) const;
  void gpu_volume(const VolumeGrid& grid, Collectives* collectives, Guard& guarded);
  void keep(const Box* box, const Bounds& global, double mean_radius, bool have_volume,
            bool parallel);
  void frame(const Box* box, const Bounds& global);
  void scalar_range(const ParticleView& particles, Collectives* collectives, Guard& guarded);
  const FrameImage* draw_with(const ViewSettings& view, bool later);
  void view_camera(const ViewSettings& view, Camera& camera, RenderStyle& style) const;
  Settings settings_;
  std::optional<SphereRenderer> renderer_;  // absent on a rank that hands its particles over
  std::vector<Sphere> spheres_;
  std::vector<Sphere> transparent_;  // the spheres less than opaque, out of spheres_
  // The contact term's: other drawing ranks' spheres near this one's, then this rank's
  // see-through ones (the occluders besides the opaque spheres drawn), and the largest radius of
  // every rank's.
  std::vector<Sphere> neighbours_;
  float max_radius_ = 0;
  BondSet transparent_bonds_;  // the half bonds at them, out of bonds_
  double transparent_ms_ = 0;
  TransparentDepths depths_;           // the one-process transparent_sums', reused
  std::vector<Ellipsoid> ellipsoids_;  // particles with a shape (pack_ellipsoids)
  BondSet bonds_;                      // half bonds (pack_bonds), with `bond` on
  DensityVolume volume_;
  DensityVolume whole_;  // one rank with a box: splatted with the pack, over the whole box
  SplatScratch scratch_;
  FrameTimes times_;
  // What prepare leaves for draw.
  Bounds global_;         // every rank's spheres
  Box framing_;           // what the camera frames: the box, or the global bounds
  bool framed_ = false;   // framing_ is set (and kept, unless it follows)
  Bounds framed_bounds_;  // the particles of that frame, which `zoom box` fits too
  Annotations* overlays_ = nullptr;
  Inset room_;  // the overlays' bands as that frame found them, kept with the framing
  bool has_box_ = false;
  Box box_;
  bool have_volume_ = false, parallel_ = false;
  double mean_radius_ = 0.5;
  PackCounts counts_;
  double pixel_size_ = 0;
  bool range_set_ = false;   // color_by auto: the range is known
  std::string range_found_;  // said once, by the frame that found it
};

// Type `type`'s colour and radius where neither a keyword nor a default of the tool set them
// (an element's look for a name that is one).
void set_type_look_where_unset(Appearance& appearance, int type, const Rgb& color, float radius);

// The warning for a cell whose tilt is more than kLargeTilt of its edges ("" if not): the picture
// frames the whole sheared cell, in which the particles (wrapped into it) are a thin streak or a
// speck; at 1e20 not one pixel was lit, without a word.
constexpr double kLargeTilt = 5;
std::string large_tilt(const Box& box);
// Why a cell tilted by more than kMaxTilt of its edges cannot be drawn ("" if it can): the
// sheared cell's bounds leave its edges to rounding (the wrapping divides by them), and the
// particles spread over it to a float's. A host's garbage (osao_box refuses it on the cell's own
// edges, box_of) or a file's.
constexpr double kMaxTilt = 1e4;
std::string tilt_refused(const Box& box);

// The warning for a frame's left-out particles and its cell ("" if none), each frame of a run
// (or of osao-render's files) in turn: what a run says once (types beyond the colour table,
// color_by values that are no number, a frame where none of the particles is drawn, a cell
// tilted by many edges) only the first time.
class LeftOut {
 public:
  // `map`: the color_by map, whose no-value colour is named; `box`: the frame's, or null.
  std::string message(const PackCounts& counts, Colormap map, const Box* box);

 private:
  bool unknown_types_said_ = false, no_values_said_ = false, none_drawn_said_ = false;
  bool large_tilt_said_ = false;
};

// The region the density volume covers. By default what is drawn: the box grown by one automatic
// voxel edge (`voxel_diameters` mean diameters) on every side (particles a little outside it are
// drawn where they are), never wrapped, so a periodic box's faces are lit like any surface; a
// thin axis (2-D runs) spans one diameter on each side of its middle; without a box, the
// particles' `bounds`. With `periodic` (`ao_periodic yes`), the box itself, wrapped on its
// periodic axes. A triclinic box is covered by its bounds (Box::lo, hi); it cannot be wrapped
// (std::invalid_argument with `periodic`), since the bounds' faces are not the cell's. `flat`,
// if given, is told whether an axis was thin (a layer: the cones' flat case, VolumeGrid::flat).
Box volume_domain(const Box* box, const Bounds& bounds, double mean_radius, bool periodic,
                  double voxel_diameters, bool* flat = nullptr);

// The most memory a requested `volume` may take a frame, counted as this many grids of its
// level 0: the volume and its pyramid, the renderer's copy of both (the CPU cone pass) and the
// texture, about 3.4. Not per thread: the splat has no per-thread grids (it had, and the count
// was threads + 3, which refused on 17 threads or more what `volume auto` makes on its own).
constexpr double kMaxVolumeBytes = 2.0 * (1 << 30);
constexpr int kVolumeCopies = 4;

// Throws std::invalid_argument when the requested `volume` (settings.volume_cells) needs a 3D
// texture wider than `max_edge` or more than kMaxVolumeBytes, naming the largest that fits; the
// automatic resolution always fits. FramePipeline's constructor calls it (the GL context exists
// there), so such a deck fails at set-up instead of in every frame.
void check_volume_size(const Settings& settings, int max_edge);

// The radii of the particles, added into `out`: their mean sets the automatic volume resolution
// (summed over ranks in parallel runs, so that all pick the same grid). Every particle counts,
// not a sample: a sample of each rank's first particles was another sample on every split (on
// 1 rank a third of the particles, every third one; on 4 ranks all of them), so the grid, and
// the picture, of particles of several sizes changed with the number of ranks. Radii that
// pack_spheres leaves out (not positive, or above `max_radius`) are not counted.
void radius_sum(const ParticleView& particles, const Appearance& appearance, double max_radius,
                RadiusSum& out);

}  // namespace osao
