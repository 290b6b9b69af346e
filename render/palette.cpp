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

// A subset of the X11 names that `dump image` accepts.
const NamedColor kColors[] = {
    {"white", 255, 255, 255},     {"black", 0, 0, 0},         {"red", 255, 0, 0},
    {"green", 0, 255, 0},         {"blue", 0, 0, 255},        {"yellow", 255, 255, 0},
    {"aqua", 0, 255, 255},        {"cyan", 0, 255, 255},      {"magenta", 255, 0, 255},
    {"orange", 255, 165, 0},      {"purple", 128, 0, 128},    {"gray", 128, 128, 128},
    {"grey", 128, 128, 128},      {"silver", 192, 192, 192},  {"darkgray", 169, 169, 169},
    {"lightgray", 211, 211, 211}, {"brown", 165, 42, 42},     {"pink", 255, 192, 203},
    {"gold", 255, 215, 0},        {"navy", 0, 0, 128},        {"teal", 0, 128, 128},
    {"olive", 128, 128, 0},       {"lime", 0, 255, 0},        {"maroon", 128, 0, 0},
    {"violet", 238, 130, 238},    {"skyblue", 135, 206, 235}, {"steelblue", 70, 130, 180},
    {"tomato", 255, 99, 71},      {"coral", 255, 127, 80},    {"salmon", 250, 128, 114},
    {"orchid", 218, 112, 214},    {"tan", 210, 180, 140},     {"khaki", 240, 230, 140},
    {"indigo", 75, 0, 130},       {"crimson", 220, 20, 60},   {"forestgreen", 34, 139, 34},
    {"darkblue", 0, 0, 139},      {"darkred", 139, 0, 0},     {"darkgreen", 0, 100, 0},
};

Rgb to_rgb(unsigned char r, unsigned char g, unsigned char b) {
  return {r / 255.0f, g / 255.0f, b / 255.0f};
}

}  // namespace

std::optional<Rgb> parse_color(const std::string& text) {
  std::string name = text;
  for (char& c : name) c = char(std::tolower(static_cast<unsigned char>(c)));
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
      {"red", 255, 0, 0},        {"green", 0, 255, 0},    {"blue", 0, 0, 255},
      {"yellow", 255, 255, 0},   {"cyan", 0, 255, 255},   {"magenta", 255, 0, 255},
      {"orange", 255, 165, 0},   {"purple", 128, 0, 128}, {"skyblue", 135, 206, 235},
      {"silver", 192, 192, 192},
  };
  constexpr int n = sizeof(palette) / sizeof(palette[0]);
  const auto& c = palette[((type - 1) % n + n) % n];
  return to_rgb(c.r, c.g, c.b);
}

}  // namespace osao
