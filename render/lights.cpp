#include "lights.h"

#include <cmath>

namespace osao {

namespace {

// A light direction in view space from `dump image`'s angles (theta up, phi around).
void light_direction(double theta_deg, double phi_deg, float* out) {
  const double t = theta_deg * M_PI / 180, p = phi_deg * M_PI / 180;
  out[0] = float(std::cos(t) * std::sin(p)), out[1] = float(std::sin(t));
  out[2] = float(std::cos(t) * std::cos(p));
}

}  // namespace

Lights dump_image_lights(const RenderStyle& style) {
  // `dump image`'s lights, in view space: key 0.9 at (30, -45), fill 0.45 at (0, 30),
  // back 0.9 at (15, 180).
  Lights L;
  light_direction(30, -45, L.key);
  light_direction(0, 30, L.fill);
  light_direction(15, 180, L.back);
  const float half[3] = {L.key[0], L.key[1], L.key[2] + 1};
  const float len = std::sqrt(half[0] * half[0] + half[1] * half[1] + half[2] * half[2]);
  for (int a = 0; a < 3; ++a) L.key_half[a] = half[a] / len;
  L.shiny = style.shiny;
  L.ao_gain = ao_gain_of(style);
  return L;
}

}  // namespace osao
