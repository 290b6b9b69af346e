// Anti-aliasing by supersampling (`samples N`, `fsaa yes`, as `dump image`'s fsaa): the frame is
// drawn at F x F times its size and, after compositing across ranks (so the picture does not
// depend on how many there are), each F x F block becomes one pixel.
#pragma once

#include "frame.h"
#include "osao_export.h"

namespace osao {

// Each factor x factor block of `image` into one pixel, in place: colours averaged (rounded),
// depth the nearest sample's (+infinity where none is hit), the ambient factor the mean of the
// samples that hit a particle (NaN where none does). The size must be a multiple of factor.
OSAO_EXPORT void resolve_samples(FrameImage& image, int factor);

}  // namespace osao
