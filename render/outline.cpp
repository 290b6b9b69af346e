#include "outline.h"

#include <algorithm>
#include <limits>

namespace osao {

std::vector<Segment> outline_segments(const Box& box, const RenderStyle& style) {
  std::vector<Segment> out;
  if (box.empty() || !(style.box_outline || style.axes)) return out;
  // `dump image` sizes by the bounds' edges; a flat axis (2-D runs) does not count.
  double shortest = std::numeric_limits<double>::max(), longest = 0;
  for (double e : box.extent())
    if (e > 0) shortest = std::min(shortest, e), longest = std::max(longest, e);
  glm::dvec3 corner[8];
  for (int k = 0; k < 8; ++k) {
    const auto c = box.corner(k);
    corner[k] = {c[0], c[1], c[2]};
  }
  if (style.box_outline) {
    static const int edges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                     {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    const double r = 0.5 * style.box_diameter * shortest;
    for (const auto& e : edges) out.push_back({corner[e[0]], corner[e[1]], r, style.box_color});
  }
  if (style.axes) {
    const double r = 0.5 * style.axes_diameter * shortest;
    const glm::dvec3 origin = corner[0] - glm::dvec3(0.1 * longest);
    // dump image's red, green (0 128 0) and blue.
    static const std::array<float, 3> rgb[3] = {{1, 0, 0}, {0, 128 / 255.0f, 0}, {0, 0, 1}};
    const int ends[3] = {1, 2, 4};  // the cell's a, b and c edges
    for (int a = 0; a < 3; ++a) {
      const glm::dvec3 along = style.axes_length * (corner[ends[a]] - corner[0]);
      if (glm::length(along) > 0) out.push_back({origin, origin + along, r, rgb[a]});
    }
  }
  return out;
}

std::vector<float> outline_vertices(const std::vector<Segment>& outline, const Camera& camera) {
  std::vector<float> vertices;
  vertices.reserve(outline.size() * 18 * kOutlineFloats);
  for (const Segment& seg : outline) {
    const glm::dvec3 end[2] = {camera.to_view(seg.from), camera.to_view(seg.to)};
    glm::dvec2 along(end[1].x - end[0].x, end[1].y - end[0].y);
    glm::dvec2 side =
        glm::length(along) > 0 ? glm::normalize(glm::dvec2(-along.y, along.x)) : glm::dvec2(1, 0);
    // The normal across the axis towards the camera (view z when the axis lies across the view).
    glm::dvec3 facing = glm::cross(glm::dvec3(side, 0), end[1] - end[0]);
    facing = glm::length(facing) > 0 ? glm::normalize(facing) : glm::dvec3(0, 0, 1);
    if (facing.z < 0) facing = -facing;
    const double r = seg.radius;
    // A vertex at p + r (s side + t up'), where up' is view y for caps, none for the strip.
    auto push = [&](const glm::dvec3& p, double s, double t, bool cap) {
      const glm::dvec2 off = cap ? glm::dvec2(s, t) : s * side;
      for (float v : {float(p.x + r * off.x), float(p.y + r * off.y), float(p.z), cap ? 1.f : 0.f,
                      float(side.x), float(side.y), float(s), float(t), seg.color[0], seg.color[1],
                      seg.color[2], float(r), float(facing.x), float(facing.y), float(facing.z)})
        vertices.push_back(v);
    };
    push(end[0], -1, 0, false), push(end[0], 1, 0, false), push(end[1], 1, 0, false);
    push(end[0], -1, 0, false), push(end[1], 1, 0, false), push(end[1], -1, 0, false);
    for (const glm::dvec3& e : end) {
      push(e, -1, -1, true), push(e, 1, -1, true), push(e, 1, 1, true);
      push(e, -1, -1, true), push(e, 1, 1, true), push(e, -1, 1, true);
    }
  }
  return vertices;
}

}  // namespace osao
