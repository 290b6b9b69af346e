// The ambient-occlusion keywords (config/keywords.h): the mode, its cones, strength and gain,
// and the density volume it reads.
#include "keywords.h"

#include <string>

#include "density_volume.h"

namespace osao {

namespace {

// `ao`
void read_ao(Cursor& c, Settings& s) {
  std::string m = c.choice({"vertex_cones", "fragment_cones", "fragment", "vertex", "off"});
  s.style.ao = m == "vertex_cones"     ? AoMode::vertex_cones
               : m == "fragment_cones" ? AoMode::fragment_cones
               : m == "fragment"       ? AoMode::fragment
               : m == "vertex"         ? AoMode::vertex
                                       : AoMode::off;
}

// `cone_levels`
void read_cone_levels(Cursor& c, Settings& s) {
  s.style.cone_levels = c.integer("the mip levels a cone steps through", 1, kMaxLevels);
}

// `cone_start`
void read_cone_start(Cursor& c, Settings& s) {
  s.style.cone_start = float(c.number("the first cone sample's distance in voxel edges", 0, 10));
}

// `cone_spread`
void read_cone_spread(Cursor& c, Settings& s) {
  s.style.cone_spread =
      float(c.number("the distance from which a cone reads level 0, in voxel edges", 0.1, 10));
}

// `cone_near`
void read_cone_near(Cursor& c, Settings& s) {
  s.style.cone_near = float(c.number(
      "the distance of vertex_cones' per-pixel near sample in voxel edges (0: none)", 0, 10));
}

// `contact`
void read_contact(Cursor& c, Settings& s) {
  s.style.contact = float(c.number(
      "the contact term's reach in sums of the two radii (0: none, the near sample)", 0, 4));
}

// `contact_strength`
void read_contact_strength(Cursor& c, Settings& s) {
  s.style.contact_strength = float(c.number("the contact term's strength", 0, 10));
}

// `cones`
void read_cones(Cursor& c, Settings& s) {
  s.style.cone_count = c.integer("the tilted cones around the normal", 0, 16);
}

// `cone_tilt`
void read_cone_tilt(Cursor& c, Settings& s) {
  s.style.cone_tilt = float(c.number("the tilted cones' angle from the normal in degrees", 0, 89));
}

// `cone_weight`
void read_cone_weight(Cursor& c, Settings& s) {
  s.style.cone_tilt_weight = float(c.number("the weight of each tilted cone", 0, 100));
}

// `strength`
void read_strength(Cursor& c, Settings& s) {
  s.style.ao_strength = float(c.number("the occlusion strength", 0, 100));
}

// `ao_gain`
void read_ao_gain(Cursor& c, Settings& s) {
  s.style.ao_gain = float(c.number("the gain of the ambient factor on the light", 0.1, 10));
}

// `offset`
void read_offset(Cursor& c, Settings& s) {
  s.style.ao_offset = float(c.number("the fetch offset in voxel edges", 0, 10));
}

// `volume`
void read_volume(Cursor& c, Settings& s) {
  if (c.has_value() && c.peek() == "auto") {
    c.word("auto");
    s.volume_cells = {0, 0, 0};
    return;
  }
  for (int& n : s.volume_cells) n = c.integer("auto, or voxels per axis nx ny nz", 1, 1024);
}

// `voxel`
void read_voxel(Cursor& c, Settings& s) {
  if (c.has_value() && c.peek() == "auto") {
    c.word("auto");
    s.voxel_diameters = 0;
    return;
  }
  s.voxel_diameters = c.number("auto, or the voxel edge in mean particle diameters", 0.25, 16);
}

// `volume_gen`
void read_volume_gen(Cursor& c, Settings& s) {
  s.volume_gen = c.choice({"cpu", "gpu"}) == "cpu" ? VolumeGenerator::cpu : VolumeGenerator::gpu;
}

// `splat`
void read_splat(Cursor& c, Settings& s) {
  s.splat = c.choice({"trilinear", "voxel"}) == "voxel" ? Splat::voxel : Splat::trilinear;
}

}  // namespace

const KeywordTable& ao_keywords() {
  static const KeywordTable h = {
      {"ao", read_ao},
      {"ao_periodic", [](Cursor& c, Settings& s) { s.ao_periodic = c.yes_no(); }},
      {"bond_ao", [](Cursor& c, Settings& s) { s.bond_ao = c.yes_no(); }},
      {"cone_levels", read_cone_levels},
      {"cone_start", read_cone_start},
      {"cone_spread", read_cone_spread},
      {"cone_near", read_cone_near},
      {"cones", read_cones},
      {"contact", read_contact},
      {"contact_strength", read_contact_strength},
      {"cone_tilt", read_cone_tilt},
      {"cone_weight", read_cone_weight},
      {"strength", read_strength},
      {"ao_gain", read_ao_gain},
      {"offset", read_offset},
      {"volume", read_volume},
      {"voxel", read_voxel},
      {"volume_gen", read_volume_gen},
      {"splat", read_splat},
  };
  return h;
}

}  // namespace osao
