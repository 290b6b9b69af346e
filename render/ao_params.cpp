#include <algorithm>
#include <cmath>

#include "ao_params.h"
#include "density_volume.h"
#include "style.h"
#include "volume_texture.h"

namespace osao {

namespace {

// The cone modes' attenuation at `strength 1`, relative to a random packing's 3 / (4 r), and the
// power their mean visibility is raised to (cone_power): together the pair that matched the
// ray-traced reference best over the AO suite (bench/RESULTS.md, "The cones' tone curve"). A
// strong attenuation makes each cone nearly open or shut, as each of the reference's rays is;
// the power < 1 then lifts the level (a cone that one dense sample shuts counts as wholly
// blocked). Alone, neither does: 0.54 with no power was the best level that kept the mean error
// at most ssao's ("Five cone levels and a voxel budget").
constexpr double kConeStrength = 1.62;
constexpr float kConePower = 0.6f;
// Over a layer (a 2-D run), times this: the cones darkened five 2-D stock decks by 0.04-0.05
// against the reference; at 0.6 the mean error is below ssao's on all five (bench/RESULTS.md,
// "The 2-D calibration"; with the tone curve colloid and micelle barely change between 0.4 and
// 1, the held-out obstacle scores better at 0.6).
constexpr double kFlatConeStrength = 0.6;

}  // namespace

AoParams ao_params(const RenderStyle& style, const VolumeGrid& g) {
  const double edge = std::cbrt(g.voxel_volume());  // distances in the style are in voxel edges
  AoParams p{};
  const glm::mat4 m = world_to_texture(g);
  for (int a = 0; a < 3; ++a) {
    p.density_scale[a] = m[a][a], p.density_offset[a] = m[3][a];
    p.density_periodic[a] = g.periodic[a];
  }
  p.ao_strength = style.ao_strength;
  p.ao_offset = float(style.ao_offset * edge);
  // At most the grid's: a volume that wraps has one (FramePipeline::volume_grid).
  p.cone_levels = std::clamp(style.cone_levels, 1, g.levels);
  p.cone_start = float(style.cone_start * edge);
  p.cone_spread = float(style.cone_spread * edge);
  p.cone_near = float(style.cone_near * edge);
  p.cone_attenuation = float(style.ao_strength * kConeStrength * (g.flat ? kFlatConeStrength : 1) *
                             0.75 / std::max(style.mean_radius, 1e-6f));
  p.sphere_to_density = float(4.0 / 3.0 * M_PI / g.voxel_volume());
  p.cone_power = kConePower;
  p.cone_tilt = float(style.cone_tilt * M_PI / 180);
  p.cone_tilt_weight = style.cone_tilt_weight;
  p.cone_count = style.cone_count;
  p.splat_trilinear = g.splat == Splat::trilinear;
  return p;
}

}  // namespace osao
