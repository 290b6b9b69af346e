#include "palette.h"

#include <algorithm>
#include <cctype>
#include <utility>
#include <vector>

namespace osao {

namespace {

struct NamedColor {
  const char* name;
  unsigned char r, g, b;
};

// The colour keywords of CSS (W3C CSS Color Module 4: the 140 of X11 that `dump image` accepts,
// with its values, green 0 128 0 and lime 0 255 0, and CSS's grey spellings and rebeccapurple),
// by name.
const NamedColor kColors[] = {
    {"aliceblue", 240, 248, 255},
    {"antiquewhite", 250, 235, 215},
    {"aqua", 0, 255, 255},
    {"aquamarine", 127, 255, 212},
    {"azure", 240, 255, 255},
    {"beige", 245, 245, 220},
    {"bisque", 255, 228, 196},
    {"black", 0, 0, 0},
    {"blanchedalmond", 255, 235, 205},
    {"blue", 0, 0, 255},
    {"blueviolet", 138, 43, 226},
    {"brown", 165, 42, 42},
    {"burlywood", 222, 184, 135},
    {"cadetblue", 95, 158, 160},
    {"chartreuse", 127, 255, 0},
    {"chocolate", 210, 105, 30},
    {"coral", 255, 127, 80},
    {"cornflowerblue", 100, 149, 237},
    {"cornsilk", 255, 248, 220},
    {"crimson", 220, 20, 60},
    {"cyan", 0, 255, 255},
    {"darkblue", 0, 0, 139},
    {"darkcyan", 0, 139, 139},
    {"darkgoldenrod", 184, 134, 11},
    {"darkgray", 169, 169, 169},
    {"darkgreen", 0, 100, 0},
    {"darkgrey", 169, 169, 169},
    {"darkkhaki", 189, 183, 107},
    {"darkmagenta", 139, 0, 139},
    {"darkolivegreen", 85, 107, 47},
    {"darkorange", 255, 140, 0},
    {"darkorchid", 153, 50, 204},
    {"darkred", 139, 0, 0},
    {"darksalmon", 233, 150, 122},
    {"darkseagreen", 143, 188, 143},
    {"darkslateblue", 72, 61, 139},
    {"darkslategray", 47, 79, 79},
    {"darkslategrey", 47, 79, 79},
    {"darkturquoise", 0, 206, 209},
    {"darkviolet", 148, 0, 211},
    {"deeppink", 255, 20, 147},
    {"deepskyblue", 0, 191, 255},
    {"dimgray", 105, 105, 105},
    {"dimgrey", 105, 105, 105},
    {"dodgerblue", 30, 144, 255},
    {"firebrick", 178, 34, 34},
    {"floralwhite", 255, 250, 240},
    {"forestgreen", 34, 139, 34},
    {"fuchsia", 255, 0, 255},
    {"gainsboro", 220, 220, 220},
    {"ghostwhite", 248, 248, 255},
    {"gold", 255, 215, 0},
    {"goldenrod", 218, 165, 32},
    {"gray", 128, 128, 128},
    {"green", 0, 128, 0},
    {"greenyellow", 173, 255, 47},
    {"grey", 128, 128, 128},
    {"honeydew", 240, 255, 240},
    {"hotpink", 255, 105, 180},
    {"indianred", 205, 92, 92},
    {"indigo", 75, 0, 130},
    {"ivory", 255, 255, 240},
    {"khaki", 240, 230, 140},
    {"lavender", 230, 230, 250},
    {"lavenderblush", 255, 240, 245},
    {"lawngreen", 124, 252, 0},
    {"lemonchiffon", 255, 250, 205},
    {"lightblue", 173, 216, 230},
    {"lightcoral", 240, 128, 128},
    {"lightcyan", 224, 255, 255},
    {"lightgoldenrodyellow", 250, 250, 210},
    {"lightgray", 211, 211, 211},
    {"lightgreen", 144, 238, 144},
    {"lightgrey", 211, 211, 211},
    {"lightpink", 255, 182, 193},
    {"lightsalmon", 255, 160, 122},
    {"lightseagreen", 32, 178, 170},
    {"lightskyblue", 135, 206, 250},
    {"lightslategray", 119, 136, 153},
    {"lightslategrey", 119, 136, 153},
    {"lightsteelblue", 176, 196, 222},
    {"lightyellow", 255, 255, 224},
    {"lime", 0, 255, 0},
    {"limegreen", 50, 205, 50},
    {"linen", 250, 240, 230},
    {"magenta", 255, 0, 255},
    {"maroon", 128, 0, 0},
    {"mediumaquamarine", 102, 205, 170},
    {"mediumblue", 0, 0, 205},
    {"mediumorchid", 186, 85, 211},
    {"mediumpurple", 147, 112, 219},
    {"mediumseagreen", 60, 179, 113},
    {"mediumslateblue", 123, 104, 238},
    {"mediumspringgreen", 0, 250, 154},
    {"mediumturquoise", 72, 209, 204},
    {"mediumvioletred", 199, 21, 133},
    {"midnightblue", 25, 25, 112},
    {"mintcream", 245, 255, 250},
    {"mistyrose", 255, 228, 225},
    {"moccasin", 255, 228, 181},
    {"navajowhite", 255, 222, 173},
    {"navy", 0, 0, 128},
    {"oldlace", 253, 245, 230},
    {"olive", 128, 128, 0},
    {"olivedrab", 107, 142, 35},
    {"orange", 255, 165, 0},
    {"orangered", 255, 69, 0},
    {"orchid", 218, 112, 214},
    {"palegoldenrod", 238, 232, 170},
    {"palegreen", 152, 251, 152},
    {"paleturquoise", 175, 238, 238},
    {"palevioletred", 219, 112, 147},
    {"papayawhip", 255, 239, 213},
    {"peachpuff", 255, 218, 185},
    {"peru", 205, 133, 63},
    {"pink", 255, 192, 203},
    {"plum", 221, 160, 221},
    {"powderblue", 176, 224, 230},
    {"purple", 128, 0, 128},
    {"rebeccapurple", 102, 51, 153},
    {"red", 255, 0, 0},
    {"rosybrown", 188, 143, 143},
    {"royalblue", 65, 105, 225},
    {"saddlebrown", 139, 69, 19},
    {"salmon", 250, 128, 114},
    {"sandybrown", 244, 164, 96},
    {"seagreen", 46, 139, 87},
    {"seashell", 255, 245, 238},
    {"sienna", 160, 82, 45},
    {"silver", 192, 192, 192},
    {"skyblue", 135, 206, 235},
    {"slateblue", 106, 90, 205},
    {"slategray", 112, 128, 144},
    {"slategrey", 112, 128, 144},
    {"snow", 255, 250, 250},
    {"springgreen", 0, 255, 127},
    {"steelblue", 70, 130, 180},
    {"tan", 210, 180, 140},
    {"teal", 0, 128, 128},
    {"thistle", 216, 191, 216},
    {"tomato", 255, 99, 71},
    {"turquoise", 64, 224, 208},
    {"violet", 238, 130, 238},
    {"wheat", 245, 222, 179},
    {"white", 255, 255, 255},
    {"whitesmoke", 245, 245, 245},
    {"yellow", 255, 255, 0},
    {"yellowgreen", 154, 205, 50},
};

Rgb to_rgb(unsigned char r, unsigned char g, unsigned char b) {
  return {r / 255.0f, g / 255.0f, b / 255.0f};
}

}  // namespace

std::optional<Rgb> parse_color(const std::string& text) {
  std::string name = text;
  for (char& c : name) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (name.size() == 8 && name[0] == '0' && name[1] == 'x') name = "#" + name.substr(2);
  if (name.size() == 7 && name[0] == '#' &&
      std::all_of(name.begin() + 1, name.end(), [](char c) { return std::isxdigit(c); })) {
    unsigned long v = std::stoul(name.substr(1), nullptr, 16);
    return to_rgb((v >> 16) & 255, (v >> 8) & 255, v & 255);
  }
  for (const auto& c : kColors)
    if (name == c.name) return to_rgb(c.r, c.g, c.b);
  return std::nullopt;
}

const std::vector<std::string>& color_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& c : kColors) v.push_back(c.name);
    return v;
  }();
  return names;
}

Rgb default_type_color(int type) {
  static const NamedColor palette[] = {
      {"red", 255, 0, 0},        {"lime", 0, 255, 0},     {"blue", 0, 0, 255},
      {"yellow", 255, 255, 0},   {"cyan", 0, 255, 255},   {"magenta", 255, 0, 255},
      {"orange", 255, 165, 0},   {"purple", 128, 0, 128}, {"skyblue", 135, 206, 235},
      {"silver", 192, 192, 192},
  };
  constexpr int n = sizeof(palette) / sizeof(palette[0]);
  const auto& c = palette[((type - 1) % n + n) % n];
  return to_rgb(c.r, c.g, c.b);
}

namespace {

struct Element {
  const char* symbol;
  unsigned rgb;     // 0xrrggbb, Jmol's CPK colours
  double diameter;  // ~ covalent radius (Cordero et al. 2008), Angstrom
};

// In the order of atomic number, H to Am without a gap: element_symbols()[Z - 1] is element Z
// (the Python bridges number types so).
const Element kElements[] = {
    {"H", 0xffffff, 0.31},  {"He", 0xd9ffff, 0.28}, {"Li", 0xcc80ff, 1.28}, {"Be", 0xc2ff00, 0.96},
    {"B", 0xffb5b5, 0.84},  {"C", 0x909090, 0.76},  {"N", 0x3050f8, 0.71},  {"O", 0xff0d0d, 0.66},
    {"F", 0x90e050, 0.57},  {"Ne", 0xb3e3f5, 0.58}, {"Na", 0xab5cf2, 1.66}, {"Mg", 0x8aff00, 1.41},
    {"Al", 0xbfa6a6, 1.21}, {"Si", 0xf0c8a0, 1.11}, {"P", 0xff8000, 1.07},  {"S", 0xffff30, 1.05},
    {"Cl", 0x1ff01f, 1.02}, {"Ar", 0x80d1e3, 1.06}, {"K", 0x8f40d4, 2.03},  {"Ca", 0x3dff00, 1.76},
    {"Sc", 0xe6e6e6, 1.70}, {"Ti", 0xbfc2c7, 1.60}, {"V", 0xa6a6ab, 1.53},  {"Cr", 0x8a99c7, 1.39},
    {"Mn", 0x9c7ac7, 1.39}, {"Fe", 0xe06633, 1.32}, {"Co", 0xf090a0, 1.26}, {"Ni", 0x50d050, 1.24},
    {"Cu", 0xc88033, 1.32}, {"Zn", 0x7d80b0, 1.22}, {"Ga", 0xc28f8f, 1.22}, {"Ge", 0x668f8f, 1.20},
    {"As", 0xbd80e3, 1.19}, {"Se", 0xffa100, 1.20}, {"Br", 0xa62929, 1.20}, {"Kr", 0x5cb8d1, 1.16},
    {"Rb", 0x702eb0, 2.20}, {"Sr", 0x00ff00, 1.95}, {"Y", 0x94ffff, 1.90},  {"Zr", 0x94e0e0, 1.75},
    {"Nb", 0x73c2c9, 1.64}, {"Mo", 0x54b5b5, 1.54}, {"Tc", 0x3b9e9e, 1.47}, {"Ru", 0x248f8f, 1.46},
    {"Rh", 0x0a7d8c, 1.42}, {"Pd", 0x006985, 1.39}, {"Ag", 0xc0c0c0, 1.45}, {"Cd", 0xffd98f, 1.44},
    {"In", 0xa67573, 1.42}, {"Sn", 0x668080, 1.39}, {"Sb", 0x9e63b5, 1.39}, {"Te", 0xd47a00, 1.38},
    {"I", 0x940094, 1.39},  {"Xe", 0x429eb0, 1.40}, {"Cs", 0x57178f, 2.44}, {"Ba", 0x00c900, 2.15},
    {"La", 0x70d4ff, 2.07}, {"Ce", 0xffffc7, 2.04}, {"Pr", 0xd9ffc7, 2.03}, {"Nd", 0xc7ffc7, 2.01},
    {"Pm", 0xa3ffc7, 1.99}, {"Sm", 0x8fffc7, 1.98}, {"Eu", 0x61ffc7, 1.98}, {"Gd", 0x45ffc7, 1.96},
    {"Tb", 0x30ffc7, 1.94}, {"Dy", 0x1fffc7, 1.92}, {"Ho", 0x00ff9c, 1.92}, {"Er", 0x00e675, 1.89},
    {"Tm", 0x00d452, 1.90}, {"Yb", 0x00bf38, 1.87}, {"Lu", 0x00ab24, 1.87}, {"Hf", 0x4dc2ff, 1.75},
    {"Ta", 0x4da6ff, 1.70}, {"W", 0x2194d6, 1.62},  {"Re", 0x267dab, 1.51}, {"Os", 0x266696, 1.44},
    {"Ir", 0x175487, 1.41}, {"Pt", 0xd0d0e0, 1.36}, {"Au", 0xffd123, 1.36}, {"Hg", 0xb8b8d0, 1.32},
    {"Tl", 0xa6544d, 1.45}, {"Pb", 0x575961, 1.46}, {"Bi", 0x9e4fb5, 1.48}, {"Po", 0xab5c00, 1.40},
    {"At", 0x754f45, 1.50}, {"Rn", 0x428296, 1.50}, {"Fr", 0x420066, 2.60}, {"Ra", 0x007d00, 2.21},
    {"Ac", 0x70abfa, 2.15}, {"Th", 0x00baff, 2.06}, {"Pa", 0x00a1ff, 2.00}, {"U", 0x008fff, 1.96},
    {"Np", 0x0080ff, 1.90}, {"Pu", 0x006bff, 1.87}, {"Am", 0x545cf2, 1.80},
};

}  // namespace

std::optional<ElementStyle> element_style(const std::string& symbol) {
  for (const auto& e : kElements)
    if (symbol == e.symbol)
      return ElementStyle{to_rgb((e.rgb >> 16) & 255, (e.rgb >> 8) & 255, e.rgb & 255), e.diameter};
  return std::nullopt;
}

const std::vector<std::string>& element_symbols() {
  static const std::vector<std::string> symbols = [] {
    std::vector<std::string> v;
    for (const auto& e : kElements) v.push_back(e.symbol);
    return v;
  }();
  return symbols;
}

namespace {

struct ControlPoint {
  float t, r, g, b;
};

// Control points sampled from the published maps (matplotlib's viridis and plasma, Moreland's
// coolwarm); linear interpolation between them is within a few 1/255 of the full tables.
const std::vector<ControlPoint>& control_points(Colormap map) {
  static const std::vector<ControlPoint> viridis = {
      {0.000f, 0.267f, 0.005f, 0.329f}, {0.125f, 0.283f, 0.141f, 0.458f},
      {0.250f, 0.254f, 0.265f, 0.530f}, {0.375f, 0.207f, 0.372f, 0.553f},
      {0.500f, 0.164f, 0.471f, 0.558f}, {0.625f, 0.128f, 0.567f, 0.551f},
      {0.750f, 0.135f, 0.659f, 0.518f}, {0.875f, 0.267f, 0.749f, 0.441f},
      {0.900f, 0.478f, 0.821f, 0.318f}, {0.950f, 0.741f, 0.873f, 0.150f},
      {1.000f, 0.993f, 0.906f, 0.144f}};
  static const std::vector<ControlPoint> plasma = {
      {0.000f, 0.050f, 0.030f, 0.528f},  {0.125f, 0.255f, 0.014f, 0.615f},
      {0.250f, 0.417f, 0.001f, 0.658f},  {0.375f, 0.562f, 0.051f, 0.642f},
      {0.500f, 0.692f, 0.165f, 0.565f},  {0.625f, 0.798f, 0.280f, 0.470f},
      {0.750f, 0.881f, 0.393f, 0.383f},  {0.875f, 0.949f, 0.526f, 0.286f},
      {0.9375f, 0.988f, 0.652f, 0.211f}, {1.000f, 0.940f, 0.975f, 0.131f}};
  static const std::vector<ControlPoint> coolwarm = {{0.00f, 0.230f, 0.299f, 0.754f},
                                                     {0.25f, 0.552f, 0.690f, 0.996f},
                                                     {0.50f, 0.865f, 0.865f, 0.865f},
                                                     {0.75f, 0.956f, 0.604f, 0.486f},
                                                     {1.00f, 0.706f, 0.016f, 0.150f}};
  static const std::vector<ControlPoint> grey = {{0, 0, 0, 0}, {1, 1, 1, 1}};
  switch (map) {
    case Colormap::viridis:
      return viridis;
    case Colormap::plasma:
      return plasma;
    case Colormap::coolwarm:
      return coolwarm;
    default:
      return grey;
  }
}

}  // namespace

std::optional<Colormap> parse_colormap(const std::string& name) {
  if (name == "viridis") return Colormap::viridis;
  if (name == "plasma") return Colormap::plasma;
  if (name == "coolwarm") return Colormap::coolwarm;
  if (name == "grey" || name == "gray") return Colormap::grey;
  return std::nullopt;
}

const std::vector<std::string>& colormap_names() {
  static const std::vector<std::string> names = {"viridis", "plasma", "coolwarm", "grey"};
  return names;
}

Rgb colormap_color(Colormap map, float t) {
  const auto& p = control_points(map);
  t = std::clamp(t, 0.0f, 1.0f);
  size_t k = 1;
  while (k + 1 < p.size() && p[k].t < t) ++k;
  float f = (t - p[k - 1].t) / (p[k].t - p[k - 1].t);
  return {p[k - 1].r + f * (p[k].r - p[k - 1].r), p[k - 1].g + f * (p[k].g - p[k - 1].g),
          p[k - 1].b + f * (p[k].b - p[k - 1].b)};
}

}  // namespace osao
