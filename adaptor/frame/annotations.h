// What a frame says in words and marks, drawn into its picture after the picture is averaged
// down, on the rank that writes it (docs/deck.md, "Labels, legend, scale bar"): `label` lines
// with the step, the time and host values substituted, the `color_by` map's `legend`, and a
// `scalebar`.
#pragma once

#include <map>
#include <memory>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "camera.h"
#include "config/label_text.h"
#include "config/settings.h"
#include "frame.h"
#include "text.h"

namespace osao {

// `values` as the legend and the scale bar write them: alike (one number of decimals, or all
// with an exponent outside 1e-4 .. 1e6), each within a thousandth of `range` (the legend's span;
// 0 for a single number) or to 6 significant digits, with the fewest digits that tell them
// apart: 1000 is "1000", the ticks of 1234.5 .. 1237.5 "1237.5", "1236.0", "1234.5".
std::vector<std::string> number_texts(const std::vector<double>& values, double range);

class Annotations {
 public:
  // Opens the font when the settings draw anything (std::runtime_error when it cannot).
  explicit Annotations(const Settings& settings);
  bool empty() const { return !text_; }
  // The value of {v_NAME} in the following frames' labels.
  void set_value(const std::string& name, double value) { values_[name] = value; }
  // The values as they are now are step `step`'s: its pictures, drawn later (`queue`: fetched
  // at the next rendered step, after the host has set that step's), show them.
  void hold_values(long long step);
  // Draws into `image`. `appearance`: the colour map's range as the frame used it (color_by
  // auto). `pixel_size`: world units per pixel of `image` (0: a perspective view, no scale bar).
  void draw(FrameImage& image, long long step, double time, const Appearance& appearance,
            double pixel_size);
  // The bands of a width x height picture that the legend, the labels at its corners and edges
  // and the scale bar take (a label `at X Y` is where the user put it, and takes none), as
  // fractions: `zoom fit` and `zoom box` frame the particles in the rest. `orthographic`: the
  // scale bar is drawn. At most half of each side is given up; nothing on: no bands.
  Inset room(int width, int height, const Appearance& appearance, bool orthographic);
  // What the pictures left out or cut since the last call (a scale bar that does not fit, a
  // label past the picture's edge): each kind said once a run.
  std::vector<std::string> take_notes();

 private:
  // The legend's space in a width x height picture, drawn into `image` unless it is null.
  Rect draw_legend(FrameImage* image, int width, int height, const Appearance& appearance,
                   int pixels);
  Rect draw_scalebar(FrameImage& image, double pixel_size, int pixels);
  std::string scalebar_text() const;
  void note(const std::string& kind, const std::string& message);

  const Settings& settings_;
  std::vector<std::set<std::string>> label_names_;  // each label's {v_NAME} names
  std::unique_ptr<TextRenderer> text_;
  std::map<std::string, double> values_;
  std::map<long long, std::map<std::string, double>> held_;  // steps drawn, not yet annotated
  std::vector<std::string> notes_;
  std::set<std::string> noted_;
  // Each corner label's widest text so far, by (label, picture width, height): its placement.
  std::map<std::tuple<size_t, int, int>, int> widest_;
};

}  // namespace osao
