// The lines drawn with the particles, as `dump image` draws them: the box's twelve edges (a
// triclinic cell's parallelepiped) and the x, y and z axes at the box's origin.
#pragma once

#include <array>
#include <vector>

#include <glm/glm.hpp>

#include "camera.h"
#include "scene.h"
#include "style.h"

namespace osao {

// A cylinder from `from` to `to`, in world units.
struct Segment {
  glm::dvec3 from, to;
  double radius;
  std::array<float, 3> color;
};

// The segments `style` asks for (box_outline, axes) of `box`, none for an empty box. Diameters are
// fractions of the shortest non-zero edge of the box's bounds; the axes start at the cell's origin
// moved by a tenth of the longest such edge down every axis, and run along the cell's edges, each
// `axes_length` of its edge long: x red, y green, z blue.
std::vector<Segment> outline_segments(const Box& box, const RenderStyle& style);

// Floats per vertex of the box and axes strips and caps (box.vert): view position and cap flag,
// across direction and local (s, t), colour and radius, the normal towards the camera.
constexpr int kOutlineFloats = 15;
// The segments as box.vert draws them: per segment a strip along it and a square cap at each end,
// two triangles each, kOutlineFloats per vertex, in `camera`'s view space.
std::vector<float> outline_vertices(const std::vector<Segment>& outline, const Camera& camera);

}  // namespace osao
