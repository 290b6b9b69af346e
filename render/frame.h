// What the renderer draws from and what it gives back.
#pragma once

#include <algorithm>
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

// An ellipsoid (48 bytes): its volume-equivalent sphere first, laid out as a Sphere, so that the
// density volume and the per-sphere occlusion treat it as that sphere; then its shape.
struct Ellipsoid {
  Sphere sphere;   // centre, radius of the sphere of equal volume (cbrt(a b c)), colour
  float shape[3];  // semi-axes along the body's x, y and z axes
  float quat[4];   // unit quaternion w, x, y, z: body to world rotation (LAMMPS's quat)
  float bounding_radius() const { return std::max(shape[0], std::max(shape[1], shape[2])); }
};

// Half a bond (24 bytes): a cylinder with flat caps from its atom's centre to the bond's
// midpoint, as `dump image` draws a bond in two halves. Its atom is a sphere of BondSet::atoms,
// so that the per-sphere occlusion gives each atom its factors and the half takes its atom's.
struct Bond {
  float end[3];   // the far end: the midpoint (of the minimum image, across a periodic face)
  float radius;   // of the cylinder
  uint32_t atom;  // index into BondSet::atoms
  uint32_t rgba;  // the half's colour, packed as Sphere::rgba
};

// The bonds of a frame: the halves, and the atoms they start at (each atom once).
struct BondSet {
  std::vector<Sphere> atoms;
  std::vector<Bond> halves;
  bool empty() const { return halves.empty(); }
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

// The pixels [x0, x1) x [y0, y1) of a picture (rows from the top); empty when x1 <= x0.
struct Rect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  size_t area() const { return x1 > x0 && y1 > y0 ? size_t(x1 - x0) * (y1 - y0) : 0; }
  bool meets(const Rect& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
};

}  // namespace osao
