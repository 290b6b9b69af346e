// What the renderer draws from and what it gives back.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

namespace osao {

// The packed form of one particle that the GPU draws from (20 bytes).
struct Sphere {
  float x, y, z, radius;
  uint32_t rgba;  // packed R | G << 8 | B << 16 | A << 24, as GLSL unpackUnorm4x8 reads it
};

inline uint32_t pack_rgba(float r, float g, float b, float a = 1) {
  auto c = [](float v) { return uint32_t(v <= 0 ? 0 : v >= 1 ? 255 : v * 255 + 0.5f); };
  return c(r) | c(g) << 8 | c(b) << 16 | c(a) << 24;
}

// Axis-aligned bounds of the spheres (centres grown by their radii).
struct Bounds {
  std::array<double, 3> lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                           std::numeric_limits<double>::max()};
  std::array<double, 3> hi{-std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(),
                           -std::numeric_limits<double>::max()};
  bool empty() const { return lo[0] > hi[0]; }
  void add(double x, double y, double z, double r) {
    const double p[3] = {x, y, z};
    for (int a = 0; a < 3; ++a) {
      if (p[a] - r < lo[a]) lo[a] = p[a] - r;
      if (p[a] + r > hi[a]) hi[a] = p[a] + r;
    }
  }
  void add(const Bounds& o) {
    for (int a = 0; a < 3; ++a) {
      if (o.lo[a] < lo[a]) lo[a] = o.lo[a];
      if (o.hi[a] > hi[a]) hi[a] = o.hi[a];
    }
  }
};

// A rendered image. Rows run from the top of the picture down; `depth` is the distance along the
// view direction from the camera (orthographic: from the plane through the image centre,
// negative in front of it), +infinity where no particle was hit.
struct FrameImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;   // 4 per pixel
  std::vector<float> depth;    // 1 per pixel
  std::vector<float> ambient;  // the ambient-occlusion factor per pixel, when asked for
};

}  // namespace osao
