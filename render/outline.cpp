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

}  // namespace osao
