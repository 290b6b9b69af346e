// AoParams (ao_shared.h) for C++: the struct the shaders' uniform block mirrors, and how a
// style and a volume's grid fill it.
#pragma once

#include <cstddef>

#include <glm/glm.hpp>

namespace osao {

using glm::ivec3;
using glm::vec3;
#define OSAO_AO_BLOCK struct AoParams
#include "ao_shared.h"
#undef OSAO_AO_BLOCK

static_assert(offsetof(AoParams, density_offset) == 16 &&
                  offsetof(AoParams, density_periodic) == 32 &&
                  offsetof(AoParams, cone_start) == 48 &&
                  offsetof(AoParams, sphere_to_density) == 64 &&
                  offsetof(AoParams, splat_trilinear) == 80 && sizeof(AoParams) == 96,
              "AoParams must keep GLSL's std140 layout");

struct RenderStyle;
struct VolumeGrid;
// The parameters of `style`'s AO over a volume of `grid`.
AoParams ao_params(const RenderStyle& style, const VolumeGrid& grid);

}  // namespace osao
