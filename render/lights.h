// `dump image`'s lights, which both shading passes use (lighting.glsl's uniforms, cpu/shading.h).
#pragma once

#include "style.h"

namespace osao {

// `dump image`'s lights (lighting.glsl's uniforms), in view space.
struct Lights {
  float key[3], fill[3], back[3];  // unit vectors towards the lights
  float key_half[3];               // normalize(key + towards the camera)
  float strength[3] = {0.9f, 0.45f, 0.9f};
  float shiny = 1;
  float ao_gain = 1;  // RenderStyle::ao_gain
};
Lights dump_image_lights(const RenderStyle& style);

}  // namespace osao
