#include "cpu/cpu_passes.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "cpu/cones.h"
#include "cpu/shading.h"
#include "lights.h"

namespace osao {

CpuPasses::Plan CpuPasses::plan(AoMode ao, const RenderStyle& style, const Camera& camera,
                                size_t others, bool outline) const {
  Plan p;
  p.cull = culling_ && camera.projection == Projection::orthographic;
  p.cones = cones_ && has_volume_ && ao == AoMode::vertex_cones && style.cone_count == 4 &&
            std::abs(style.cone_tilt - 45) < 1e-3f;
  p.shade = shading_ && p.cull && others == 0 && !outline &&
            (ao == AoMode::off || (ao == AoMode::vertex_cones && p.cones));
  return p;
}

const DensityVolume* CpuPasses::keep(const DensityVolume& volume) {
  if (!cones_) return drop_volume(), nullptr;
  volume_ = volume;
  has_volume_ = true;
  return &volume_;
}

const DensityVolume* CpuPasses::exchange(DensityVolume& volume) {
  if (!cones_) return drop_volume(), nullptr;
  std::swap(volume_, volume);
  has_volume_ = true;
  return &volume_;
}

void CpuPasses::cull(const Sphere*& spheres, size_t& count, const Ellipsoid* ellipsoids,
                     size_t ellipsoid_count, const BondSet* bonds, const Camera& camera) {
  const size_t bond_count = bonds ? bonds->halves.size() : 0;
  if (ellipsoid_count == 0 && bond_count == 0) {
    culler_.cull(spheres, count, camera, visible_);
    spheres = visible_.data();
    count = visible_.size();
    return;
  }
  together_.assign(spheres, spheres + count);
  inner_radius_.clear();
  for (size_t k = 0; k < ellipsoid_count; ++k) {
    const Ellipsoid& e = ellipsoids[k];
    Sphere b = e.sphere;
    b.radius = e.bounding_radius();
    together_.push_back(b);
    inner_radius_.push_back(std::min({e.shape[0], e.shape[1], e.shape[2]}));
  }
  for (size_t k = 0; k < bond_count; ++k) {
    // About the half's middle: the sphere through its round caps' tips, and the one inside it.
    const Bond& h = bonds->halves[k];
    const Sphere& a = bonds->atoms[h.atom];
    const float d[3] = {h.end[0] - a.x, h.end[1] - a.y, h.end[2] - a.z};
    const float half = 0.5f * std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    together_.push_back(
        Sphere{a.x + 0.5f * d[0], a.y + 0.5f * d[1], a.z + 0.5f * d[2], half + h.radius, 0});
    inner_radius_.push_back(std::min(half, h.radius));
  }
  culler_.cull(together_.data(), together_.size(), camera, visible_, count, inner_radius_.data());
  // The spheres keep their order: those shown come first, then the others' bounds.
  size_t shown = visible_.size();
  for (size_t k = count; k < together_.size(); ++k) shown -= culler_.shown(k);
  visible_.resize(shown);
  culled_spheres_ = count;
  culled_bonds_from_ = count + ellipsoid_count;
  spheres = visible_.data();
  count = visible_.size();
}

const std::vector<uint32_t>& CpuPasses::sphere_ambient(const AoParams& ao, const Sphere* spheres,
                                                       size_t count) {
  ambient_.resize(2 * count);
  cone_ambient(volume_, ao, spheres, count, ambient_.data());
  return ambient_;
}

void CpuPasses::find_contacts(const Sphere* all, size_t count, const std::vector<Sphere>& more,
                              const Sphere* visible, size_t visible_count, float range,
                              float max_radius, const Bounds& lattice) {
  const float lo[3] = {float(lattice.lo[0]), float(lattice.lo[1]), float(lattice.lo[2])};
  const float hi[3] = {float(lattice.hi[0]), float(lattice.hi[1]), float(lattice.hi[2])};
  osao::find_contacts(all, count, visible, visible_count, range, max_radius, contacts_, lo, hi,
                      more.data(), more.size());
}

void CpuPasses::shade(const Sphere* spheres, size_t count, const AoParams* ao, int x, int y,
                      int width, int height, const Camera& camera, const RenderStyle& style,
                      FrameImage& out) const {
  ShadingInput in;
  in.spheres = spheres;
  in.ids = culler_.ids().data();
  in.front = culler_.fronts().data();
  in.x = x, in.y = y, in.width = width, in.height = height;
  if (count == 0) in.width = in.height = 0;  // nothing to look up
  if (ao) {
    in.sphere_ambient = ambient_.data();
    in.volume = &volume_;
    in.ao = *ao;
    if (style.contact > 0) in.contacts = &contacts_, in.contact_strength = style.contact_strength;
  }
  shade_on_cpu(in, camera, style, dump_image_lights(style), out);
}

void CpuPasses::take_transparent_depths(DepthsPass pass, const Sphere* spheres, size_t count,
                                        const float* opaque_depth, const Camera& camera,
                                        TransparentDepths& depths) const {
  TransparentInput in;
  in.spheres = spheres, in.count = count;
  in.opaque_depth = opaque_depth;
  transparent_depths_on_cpu(in, camera, pass, depths);
}

void CpuPasses::add_transparent(const Sphere* spheres, size_t count, const AoParams* ao,
                                const float* opaque_depth, const TransparentDepths& depths,
                                const Camera& camera, const RenderStyle& style, bool contacts,
                                TransparentSums& sums) const {
  TransparentInput in;
  in.spheres = spheres, in.count = count;
  if (ao) in.sphere_ambient = ambient_.data(), in.volume = &volume_, in.ao = *ao;
  if (ao && contacts) in.contacts = &contacts_, in.contact_strength = style.contact_strength;
  in.opaque_depth = opaque_depth, in.depths = depths.planes.data();
  transparent_on_cpu(in, camera, style, dump_image_lights(style), sums);
}

}  // namespace osao
