#include "palette.h"

#include <algorithm>
#include <array>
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

// A map as 65 colours at t = 0, 1/64, ..., 1, sampled from the published tables (matplotlib 3.6's
// viridis and plasma, and its coolwarm, Moreland's): linear interpolation between them is within
// 1.3/255 of the 256-entry tables. (Eleven points at uneven places had been placed at t = 0,
// 0.125, ... though sampled every 0.1: viridis's middle read as its 0.4, up to 74/255 off; the
// tests compared the map with itself. MapsFollowThePublishedTables checks it against values read
// from the tables.)
constexpr int kMapSteps = 64;
using Table = std::array<std::array<float, 3>, kMapSteps + 1>;

const Table* table_of(Colormap map) {
  static const Table viridis = {{
      {0.2670, 0.0049, 0.3294}, {0.2726, 0.0255, 0.3530}, {0.2770, 0.0502, 0.3755},
      {0.2802, 0.0732, 0.3969}, {0.2823, 0.0946, 0.4170}, {0.2832, 0.1153, 0.4358},
      {0.2829, 0.1354, 0.4530}, {0.2815, 0.1553, 0.4688}, {0.2789, 0.1749, 0.4830},
      {0.2753, 0.1942, 0.4956}, {0.2708, 0.2133, 0.5066}, {0.2654, 0.2321, 0.5162},
      {0.2593, 0.2507, 0.5244}, {0.2525, 0.2689, 0.5313}, {0.2454, 0.2867, 0.5370},
      {0.2379, 0.3042, 0.5417}, {0.2302, 0.3213, 0.5455}, {0.2225, 0.3381, 0.5486},
      {0.2148, 0.3545, 0.5510}, {0.2073, 0.3706, 0.5530}, {0.2000, 0.3864, 0.5545},
      {0.1929, 0.4019, 0.5557}, {0.1861, 0.4173, 0.5567}, {0.1796, 0.4324, 0.5574},
      {0.1733, 0.4474, 0.5579}, {0.1672, 0.4623, 0.5581}, {0.1613, 0.4770, 0.5581},
      {0.1554, 0.4918, 0.5579}, {0.1497, 0.5064, 0.5573}, {0.1440, 0.5211, 0.5564},
      {0.1384, 0.5358, 0.5551}, {0.1331, 0.5504, 0.5533}, {0.1281, 0.5651, 0.5509},
      {0.1239, 0.5798, 0.5479}, {0.1209, 0.5945, 0.5442}, {0.1195, 0.6091, 0.5397},
      {0.1203, 0.6238, 0.5343}, {0.1240, 0.6383, 0.5280}, {0.1310, 0.6529, 0.5208},
      {0.1414, 0.6673, 0.5126}, {0.1554, 0.6815, 0.5032}, {0.1727, 0.6956, 0.4928},
      {0.1930, 0.7096, 0.4812}, {0.2160, 0.7232, 0.4685}, {0.2415, 0.7366, 0.4545},
      {0.2691, 0.7497, 0.4394}, {0.2986, 0.7624, 0.4230}, {0.3299, 0.7748, 0.4054},
      {0.3629, 0.7867, 0.3866}, {0.3972, 0.7981, 0.3665}, {0.4330, 0.8091, 0.3453},
      {0.4700, 0.8194, 0.3228}, {0.5081, 0.8292, 0.2992}, {0.5472, 0.8384, 0.2745},
      {0.5873, 0.8470, 0.2489}, {0.6280, 0.8549, 0.2224}, {0.6694, 0.8622, 0.1954},
      {0.7110, 0.8689, 0.1685}, {0.7529, 0.8751, 0.1427}, {0.7946, 0.8808, 0.1196},
      {0.8359, 0.8861, 0.1025}, {0.8766, 0.8912, 0.0953}, {0.9166, 0.8961, 0.1008},
      {0.9554, 0.9011, 0.1182}, {0.9932, 0.9062, 0.1439},
  }};
  static const Table plasma = {{
      {0.0504, 0.0298, 0.5280}, {0.0962, 0.0252, 0.5470}, {0.1321, 0.0223, 0.5631},
      {0.1637, 0.0202, 0.5773}, {0.1929, 0.0184, 0.5901}, {0.2207, 0.0165, 0.6019},
      {0.2474, 0.0145, 0.6126}, {0.2735, 0.0122, 0.6225}, {0.2991, 0.0096, 0.6314},
      {0.3243, 0.0070, 0.6392}, {0.3492, 0.0045, 0.6460}, {0.3738, 0.0023, 0.6517},
      {0.3983, 0.0009, 0.6560}, {0.4225, 0.0006, 0.6588}, {0.4464, 0.0020, 0.6602},
      {0.4701, 0.0054, 0.6600}, {0.4934, 0.0115, 0.6580}, {0.5164, 0.0208, 0.6544},
      {0.5390, 0.0339, 0.6491}, {0.5611, 0.0503, 0.6421}, {0.5827, 0.0672, 0.6335},
      {0.6038, 0.0844, 0.6236}, {0.6242, 0.1018, 0.6123}, {0.6441, 0.1193, 0.6000},
      {0.6633, 0.1369, 0.5869}, {0.6820, 0.1545, 0.5730}, {0.7000, 0.1722, 0.5588},
      {0.7174, 0.1899, 0.5442}, {0.7342, 0.2075, 0.5295}, {0.7505, 0.2251, 0.5148},
      {0.7663, 0.2427, 0.5002}, {0.7816, 0.2604, 0.4857}, {0.7964, 0.2780, 0.4713},
      {0.8108, 0.2956, 0.4572}, {0.8248, 0.3133, 0.4432}, {0.8383, 0.3311, 0.4293},
      {0.8515, 0.3490, 0.4157}, {0.8643, 0.3670, 0.4021}, {0.8766, 0.3852, 0.3886},
      {0.8885, 0.4036, 0.3752}, {0.9000, 0.4222, 0.3618}, {0.9111, 0.4410, 0.3484},
      {0.9216, 0.4601, 0.3350}, {0.9316, 0.4795, 0.3216}, {0.9410, 0.4992, 0.3081},
      {0.9498, 0.5193, 0.2947}, {0.9580, 0.5397, 0.2811}, {0.9655, 0.5605, 0.2676},
      {0.9722, 0.5817, 0.2541}, {0.9782, 0.6033, 0.2406}, {0.9833, 0.6254, 0.2272},
      {0.9875, 0.6478, 0.2140}, {0.9908, 0.6706, 0.2010}, {0.9931, 0.6939, 0.1886},
      {0.9943, 0.7176, 0.1768}, {0.9945, 0.7417, 0.1660}, {0.9934, 0.7663, 0.1566},
      {0.9911, 0.7912, 0.1492}, {0.9875, 0.8166, 0.1443}, {0.9825, 0.8423, 0.1423},
      {0.9762, 0.8684, 0.1434}, {0.9683, 0.8949, 0.1471}, {0.9592, 0.9216, 0.1516},
      {0.9491, 0.9485, 0.1521}, {0.9400, 0.9752, 0.1313},
  }};
  static const Table coolwarm = {{
      {0.2298, 0.2987, 0.7537}, {0.2480, 0.3259, 0.7776}, {0.2662, 0.3531, 0.8015},
      {0.2851, 0.3798, 0.8232}, {0.3039, 0.4065, 0.8449}, {0.3233, 0.4326, 0.8643},
      {0.3428, 0.4587, 0.8837}, {0.3629, 0.4841, 0.9006}, {0.3830, 0.5094, 0.9173},
      {0.4037, 0.5338, 0.9315}, {0.4244, 0.5581, 0.9455}, {0.4455, 0.5814, 0.9569},
      {0.4667, 0.6045, 0.9680}, {0.4882, 0.6264, 0.9765}, {0.5096, 0.6482, 0.9847},
      {0.5313, 0.6686, 0.9901}, {0.5530, 0.6888, 0.9952}, {0.5746, 0.7075, 0.9976},
      {0.5963, 0.7261, 0.9997}, {0.6177, 0.7429, 0.9990}, {0.6392, 0.7595, 0.9980},
      {0.6602, 0.7743, 0.9943}, {0.6813, 0.7888, 0.9902}, {0.7017, 0.8015, 0.9835},
      {0.7221, 0.8138, 0.9764}, {0.7418, 0.8241, 0.9668}, {0.7614, 0.8342, 0.9568},
      {0.7801, 0.8420, 0.9443}, {0.7986, 0.8496, 0.9315}, {0.8161, 0.8550, 0.9164},
      {0.8334, 0.8600, 0.9009}, {0.8494, 0.8628, 0.8832}, {0.8654, 0.8647, 0.8651},
      {0.8816, 0.8572, 0.8431}, {0.8976, 0.8488, 0.8208}, {0.9110, 0.8382, 0.7977},
      {0.9239, 0.8272, 0.7745}, {0.9343, 0.8142, 0.7506}, {0.9443, 0.8008, 0.7267},
      {0.9517, 0.7853, 0.7024}, {0.9587, 0.7696, 0.6780}, {0.9631, 0.7520, 0.6534},
      {0.9672, 0.7340, 0.6287}, {0.9686, 0.7142, 0.6041}, {0.9698, 0.6942, 0.5794},
      {0.9684, 0.6723, 0.5548}, {0.9667, 0.6503, 0.5303}, {0.9624, 0.6266, 0.5060},
      {0.9579, 0.6028, 0.4818}, {0.9508, 0.5773, 0.4580}, {0.9435, 0.5517, 0.4343},
      {0.9338, 0.5245, 0.4111}, {0.9238, 0.4972, 0.3880}, {0.9115, 0.4684, 0.3656},
      {0.8990, 0.4395, 0.3433}, {0.8841, 0.4089, 0.3217}, {0.8691, 0.3783, 0.3003},
      {0.8519, 0.3456, 0.2798}, {0.8346, 0.3128, 0.2593}, {0.8151, 0.2771, 0.2399},
      {0.7956, 0.2412, 0.2205}, {0.7741, 0.1993, 0.2023}, {0.7525, 0.1570, 0.1841},
      {0.7291, 0.0864, 0.1672}, {0.7057, 0.0156, 0.1502},
  }};
  switch (map) {
    case Colormap::viridis:
      return &viridis;
    case Colormap::plasma:
      return &plasma;
    case Colormap::coolwarm:
      return &coolwarm;
    default:
      return nullptr;  // grey: t itself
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

NoValueColor colormap_no_value(Colormap map) {
  // Mid grey was the same for every map: the grey map's middle, a real value's colour there.
  switch (map) {
    case Colormap::coolwarm:
      return {"yellow", {1, 1, 0}};
    case Colormap::grey:
      return {"red", {1, 0, 0}};
    default:
      return {"grey", {0.5f, 0.5f, 0.5f}};
  }
}

Rgb colormap_color(Colormap map, float t) {
  t = std::clamp(t, 0.0f, 1.0f);
  const Table* table = table_of(map);
  if (!table) return {t, t, t};
  const float at = t * kMapSteps;
  const int k = std::min(int(at), kMapSteps - 1);
  const float f = at - k;
  const auto &a = (*table)[k], &b = (*table)[k + 1];
  return {a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])};
}

}  // namespace osao
