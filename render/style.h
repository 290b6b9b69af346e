// How a frame looks and from where it is seen, as the settings describe it: plain values, no GL
// or GLM, so that the adaptor's settings can hold them.
#pragma once

#include <array>
#include <string>

namespace osao {

// `ao`: the paper's one fetch per fragment or six per sphere, or multi-scale cones through the
// volume's mip pyramid per fragment or per sphere (six axis directions).
enum class AoMode { off, fragment, vertex, fragment_cones, vertex_cones };
constexpr int kAoModes = 5;
inline bool uses_cones(AoMode m) {
  return m == AoMode::fragment_cones || m == AoMode::vertex_cones;
}
enum class ShadeMode { lit, color, ao };  // `shade`: lit x AO, colour x AO, AO as grey

struct RenderStyle {
  std::array<float, 3> background{0, 0, 0};
  bool box_outline = false;                 // `box yes|no`
  double box_diameter = 0.02;               // fraction of the shortest box edge
  std::array<float, 3> box_color{1, 1, 0};  // yellow, as in `dump image`
  bool axes = false;                        // `axes yes LENGTH DIAM`: x, y, z at the origin
  double axes_length = 0.8;                 // fraction of each cell edge
  double axes_diameter = 0.02;              // fraction of the shortest box edge
  float shiny = 1;  // `shiny`: the key light's highlight, 0..1 (dump image's; 1 is its default)
  bool read_depth = false;           // fill FrameImage::depth
  bool read_ambient = false;         // fill FrameImage::ambient
  AoMode ao = AoMode::vertex_cones;  // needs a volume (set_volume or build_volume)
  ShadeMode shade = ShadeMode::lit;
  // `strength`. Paper modes: ambient = 1 - clamp(s * density); at 1 a bulk liquid (density
  // ~0.4) keeps ~0.6 of its light. Cone modes: scales the calibrated attenuation.
  float ao_strength = 1;
  // `ao_gain`: the light a pixel gets is scaled by min(1, gain x ambient factor), so that
  // faces open to the sky keep the light they would have without AO (dump image's level) and
  // only what is hidden darkens. The factor itself (`shade ao`, `ao_channel`) is unchanged.
  // 0: the mode's own (ao_gain_of).
  float ao_gain = 0;
  float ao_offset = 0.5f;  // `offset`: paper modes' fetch distance in voxel edges
  // Cone modes (docs/deck.md); distances in voxel edges.
  float mean_radius = 0.5f;    // set per frame from the particles
  float max_radius = 0;        // set per frame: every rank's largest radius (0: this frame's)
  int cone_levels = 5;         // `cone_levels`: mip levels each cone steps through
  float cone_start = 1.5f;     // `cone_start`: first sample's distance
  float cone_spread = 1.5f;    // `cone_spread`: level l is read from 2^l of this on
  float cone_near = 1;         // `cone_near`: vertex_cones' per-pixel near sample
  int cone_count = 4;          // `cones`: tilted cones around the normal
  float cone_tilt = 45;        // `cone_tilt`: their angle from the normal, degrees
  float cone_tilt_weight = 1;  // `cone_weight`: each one's weight against the normal's
  // vertex_cones' contact term (render/cpu/contact.h), in place of the near sample: the
  // neighbours within `contact` x the two radii, 0: none; `contact_strength` its exponent.
  float contact = 2;
  float contact_strength = 0.75f;  // fitted with the cones' tone curve (ao_params.cpp)
};

enum class Projection { orthographic, perspective };

// What sets the picture's scale: `zoom Z` (the box's longest edge, as `dump image`), `zoom fit`
// (the particles fill the picture) or `zoom box` (the box fills it).
enum class Framing { zoom, fit, box };

struct ViewSettings {
  double theta = 60, phi = 30;      // `view`: degrees; camera direction from centre
  double zoom = 1;                  // `zoom`
  Framing framing = Framing::zoom;  // `zoom Z|fit|box`
  // Framing follows every frame (`zoom fit follow`, `zoom box follow`, `center d`); else it is
  // kept from the first frame, as `dump image` keeps its camera.
  bool follow = false, center_follows = false;
  std::array<double, 3> up{0, 0, 1};                 // `up`
  std::array<double, 3> center{0.5, 0.5, 0.5};       // `center s cx cy cz`: fraction of the box
  Projection projection = Projection::orthographic;  // `projection ortho|persp`
  double fov = 30;                                   // `projection persp`: vertical field, degrees

  // `camera`: an explicit camera instead of view/zoom/center.
  bool explicit_camera = false;
  std::array<double, 3> position{0, 0, 1}, look_at{0, 0, 0};
  double ortho_width = 0;  // > 0: orthographic with this image width in world units
};

// Why make_camera would refuse `view`, or "" if it gives a camera for any framing and size: a
// zero or too short up vector, a camera at its own look-at point, an explicit camera's up along
// its line of sight. The settings check it, so what passes set-up draws every frame.
std::string camera_problem(const ViewSettings& view);

// The gain in effect: `ao_gain` where it is set, else 2 for the cone modes and 1 for the
// paper's (whose factor, 1 - strength x density, is above 0.5 nearly everywhere: at 2 the
// pictures came out as with `ao off`).
inline float ao_gain_of(const RenderStyle& style) {
  return style.ao_gain > 0 ? style.ao_gain : uses_cones(style.ao) ? 2.0f : 1.0f;
}

}  // namespace osao
