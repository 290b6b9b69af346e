#include "annotations.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "palette.h"

namespace osao {

namespace {

using Color = std::array<float, 3>;

// White on a dark colour, black on a light one.
Color contrast(const Color& b) {
  const float luma = 0.2126f * b[0] + 0.7152f * b[1] + 0.0722f * b[2];
  return luma < 0.5f ? Color{1, 1, 1} : Color{0, 0, 0};
}
Color contrast(const RenderStyle& style) {
  return contrast(Color{style.background[0], style.background[1], style.background[2]});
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

// `rect` three quarters of the way to `background`: text over particles stays readable.
void veil(FrameImage& image, const Rect& rect, const std::array<float, 3>& background) {
  const int x0 = std::max(rect.x0, 0), y0 = std::max(rect.y0, 0);
  const int x1 = std::min(rect.x1, image.width), y1 = std::min(rect.y1, image.height);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      uint8_t* p = &image.rgba[4 * (size_t(y) * image.width + x)];
      for (int k = 0; k < 3; ++k)
        p[k] = uint8_t(
            std::lround(0.25f * p[k] + 0.75f * 255 * std::clamp(background[k], 0.0f, 1.0f)));
    }
}

// Over the particles a text has no veil: an outline of the colour that contrasts with its own,
// a fourteenth of its height, keeps it readable over atoms of its colour (white text over white
// or silver atoms could not be read).
int outline_width(int pixels) {
  return std::max(1, pixels / 14);
}
void draw_outlined(TextRenderer& renderer, FrameImage& image, const std::string& text, int pixels,
                   int x, int y, const Color& ink) {
  const int w = outline_width(pixels);
  for (int dy = -w; dy <= w; ++dy)
    for (int dx = -w; dx <= w; ++dx)
      if ((dx || dy) && dx * dx + dy * dy <= w * w + 1)
        renderer.draw(image, text, pixels, x + dx, y + dy, contrast(ink));
  renderer.draw(image, text, pixels, x, y, ink);
}

// Margins and fonts follow the picture's shorter side: by its height alone a 300 x 1200
// picture had 48-pixel text, the legend over 60 % of its width.
int margin_of(int width, int height) {
  return std::max(4, std::min(width, height) / 50);
}

// The text's height: a 25th of the shorter side.
int standard_size(int width, int height) {
  return std::max(8, std::min(width, height) / 25);
}

int scalebar_thickness(int pixels) {
  return std::max(2, pixels / 6);
}
// The rows the scale bar takes above the bottom edge of the picture: its margin, the bar, half a
// margin, its text, and the outline about them.
int scalebar_rows(int margin, int pixels, const TextRenderer::Extent& text) {
  return margin + scalebar_thickness(pixels) + margin / 2 + text.ascent + text.descent +
         outline_width(pixels);
}

// For the notes: how many pixels, what lengths fit.
std::string short_number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", v);
  return text;
}

}  // namespace

std::vector<std::string> number_texts(const std::vector<double>& values, double range) {
  double largest = 0;
  for (double v : values) largest = std::max(largest, std::abs(v));
  const bool fixed = largest == 0 || (largest >= 1e-4 && largest < 1e6);
  std::vector<std::string> texts(values.size());
  for (int digits = 0; digits <= 17; ++digits) {
    bool close = true;
    for (size_t k = 0; k < values.size(); ++k) {
      char text[64];
      std::snprintf(text, sizeof text, fixed ? "%.*f" : "%.*e", digits, values[k]);
      const double shown = std::strtod(text, nullptr);
      // "-0.0" of a tick that rounds to nothing is 0.0; beside exponents 0 is "0", not "0e+00".
      texts[k] = shown == 0 && !fixed ? "0" : shown == 0 && text[0] == '-' ? text + 1 : text;
      close = close &&
              std::abs(shown - values[k]) <= std::max(1e-3 * range, 5e-6 * std::abs(values[k]));
    }
    bool apart = true;
    for (size_t k = 1; k < texts.size(); ++k)
      apart = apart && std::find(texts.begin(), texts.begin() + k, texts[k]) == texts.begin() + k;
    if (close && (apart || !(range > 0))) break;
  }
  return texts;
}

Annotations::Annotations(const Settings& settings) : settings_(settings) {
  for (const LabelSpec& label : settings.labels) label_names_.push_back(label_values(label.text));
  if (settings.labels.empty() && !settings.legend && settings.scalebar <= 0) return;
  text_ =
      std::make_unique<TextRenderer>(settings.font.empty() ? default_font_file() : settings.font);
}

void Annotations::draw(FrameImage& image, long long step, double time, const Appearance& appearance,
                       double pixel_size) {
  if (!text_) return;
  const int margin = margin_of(image.width, image.height);
  const int standard = standard_size(image.width, image.height);
  // What is drawn so far: a label at an edge or corner moves away from its edge past whatever it
  // would cover (the legend, the scale bar, the labels before it), so that none is drawn over
  // another; the first label at a corner stays nearest it.
  std::vector<Rect> taken;
  const bool legend = settings_.legend && appearance.color_by_scalar;  // taken[0]
  if (legend) taken.push_back(draw_legend(&image, image.width, image.height, appearance, standard));
  if (settings_.scalebar > 0) {
    const Rect bar = draw_scalebar(image, pixel_size, standard);
    if (bar.x1 > bar.x0) taken.push_back(bar);
  }
  // The values held for this step (the steps before it are done with), else those set last.
  held_.erase(held_.begin(), held_.lower_bound(step));
  const auto held = held_.find(step);
  const std::map<std::string, double>& values = held != held_.end() ? held->second : values_;
  for (size_t k = 0; k < settings_.labels.size(); ++k) {
    const LabelSpec& label = settings_.labels[k];
    const std::string text = format_label(label.text, step, time, values);
    if (!std::isfinite(time) && label_has_time(label.text))
      note("time",
           "the label's {time} is drawn '?': the frame has no time (osao-render takes it from a "
           "dump written with dump_modify time yes, .xtc, .trr and DCD frames, a .gro title's t=, "
           "XYZ's Time: or Time=; this file gives none)");
    for (const std::string& name : label_names_[k])
      if (!values.count(name))
        note("value " + name,
             "the label's {v_" + name +
                 "} has no value and is drawn '?': fix osao takes it "
                 "from the equal-style variable " +
                 name + ", the C API from osao_set_value(context, \"" + name +
                 "\", value) before each frame, Python from execute(..., values={'" + name +
                 "': value}); osao-render and osao-imd have no such values");
    const int pixels = label.size > 0 ? label.size : standard;
    const TextRenderer::Extent e = text_->measure(text, pixels);
    const int h = e.ascent + e.descent;
    int x = int(std::lround(label.x * image.width)), y = int(std::lround(label.y * image.height));
    Rect kept{x, y, x + e.width, y + h};  // the space it keeps from the labels after it
    bool past_legend = false;
    const std::string& at = label.corner;
    if (!at.empty()) {
      const bool right = at.find("right") != std::string::npos;
      const bool bottom = at.compare(0, 6, "bottom") == 0;
      const bool middle = at == "top" || at == "bottom";
      // Placed as its widest text so far in pictures of this size: a text that grows moves it
      // past what it would cover, one that shrinks back does not move it back ("time {time}"
      // at the bottom jumped over the scale bar and back, frame to frame, as its digits came
      // and went).
      int& widest = widest_[{k, image.width, image.height}];
      widest = std::max(widest, e.width);
      auto left_edge = [&](int width) {
        return middle ? (image.width - width) / 2 : right ? image.width - margin - width : margin;
      };
      x = left_edge(e.width);
      y = bottom ? image.height - margin - h : margin;
      for (size_t moved = 0; moved <= taken.size(); ++moved) {
        const Rect here{left_edge(widest), y, left_edge(widest) + widest, y + h};
        const auto hit =
            std::find_if(taken.begin(), taken.end(), [&](const Rect& r) { return r.meets(here); });
        if (hit == taken.end()) break;
        past_legend = past_legend || (legend && hit == taken.begin());
        y = bottom ? hit->y0 - margin / 2 - h : hit->y1 + margin / 2;
      }
      kept = {left_edge(widest), y, left_edge(widest) + widest, y + h};
    }
    const Rect drawn{x, y, x + e.width, y + h};
    // Past the legend, which stands in the middle of the right edge, a label leaves its corner
    // for the other half of the picture, among the other corner's labels: said, as it is not
    // where it was asked for (one that is cut is said so instead).
    const bool fits =
        drawn.x0 >= 0 && drawn.y0 >= 0 && drawn.x1 <= image.width && drawn.y1 <= image.height;
    if (fits && past_legend)
      note("label past legend " + std::to_string(k),
           "the label \"" + text + "\" at " + at + " would cover the legend and is drawn " +
               (at.compare(0, 6, "bottom") == 0 ? "above" : "below") +
               " it, in the other half of the picture: give it a smaller fontsize, a shorter "
               "text or another place");
    if (!fits)
      note("label", "the label \"" + text + "\" (" + std::to_string(e.width) + " x " +
                        std::to_string(h) + " pixels) does not fit the " +
                        std::to_string(image.width) + " x " + std::to_string(image.height) +
                        " picture where it is placed, and is cut: give it a smaller fontsize, "
                        "a shorter text or another place");
    const Color ink = label.color[0] < 0 ? contrast(settings_.style) : label.color;
    draw_outlined(*text_, image, text, pixels, x, y, ink);
    taken.push_back(kept);
  }
  const std::string missing = text_->take_missing();
  if (!missing.empty())
    note("glyphs",
         "the font " +
             (settings_.font.empty() ? std::string(default_font_file()) : settings_.font) +
             " has no glyph for '" + missing +
             "' and draws a box for each: give a font that has them with `font FILE` "
             "(Debian's fonts-noto-core, fonts-noto-cjk)");
}

Inset Annotations::room(int width, int height, const Appearance& appearance, bool orthographic) {
  Inset room;
  if (!text_ || width <= 0 || height <= 0) return room;
  const int margin = margin_of(width, height), standard = standard_size(width, height);
  Rect legend;
  if (settings_.legend && appearance.color_by_scalar)
    legend = draw_legend(nullptr, width, height, appearance, standard);
  const int right = legend.area() > 0 ? width - legend.x0 : 0;
  // Each corner's and edge's labels stack away from it, half a margin apart; the scale bar is
  // the first of the bottom left's. draw() moves a label past whatever it meets, of any corner
  // of its edge (a wide `top` label goes below `top_left`'s, a `bottom` one above the scale
  // bar), and the widths it meets by are not all known here (the bar's follows the camera):
  // each band is every item of its edge stacked, which may leave more room than needed, never
  // less.
  std::map<std::string, int> stacks;  // per corner: whether a right one reaches the legend
  int edge[2] = {0, 0};               // the top's and the bottom's items, stacked
  auto stack_on = [&](int& rows, int h) { rows = (rows ? rows + margin / 2 : margin) + h; };
  if (settings_.scalebar > 0 && orthographic) {
    stacks["bottom_left"] = edge[1] =
        scalebar_rows(margin, standard, text_->measure(scalebar_text(), standard));
  }
  for (const LabelSpec& label : settings_.labels) {
    if (label.corner.empty()) continue;
    const TextRenderer::Extent e =
        text_->measure(label.text, label.size > 0 ? label.size : standard);
    int& stack = stacks[label.corner];
    const int reach = (stack ? stack + margin / 2 : margin) + e.ascent + e.descent;
    // One at a right corner that reaches the legend is drawn past it, in the other half of the
    // picture (and said): a band at its edge would not keep it off the particles.
    const bool at_bottom = label.corner.compare(0, 6, "bottom") == 0;
    if (label.corner.find("right") != std::string::npos && legend.area() > 0 &&
        (at_bottom ? height - reach < legend.y1 : reach > legend.y0))
      continue;
    stack = reach;
    stack_on(edge[at_bottom], e.ascent + e.descent);
  }
  const int top = edge[0], bottom = edge[1];
  // Half a margin between a band and the particles. Past half the picture (a huge fontsize, a
  // title as wide as the picture) the overlays are drawn over the particles rather than leave
  // them a sliver.
  auto fraction = [&](int pixels, int side) {
    return pixels > 0 ? double(pixels + margin / 2) / side : 0.0;
  };
  room.right = std::min(0.5, fraction(right, width));
  room.top = fraction(top, height), room.bottom = fraction(bottom, height);
  if (room.top + room.bottom > 0.5) {
    const double scale = 0.5 / (room.top + room.bottom);
    room.top *= scale, room.bottom *= scale;
  }
  return room;
}

void Annotations::hold_values(long long step) {
  if (!values_.empty()) held_[step] = values_;
}

std::vector<std::string> Annotations::take_notes() {
  return std::exchange(notes_, {});
}

// "LENGTH UNIT", the scale bar's text.
std::string Annotations::scalebar_text() const {
  return number_texts({settings_.scalebar}, 0)[0] + " " + settings_.scalebar_unit;
}

void Annotations::note(const std::string& kind, const std::string& message) {
  if (noted_.insert(kind).second) notes_.push_back(message);
}

// At the right, centred: the map as a bar from its low end (bottom) to its high end, the values
// at both ends and the middle (one value: only the middle), the name above them, on a veil of the
// background so that it stays readable over the particles. Returns the space it takes.
Rect Annotations::draw_legend(FrameImage* image, int width, int height,
                              const Appearance& appearance, int pixels) {
  const Color ink = contrast(settings_.style);
  const int margin = margin_of(width, height), small = std::max(8, pixels * 4 / 5);
  const int bar_w = std::max(4, pixels * 2 / 3), bar_h = height * 2 / 5;
  const int x1 = width - margin, x0 = x1 - bar_w;
  const int y0 = (height - bar_h) / 2;
  const double lo = appearance.scalar_min, hi = appearance.scalar_max;
  const double ticks[3] = {hi, 0.5 * lo + 0.5 * hi, lo};
  // All one value so far (color_by auto before the values part): the map's middle, that value.
  const bool one = !(hi > lo);
  // A tick a millionth of the range from 0 is 0 (an auto range from 2.2e-08 to 0.25 read
  // "2.22e-08" beside "0.124").
  const double half = hi / 2 - lo / 2;  // halves: a range of -1e308 .. 1e308 stays finite
  std::vector<double> shown;
  for (double t : ticks) shown.push_back(std::abs(t) < 2e-6 * half ? 0.0 : t);
  const std::vector<std::string> values =
      one ? std::vector<std::string>(3, number_texts({shown[1]}, 0)[0])
          : number_texts(shown, 2 * half);
  TextRenderer::Extent extents[3];
  int widest = 0;
  for (int t = 0; t < 3; ++t) {
    extents[t] = text_->measure(values[t], small);
    widest = std::max(widest, extents[t].width);
  }
  // `legend yes title "TEXT"`'s, else the color_by name (c_pe, vx, scalar); "" draws none.
  const std::string name = settings_.legend_title.value_or(settings_.color_by);
  const TextRenderer::Extent title = text_->measure(name, small);
  // The name's line ends half a margin above the top value's (centred on the bar's top).
  const int half_value = (extents[0].ascent + extents[0].descent) / 2;
  const int title_top = y0 - half_value - margin / 2 - title.ascent - title.descent;
  const int title_x = std::max(0, x1 - title.width);
  const int pad = std::max(2, margin / 2);
  // The veil: behind the name's line, and behind the bar with its values.
  const Rect name_box{title_x - pad, title_top - pad, std::min(width, title_x + title.width + pad),
                      title_top + title.ascent + title.descent};
  // Ticks and the bar's outline as thick as the values' strokes: 1 pixel was a hairline at 4000
  // x 3000. The outline, in the text's colour, parts the bar's dark or light end from a
  // background of its colour.
  const int line = std::max(1, small / 12), left = x0 - line;
  const Rect bar_box{left - margin / 2 - 2 - widest - pad, y0 - half_value - pad / 2,
                     std::min(width, x1 + line + pad), y0 + bar_h + half_value + pad};
  const Rect taken =
      name.empty() ? bar_box
                   : Rect{std::min(name_box.x0, bar_box.x0), name_box.y0, bar_box.x1, bar_box.y1};
  if (!image) return taken;
  if (title_x + title.width > width)
    note("legend title", "the legend's title \"" + name + "\" (" + std::to_string(title.width) +
                             " pixels wide) does not fit the " + std::to_string(width) +
                             " pixels of the picture, and is cut: give a shorter title (legend "
                             "yes title \"TEXT\") or a wider picture");
  if (!name.empty()) veil(*image, name_box, settings_.style.background);
  veil(*image, bar_box, settings_.style.background);
  fill(*image, left, y0 - line, x1 + line, y0 + bar_h + line, ink);
  for (int k = 0; k < bar_h; ++k) {
    const Rgb c =
        colormap_color(appearance.colormap, 1.0f - float(k) / float(std::max(bar_h - 1, 1)));
    fill(*image, x0, y0 + k, x1, y0 + k + 1, {c[0], c[1], c[2]});
  }
  for (int t = one ? 1 : 0; t < (one ? 2 : 3); ++t) {
    const int y = y0 + t * (bar_h - 1) / 2;
    fill(*image, left - margin / 2, y - line / 2, left, y - line / 2 + line, ink);  // the tick
    text_->draw(*image, values[t], small, left - margin / 2 - 2 - extents[t].width,
                y - (extents[t].ascent + extents[t].descent) / 2, ink);
  }
  if (!name.empty()) text_->draw(*image, name, small, title_x, title_top, ink);
  return taken;
}

// At the bottom left: a bar `scalebar` world units long, its length and unit above it. Returns
// the space it takes (empty where it is left out: a perspective view, or a bar that would not
// fit the picture; said once).
Rect Annotations::draw_scalebar(FrameImage& image, double pixel_size, int pixels) {
  const std::string text = scalebar_text();
  if (pixel_size <= 0) {
    note("scalebar", "the scale bar (" + text +
                         ") is left out: a perspective view has no one scale (an orthographic "
                         "projection draws it)");
    return {};
  }
  const Color ink = contrast(settings_.style);
  const int margin = margin_of(image.width, image.height);
  const double wanted = settings_.scalebar / pixel_size;  // pixels (a double: it may be huge)
  if (image.width - 2 * margin < 1) {                     // no length fits
    note("scalebar", "the scale bar (" + text + ") is left out: this " +
                         std::to_string(image.width) + " x " + std::to_string(image.height) +
                         " picture is too small for a scale bar (it needs " +
                         std::to_string(2 * margin + 1) + " pixels of width or more)");
    return {};
  }
  if (!(wanted >= 0.5 && wanted <= image.width - 2 * margin)) {
    note("scalebar", "the scale bar (" + text + ") would be " + short_number(wanted) +
                         " pixels long in this " + std::to_string(image.width) +
                         " pixels wide picture, and is left out: give it a length from " +
                         short_number(pixel_size) + " to " +
                         short_number((image.width - 2 * margin) * pixel_size) + " " +
                         settings_.scalebar_unit);
    return {};
  }
  const int length = int(std::lround(wanted));
  const int y1 = image.height - margin, y0 = y1 - scalebar_thickness(pixels);
  // Outlined as the labels are (over atoms of its colour the bar and its text were lost).
  const int w = outline_width(pixels);
  fill(image, margin - w, y0 - w, margin + length + w, y1 + w, contrast(ink));
  fill(image, margin, y0, margin + length, y1, ink);
  const TextRenderer::Extent e = text_->measure(text, pixels);
  // Centred over the bar, but not off the picture's left edge (a bar shorter than its text).
  const int text_x = std::max(margin, margin + (length - e.width) / 2);
  const int text_top = y0 - margin / 2 - e.ascent - e.descent;
  draw_outlined(*text_, image, text, pixels, text_x, text_top, ink);
  return {margin - w, text_top - w, std::max(margin + length, text_x + e.width) + w, y1 + w};
}

}  // namespace osao
