// What the CPU takes over from a software rasterizer (llvmpipe, softpipe), where it costs less
// than the rasterizer's own passes (docs/design.md): occlusion culling with the visibility it
// finds (each pixel's sphere and depth), vertex_cones' per-sphere cone pass from a copy of the
// density volume, and for frames of spheres alone the whole shading. SphereRenderer asks plan()
// once per frame which of these take the frame; GPUs get none by default.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "ao_params.h"
#include "camera.h"
#include "cpu/contact.h"
#include "cpu/occlusion.h"
#include "density_volume.h"
#include "frame.h"
#include "style.h"
#include "transparency.h"

namespace osao {

class CpuPasses {
 public:
  explicit CpuPasses(bool software) : culling_(software), cones_(software), shading_(software) {}

  // What the CPU does of one frame.
  struct Plan {
    bool cull = false;   // culls the spheres and finds each pixel's: no GPU visibility pass
    bool cones = false;  // vertex_cones' factors, from the CPU's copy of the volume
    bool shade = false;  // the picture itself: no GL pass, no read-back
  };
  // `others`: the frame's ellipsoids and half bonds, which only the GL passes draw.
  Plan plan(AoMode ao, const RenderStyle& style, const Camera& camera, size_t others,
            bool outline) const;

  // The switches, all on for software rasterizers (tests and benchmarks turn them off).
  // Culling: orthographic views only; the cone pass: the 18-cone case of four cones tilted 45
  // degrees; the shading: culled spheres with no ellipsoids, no bonds and no outline, `ao off` or
  // vertex_cones with the CPU's cone pass.
  void set_culling(bool on) { culling_ = on; }
  bool culling() const { return culling_; }
  void set_cones(bool on) { cones_ = on; }
  bool cones() const { return cones_; }
  void set_shading(bool on) { shading_ = on; }
  bool shading() const { return shading_; }

  // The volume the cone pass reads: with it on, the renderer's volumes are kept here (a copy,
  // or `volume`'s buffers in exchange for those of the one held), null otherwise.
  const DensityVolume* keep(const DensityVolume& volume);
  const DensityVolume* exchange(DensityVolume& volume);
  void drop_volume() { has_volume_ = false; }
  const DensityVolume* volume() const { return has_volume_ ? &volume_ : nullptr; }

  // Culls `count` spheres (and the bounding spheres of the ellipsoids and of the half bonds,
  // which hide only what their inscribed spheres hide) and points `spheres` at those kept, in
  // their order; ellipsoid_shown and bond_shown tell which ellipsoids and halves are.
  void cull(const Sphere*& spheres, size_t& count, const Ellipsoid* ellipsoids,
            size_t ellipsoid_count, const BondSet* bonds, const Camera& camera);
  bool ellipsoid_shown(size_t k) const { return culler_.shown(culled_spheres_ + k); }
  bool bond_shown(size_t k) const { return culler_.shown(culled_bonds_from_ + k); }
  const OcclusionCuller& culler() const { return culler_; }

  // vertex_cones' six factors of each sphere (cone_ambient), valid until the next call.
  const std::vector<uint32_t>& sphere_ambient(const AoParams& ao, const Sphere* spheres,
                                              size_t count);
  // vertex_cones' contact term: the neighbours of the spheres `visible` (the culled ones, or the
  // see-through ones) among all of the frame's spheres, for the next shade or add_transparent
  // (style.contact > 0). `more`: the occluders besides `all` (SphereRenderer::set_neighbours).
  void find_contacts(const Sphere* all, size_t count, const std::vector<Sphere>& more,
                     const Sphere* visible, size_t visible_count, float range, float max_radius,
                     const Bounds& lattice);
  const ContactLists& contacts() const { return contacts_; }
  // The culled spheres' pixels in the rectangle (GL window coordinates) shaded into `out`, as
  // the GPU's passes and their read-back would leave them; `ao` null: no ambient occlusion,
  // else vertex_cones from the last sphere_ambient.
  void shade(const Sphere* spheres, size_t count, const AoParams* ao, int x, int y, int width,
             int height, const Camera& camera, const RenderStyle& style, FrameImage& out) const;
  // The transparent spheres' span or layers (transparency.h) taken into `depths` (min and max,
  // or sums: over what GL took already), and with the combined depths their sums added into
  // `sums`, for the frames whose spheres plan() has the CPU shade (its `shade` with no others
  // and no outline); `ao` as for shade, the factors those of the last sphere_ambient (of these
  // spheres).
  void take_transparent_depths(DepthsPass pass, const Sphere* spheres, size_t count,
                               const float* opaque_depth, const Camera& camera,
                               TransparentDepths& depths) const;
  // `contacts`: with the contact term, from the last find_contacts (of these spheres).
  void add_transparent(const Sphere* spheres, size_t count, const AoParams* ao,
                       const float* opaque_depth, const TransparentDepths& depths,
                       const Camera& camera, const RenderStyle& style, bool contacts,
                       TransparentSums& sums) const;

 private:
  bool culling_, cones_, shading_;
  DensityVolume volume_;
  bool has_volume_ = false;
  OcclusionCuller culler_;
  std::vector<Sphere> visible_;
  std::vector<Sphere> together_;     // spheres, then the ellipsoids' bounding spheres
  std::vector<float> inner_radius_;  // of the ellipsoids in that cull: their smallest semi-axis
  size_t culled_spheres_ = 0;        // the spheres before the bounding spheres in that cull
  size_t culled_bonds_from_ = 0;     // where the half bonds' bounding spheres start in it
  std::vector<uint32_t> ambient_;
  ContactLists contacts_;
};

}  // namespace osao
