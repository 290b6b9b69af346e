#include "supersample.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "threads.h"

namespace osao {

void resolve_samples(FrameImage& image, int factor) {
  if (factor <= 1) return;
  const int w = image.width / factor, h = image.height / factor;
  if (w * factor != image.width || h * factor != image.height)
    throw std::logic_error("resolve_samples: the picture is no multiple of the factor");
  const size_t big = size_t(image.width), n = size_t(factor) * size_t(factor);
  const size_t pixels = size_t(w) * h;
  const bool depth = !image.depth.empty(), ambient = !image.ambient.empty();
  // Into buffers of their own (rows in parallel: in place, a row's pixels would land on samples
  // of rows above it that another thread has still to read), kept from frame to frame by
  // trading them with the picture's.
  thread_local FrameImage kept;
  FrameImage& out = kept;  // the caller's thread's: inside the parallel loop `kept` is another's
  out.rgba.resize(4 * pixels);
  out.depth.resize(depth ? pixels : 0);
  out.ambient.resize(ambient ? pixels : 0);
#pragma omp parallel for schedule(static) num_threads(thread_budget())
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
      const size_t d = size_t(y) * w + x;
      for (int c = 0; c < 4; ++c) out.rgba[4 * d + c] = uint8_t((sum[c] + n / 2) / n);
      if (depth) out.depth[d] = nearest;
      if (ambient) out.ambient[d] = hits ? lit / hits : std::nanf("");
    }
  image.width = w, image.height = h;
  image.rgba.swap(out.rgba);
  image.depth.swap(out.depth);
  image.ambient.swap(out.ambient);
}

}  // namespace osao
