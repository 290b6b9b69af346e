// PNG encoding with libdeflate: a whole frame is compressed in one call, several times faster
// than zlib at the same size (bench/RESULTS.md, "PNG encoding").
#pragma once

#include <cstdint>
#include <vector>

#include "osao_export.h"

namespace osao {

// Rows are written unfiltered (PNG filter type 0): the smallest and fastest on the frames
// measured (bench/RESULTS.md, "PNG encoding").
struct PngOptions {
  int level = 1;           // 0 (stored) to 12 (smallest, slowest): libdeflate's levels but level 1
                           // (see run_length)
  bool run_length = true;  // level 1: osao's own deflate, which matches a pixel only against its
                           // left and upper neighbours (faster than libdeflate's level 1 and
                           // as small on frames: bench/RESULTS.md); false: libdeflate
};

// Encodes the `width` x `height` 8-bit RGBA pixels (rows top to bottom) as an 8-bit RGB PNG
// (alpha dropped: frames are opaque) into `png`, replacing its contents.
OSAO_EXPORT void encode_png_rgb(const uint8_t* rgba, int width, int height,
                                const PngOptions& options, std::vector<unsigned char>& png);

}  // namespace osao
