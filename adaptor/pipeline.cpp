#include "pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace osao {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}
}  // namespace

double typical_radius(const ParticleView& p, const Appearance& a) {
  auto type_radius = [&](int32_t t) {
    return t >= 0 && size_t(t) < a.type_radius.size() && a.type_radius[t] > 0 ? a.type_radius[t]
                                                                              : a.default_radius;
  };
  if (p.count == 0) return a.default_radius;
  const size_t samples = std::min<size_t>(p.count, 1024), step = p.count / samples;
  double sum = 0;
  size_t n = 0;
  for (size_t k = 0; k < samples; ++k) {
    size_t i = k * step;
    double r;
    if (p.radius) {
      const char* at = static_cast<const char*>(p.radius) + i * p.radius_stride;
      r = p.real == Real::f64 ? *reinterpret_cast<const double*>(at)
                              : *reinterpret_cast<const float*>(at);
    } else {
      r = type_radius(p.type ? *reinterpret_cast<const int32_t*>(
                                   reinterpret_cast<const char*>(p.type) + i * p.type_stride)
                             : 1);
    }
    if (std::isfinite(r) && r > 0) sum += r, ++n;
  }
  return n ? sum / n : a.default_radius;
}

FramePipeline::FramePipeline(const Settings& settings, int device_index)
    : settings_(settings), renderer_(device_index) {
  settings_.style.read_depth = settings_.depth_channel;
  settings_.style.read_ambient = settings_.ambient_channel;
}

const FrameImage& FramePipeline::render(const ParticleView& particles, const Box* box) {
  const Settings& s = settings_;
  const bool ao = s.style.ao != AoMode::off;
  const bool cpu_volume = ao && s.volume_gen == VolumeGenerator::cpu;

  // The volume's domain is the box; without one, the particles' bounds, which a first pass finds.
  Box domain;
  Bounds bounds;
  if (box) {
    domain = *box;
  } else if (cpu_volume) {
    bounds = pack_spheres(particles, s.appearance, spheres_);
    domain.lo = bounds.lo, domain.hi = bounds.hi;
  }
  auto t0 = Clock::now();
  if (cpu_volume && (box || !bounds.empty())) {
    volume_.grid =
        make_volume_grid(domain, typical_radius(particles, s.appearance), s.volume_cells, s.splat);
    bounds = pack_spheres(particles, s.appearance, spheres_, &volume_, 1, &scratch_);
  } else {
    bounds = pack_spheres(particles, s.appearance, spheres_);
    if (!box) domain.lo = bounds.lo, domain.hi = bounds.hi;
  }
  times_.pack = ms_since(t0);

  if (cpu_volume && !bounds.empty()) {
    renderer_.set_volume(volume_);
  } else if (ao && !bounds.empty()) {
    VolumeGrid grid =
        make_volume_grid(domain, typical_radius(particles, s.appearance), s.volume_cells, s.splat);
    renderer_.build_volume(spheres_.data(), spheres_.size(), grid);
  }

  Box framing = domain;
  if (!box && !bounds.empty()) framing.lo = bounds.lo, framing.hi = bounds.hi;
  Camera camera = make_camera(s.view, framing, s.width, s.height);
  RenderStyle style = s.style;
  if (bounds.empty()) style.ao = AoMode::off;
  const FrameImage& image =
      renderer_.render(spheres_.data(), spheres_.size(), bounds, camera, style, box);
  times_.gpu = renderer_.times();
  return image;
}

}  // namespace osao
