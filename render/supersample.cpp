#include "supersample.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace osao {

void resolve_samples(FrameImage& image, int factor) {
  if (factor <= 1) return;
  const int w = image.width / factor, h = image.height / factor;
  if (w * factor != image.width || h * factor != image.height)
    throw std::logic_error("resolve_samples: the picture is no multiple of the factor");
  const size_t big = size_t(image.width), n = size_t(factor) * size_t(factor);
  const bool depth = !image.depth.empty(), ambient = !image.ambient.empty();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      unsigned sum[4] = {0, 0, 0, 0};
      float nearest = std::numeric_limits<float>::infinity(), lit = 0;
      int hits = 0;
      for (int j = 0; j < factor; ++j)
        for (int i = 0; i < factor; ++i) {
          const size_t s = (size_t(y) * factor + j) * big + size_t(x) * factor + i;
          for (int c = 0; c < 4; ++c) sum[c] += image.rgba[4 * s + c];
          if (depth) nearest = std::fmin(nearest, image.depth[s]);
          if (ambient && !std::isnan(image.ambient[s])) lit += image.ambient[s], ++hits;
        }
      // Written behind the reads: pixel (x, y) lies at or before every sample it is made of.
      const size_t d = size_t(y) * w + x;
      for (int c = 0; c < 4; ++c) image.rgba[4 * d + c] = uint8_t((sum[c] + n / 2) / n);
      if (depth) image.depth[d] = nearest;
      if (ambient) image.ambient[d] = hits ? lit / hits : std::nanf("");
    }
  image.width = w, image.height = h;
  image.rgba.resize(4 * size_t(w) * h);
  if (depth) image.depth.resize(size_t(w) * h);
  if (ambient) image.ambient.resize(size_t(w) * h);
}

}  // namespace osao
