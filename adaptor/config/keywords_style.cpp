// The style keywords (config/keywords.h): how particles and the box look: colours by type or by
// a value, sizes, what is sliced away, box and axes, the highlight and the shading mode.
#include "keywords.h"

#include <cctype>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "palette.h"

namespace osao {

namespace {

// `color`
void read_color(Cursor& c, Settings& s) {
  auto range = table_types(c, s);
  // dump_modify acolor's C1/C2/...: the types of the range cycle through the colours.
  if (c.has_value() && c.peek().find('/') != std::string::npos) {
    const std::vector<Rgb> cycle = c.color_list();
    for (int t = range.first; t <= range.second; ++t)
      set_types(s.appearance.type_color, {t, t}, cycle[size_t(t - range.first) % cycle.size()],
                Rgb{-1, -1, -1});
    return;
  }
  set_types(s.appearance.type_color, range, c.color(), Rgb{-1, -1, -1});
}

// `radius`
void read_radius(Cursor& c, Settings& s) {
  auto range = table_types(c, s);
  set_types(s.appearance.type_radius, range, float(c.number("a radius", 1e-9, 1e9)), 0.f);
}

// `diameter`
void read_diameter(Cursor& c, Settings& s) {
  // `dump image`'s `adiam D` (one value, every type) or dump_modify's `adiam TYPE D`:
  // two values only where the second is a number (`adiam 1.0 zom 2` is a typo of zoom).
  auto number = [](const std::string& w) {
    char* end = nullptr;
    std::strtod(w.c_str(), &end);
    return !w.empty() && end && *end == '\0';
  };
  const bool one_value = !c.has_value(1) || !number(c.peek(1));
  auto range = one_value ? std::pair{1, kMaxTypes} : table_types(c, s);
  set_types(s.appearance.type_radius, range, float(0.5 * c.number("a diameter", 1e-9, 1e9)), 0.f);
}

// `opacity`
void read_opacity(Cursor& c, Settings& s) {
  auto range = table_types(c, s);
  set_types(s.appearance.type_opacity, range,
            float(c.number("the opacity (0 not drawn, 1 opaque)", 0, 1)), -1.f);
}

// `slice PX PY PZ NX NY NZ [width W]` (several: each must keep a particle), `slice none`.
void read_slice(Cursor& c, Settings& s) {
  std::vector<Slice>& slices = s.appearance.slices;
  if (c.has_value() && c.peek() == "none") {
    c.word("none");
    slices.clear();
    return;
  }
  constexpr double kFar = 1e30;  // the float range pack_spheres draws in
  Slice cut;
  for (double& v : cut.point) v = c.number("a point of the plane (simulation units)", -kFar, kFar);
  double norm = 0;
  for (double& v : cut.normal) {
    v = c.number("the plane's normal", -kFar, kFar);
    norm += v * v;
  }
  norm = std::sqrt(norm);
  if (!(norm > 0 && norm < kFar))
    c.fail(
        "keyword 'slice': the normal 0 0 0 has no direction; give the direction that points "
        "to the side kept, such as 0 0 1");
  for (double& v : cut.normal) v /= norm;
  if (c.has_value() && c.peek() == "width") {
    c.word("width");
    cut.width = c.number("the slab's width (simulation units, > 0)", 0, kFar);
    if (cut.width == 0)
      c.fail(
          "keyword 'slice': width 0 keeps nothing; leave width out to keep the half the "
          "normal points to");
  }
  slices.push_back(cut);
}

// `box`
void read_box(Cursor& c, Settings& s) {
  s.style.box_outline = c.yes_no();
  if (c.has_value() &&
      (std::isdigit(static_cast<unsigned char>(c.peek()[0])) || c.peek()[0] == '.'))
    s.style.box_diameter = c.number("the box line diameter (fraction of the box)", 0, 1);
}

// `axes`
void read_axes(Cursor& c, Settings& s) {
  // dump image: axes yes|no LENGTH DIAM (both optional here).
  s.style.axes = c.yes_no();
  if (c.has_value() &&
      (std::isdigit(static_cast<unsigned char>(c.peek()[0])) || c.peek()[0] == '.')) {
    s.style.axes_length = c.number("the axes length (fraction of the box edges)", 0, 10);
    s.style.axes_diameter = c.number("the axes diameter (fraction of the box)", 0, 1);
  }
}

// `color_by`
void read_color_by(Cursor& c, Settings& s) {
  // The C API takes any name (the values are osao_particles.scalar); fix osao reads
  // it as a LAMMPS per-atom quantity (vx, c_ID, v_name...).
  s.color_by = c.word("the name of the per-particle value, e.g. scalar");
  std::string map = "grey";
  if (c.has_value() && c.peek() == "gray")  // both spellings, as the colour names
    c.word("gray");
  else
    map = c.choice(colormap_names());
  s.appearance.color_by_scalar = true;
  s.appearance.colormap = *parse_colormap(map);
  s.appearance.scalar_auto = c.has_value() && c.peek() == "auto";
  if (s.appearance.scalar_auto) {  // the range from the first frame
    c.word("auto");
    s.appearance.scalar_min = 0, s.appearance.scalar_max = 1;
    return;
  }
  double lo = c.number("the scalar at the low end of the map", -1e300, 1e300);
  double hi = c.number("the scalar at the high end of the map", -1e300, 1e300);
  if (!(hi > lo)) c.fail("keyword 'color_by': the range must have max > min");
  s.appearance.scalar_min = lo, s.appearance.scalar_max = hi;
}

// `shiny`
void read_shiny(Cursor& c, Settings& s) {
  s.style.shiny = float(c.number("the highlight (dump image's shiny: 0 matte to 1)", 0, 1));
}

// `shade`
void read_shade(Cursor& c, Settings& s) {
  std::string m = c.choice({"lit", "color", "ao"});
  s.style.shade = m == "lit" ? ShadeMode::lit : m == "color" ? ShadeMode::color : ShadeMode::ao;
}

}  // namespace

const KeywordTable& style_keywords() {
  static const KeywordTable h = {
      {"background", [](Cursor& c, Settings& s) { s.style.background = c.color(); }},
      {"color", read_color},
      {"radius", read_radius},
      {"diameter", read_diameter},
      {"opacity", read_opacity},
      {"slice", read_slice},
      {"box", read_box},
      {"boxcolor", [](Cursor& c, Settings& s) { s.style.box_color = c.color(); }},
      {"axes", read_axes},
      {"color_by", read_color_by},
      {"shiny", read_shiny},
      {"shade", read_shade},
  };
  return h;
}

}  // namespace osao
