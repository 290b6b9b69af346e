// Colours: names users know from LAMMPS `dump image`, and the default colour of each atom type.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "osao_export.h"

namespace osao {

using Rgb = std::array<float, 3>;

// "red", "yellow", ..., or "#rrggbb". Empty if the name is unknown.
OSAO_EXPORT std::optional<Rgb> parse_color(const std::string& name);

// The colour names parse_color knows, for error messages ("did you mean ...").
OSAO_EXPORT const std::vector<std::string>& color_names();

// Type 1 red, 2 green, 3 blue, 4 yellow as in `dump image`, then further distinct colours,
// repeating after ten types.
OSAO_EXPORT Rgb default_type_color(int type);

// An element's look for `element` (dump_modify element): a CPK colour (as Jmol draws it) and a
// diameter of about the covalent radius in Angstrom, the scale `dump image` draws elements at.
struct ElementStyle {
  Rgb color;
  double diameter;
};
// "C", "Fe", ... (case as written: "Co" is cobalt). Empty if the symbol is unknown.
OSAO_EXPORT std::optional<ElementStyle> element_style(const std::string& symbol);
OSAO_EXPORT const std::vector<std::string>& element_symbols();

// Colour maps for `color_by scalar`: perceptually ordered viridis and plasma, the diverging
// coolwarm (Moreland), and grey.
enum class Colormap { viridis, plasma, coolwarm, grey };

OSAO_EXPORT std::optional<Colormap> parse_colormap(const std::string& name);
OSAO_EXPORT const std::vector<std::string>& colormap_names();
// The colour at t in [0, 1] (clamped), interpolated between the map's control points.
OSAO_EXPORT Rgb colormap_color(Colormap map, float t);
// The colour of a particle whose value is NaN or infinite: one the map never takes (grey for
// viridis and plasma, yellow for coolwarm, red for grey, as ParaView's presets).
struct NoValueColor {
  const char* name;
  Rgb rgb;
};
OSAO_EXPORT NoValueColor colormap_no_value(Colormap map);

}  // namespace osao
