#include "annotations.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "palette.h"

namespace osao {

namespace {

using Color = std::array<float, 3>;

// White on a dark background, black on a light one.
Color contrast(const RenderStyle& style) {
  const auto& b = style.background;
  const float luma = 0.2126f * b[0] + 0.7152f * b[1] + 0.0722f * b[2];
  return luma < 0.5f ? Color{1, 1, 1} : Color{0, 0, 0};
}

void fill(FrameImage& image, int x0, int y0, int x1, int y1, const Color& c) {
  x0 = std::max(x0, 0), y0 = std::max(y0, 0);
  x1 = std::min(x1, image.width), y1 = std::min(y1, image.height);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      uint8_t* p = &image.rgba[4 * (size_t(y) * image.width + x)];
      for (int k = 0; k < 3; ++k) p[k] = uint8_t(std::lround(std::clamp(c[k], 0.0f, 1.0f) * 255));
    }
}

std::string short_number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", v);
  return text;
}

}  // namespace

Annotations::Annotations(const Settings& settings) : settings_(settings) {
  if (settings.labels.empty() && !settings.legend && settings.scalebar <= 0) return;
  text_ =
      std::make_unique<TextRenderer>(settings.font.empty() ? default_font_file() : settings.font);
}

void Annotations::draw(FrameImage& image, long long step, double time, const Appearance& appearance,
                       double pixel_size) {
  if (!text_) return;
  const int margin = std::max(4, image.height / 50);
  const int standard = std::max(8, image.height / 25);
  // Labels at one corner stack away from it, in the order written.
  std::map<std::string, int> stacked;
  for (const LabelSpec& label : settings_.labels) {
    const std::string text = format_label(label.text, step, time, values_);
    const int pixels = label.size > 0 ? label.size : standard;
    const TextRenderer::Extent e = text_->measure(text, pixels);
    const int h = e.ascent + e.descent;
    int x = int(std::lround(label.x * image.width)), y = int(std::lround(label.y * image.height));
    const std::string& at = label.corner;
    if (!at.empty()) {
      const bool right = at.find("right") != std::string::npos;
      const bool bottom = at.compare(0, 6, "bottom") == 0;
      const bool middle = at == "top" || at == "bottom";
      x = middle ? (image.width - e.width) / 2 : right ? image.width - margin - e.width : margin;
      int& offset = stacked[at];
      y = bottom ? image.height - margin - h - offset : margin + offset;
      offset += h + margin / 2;
    }
    text_->draw(image, text, pixels, x, y,
                label.color[0] < 0 ? contrast(settings_.style) : label.color);
  }
  if (settings_.legend && appearance.color_by_scalar) draw_legend(image, appearance, standard);
  if (settings_.scalebar > 0 && pixel_size > 0) draw_scalebar(image, pixel_size, standard);
}

// At the right, centred: the map as a bar from its low end (bottom) to its high end, the values
// at both ends and the middle, the name above.
void Annotations::draw_legend(FrameImage& image, const Appearance& appearance, int pixels) {
  const Color ink = contrast(settings_.style);
  const int margin = std::max(4, image.height / 50), small = std::max(8, pixels * 4 / 5);
  const int bar_w = std::max(4, pixels * 2 / 3), bar_h = image.height * 2 / 5;
  const int x1 = image.width - margin, x0 = x1 - bar_w;
  const int y0 = (image.height - bar_h) / 2;
  for (int k = 0; k < bar_h; ++k) {
    const Rgb c =
        colormap_color(appearance.colormap, 1.0f - float(k) / float(std::max(bar_h - 1, 1)));
    fill(image, x0, y0 + k, x1, y0 + k + 1, {c[0], c[1], c[2]});
  }
  const double lo = appearance.scalar_min, hi = appearance.scalar_max;
  const double ticks[3] = {hi, 0.5 * (lo + hi), lo};
  for (int t = 0; t < 3; ++t) {
    const std::string v = short_number(ticks[t]);
    const TextRenderer::Extent e = text_->measure(v, small);
    const int y = y0 + t * (bar_h - 1) / 2;
    fill(image, x0 - margin / 2, y, x0, y + 1, ink);  // the tick
    text_->draw(image, v, small, x0 - margin / 2 - 2 - e.width, y - (e.ascent + e.descent) / 2,
                ink);
  }
  const std::string& name = settings_.color_by;
  const TextRenderer::Extent e = text_->measure(name, small);
  text_->draw(image, name, small, std::max(0, x1 - e.width), y0 - margin / 2 - e.ascent - e.descent,
              ink);
}

// At the bottom left: a bar `scalebar` world units long, its length and unit above it.
void Annotations::draw_scalebar(FrameImage& image, double pixel_size, int pixels) {
  const Color ink = contrast(settings_.style);
  const int margin = std::max(4, image.height / 50);
  const int length = int(std::lround(settings_.scalebar / pixel_size));
  if (length < 1 || length > image.width - 2 * margin) return;  // the run's log says so
  const int thick = std::max(2, pixels / 6);
  const int y1 = image.height - margin, y0 = y1 - thick;
  fill(image, margin, y0, margin + length, y1, ink);
  const std::string text = short_number(settings_.scalebar) + " " + settings_.scalebar_unit;
  const TextRenderer::Extent e = text_->measure(text, pixels);
  // Centred over the bar, but not off the picture's left edge (a bar shorter than its text).
  text_->draw(image, text, pixels, std::max(margin, margin + (length - e.width) / 2),
              y0 - margin / 2 - e.ascent - e.descent, ink);
}

}  // namespace osao
