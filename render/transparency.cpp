#include "transparency.h"

#include <cmath>
#include <stdexcept>

namespace osao {

void blend_transparent(const TransparentSums& sums, FrameImage& image) {
  if (sums.width != image.width || sums.height != image.height ||
      sums.planes.size() != TransparentSums::kPlanes * sums.pixels())
    throw std::logic_error("blend_transparent: the sums are not the picture's size");
  const size_t plane = sums.pixels();
  const uint32_t* s = sums.planes.data();
  for (int y = 0; y < image.height; ++y) {
    const size_t row = size_t(image.height - 1 - y) * image.width;  // GL's rows run bottom up
    for (int x = 0; x < image.width; ++x) {
      const size_t at = row + x;
      const uint32_t reveal = s[4 * plane + at], weight = s[3 * plane + at];
      // Where every fragment weighed less than a unit, they hide next to nothing: left alone.
      if (weight == 0) continue;
      const double t = std::exp2(-double(reveal) / kRevealUnit);
      uint8_t* c = &image.rgba[4 * (size_t(y) * image.width + x)];
      for (int k = 0; k < 3; ++k) {
        const double mean = double(s[k * plane + at]) / weight;  // 0..255
        c[k] = uint8_t(std::lround(std::fmin(255.0, mean * (1 - t) + c[k] * t)));
      }
    }
  }
}

}  // namespace osao
