// One frame from particle arrays to a picture: pack (and splat the density volume) in one pass,
// volume to the GPU (or built there), camera, draw, read back. Shared by osao-render and the
// in-situ adaptor, so both make the same picture from the same settings.
#pragma once

#include <vector>

#include "particles.h"
#include "settings.h"
#include "sphere_renderer.h"

namespace osao {

struct FrameTimes {
  double pack = 0;  // pack pass, with the CPU volume splat when it is on
  StageTimes gpu;   // volume upload or build, cull, upload, draw, read back
};

class FramePipeline {
 public:
  explicit FramePipeline(const Settings& settings, int device_index = 0);

  // Renders this frame's particles. `box`: the simulation box, if there is one (framing,
  // volume domain, periodic wrap, outline); else the particles' bounds frame the picture.
  // The picture stays valid until the next call.
  const FrameImage& render(const ParticleView& particles, const Box* box);

  const FrameTimes& times() const { return times_; }
  SphereRenderer& renderer() { return renderer_; }
  const DensityVolume& volume() const { return volume_; }

 private:
  Settings settings_;
  SphereRenderer renderer_;
  std::vector<Sphere> spheres_;
  DensityVolume volume_;
  SplatScratch scratch_;
  FrameTimes times_;
};

// A radius typical of the particles (the mean over an even sample), for the automatic volume
// resolution.
double typical_radius(const ParticleView& particles, const Appearance& appearance);

}  // namespace osao
