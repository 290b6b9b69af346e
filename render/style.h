// How a frame looks and from where it is seen, as the settings describe it: plain values, no GL
// or GLM, so that the adaptor's settings can hold them.
#pragma once

#include <array>

namespace osao {

enum class AoMode { off, fragment, vertex };  // `ao`
enum class ShadeMode { lit, color, ao };      // `shade`: lit x AO, colour x AO, AO as grey

struct RenderStyle {
  std::array<float, 3> background{0, 0, 0};
  bool box_outline = false;                 // `box yes|no`
  double box_diameter = 0.02;               // fraction of the shortest box edge
  std::array<float, 3> box_color{1, 1, 0};  // yellow, as in `dump image`
  float ambient = 0;                        // light that reaches every point
  bool read_depth = false;                  // fill FrameImage::depth
  bool read_ambient = false;                // fill FrameImage::ambient
  AoMode ao = AoMode::fragment;             // needs a volume (set_volume or build_volume)
  ShadeMode shade = ShadeMode::lit;
  // `strength`: ambient = 1 - clamp(s * density). At 1 a bulk liquid (density ~0.4) keeps
  // ~0.6 of its light and a crystal (~0.7) ~0.3; 2 matches ray-traced occlusion within four
  // diameters in level too, but turns periodic boxes, whose faces are bulk, nearly black.
  float ao_strength = 1;
  float ao_offset = 0.5f;  // `offset`: fetch distance in voxel edges
};

enum class Projection { orthographic, perspective };

struct ViewSettings {
  double theta = 60, phi = 30;                  // `view`: degrees; camera direction from centre
  double zoom = 1;                              // `zoom`
  std::array<double, 3> up{0, 0, 1};            // `up`
  std::array<double, 3> center{0.5, 0.5, 0.5};  // `center s cx cy cz`: fraction of the box
  Projection projection = Projection::orthographic;  // `projection ortho|persp`
  double fov = 30;                                   // `projection persp`: vertical field, degrees

  // `camera`: an explicit camera instead of view/zoom/center.
  bool explicit_camera = false;
  std::array<double, 3> position{0, 0, 1}, look_at{0, 0, 0};
  double ortho_width = 0;  // > 0: orthographic with this image width in world units
};

}  // namespace osao
