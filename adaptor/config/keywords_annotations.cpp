// What a picture says (config/keywords.h): labels, the colour map's legend, a scale bar, and the
// font they are drawn in (frame/annotations.h draws them).
#include <cctype>
#include <string>

#include "keywords.h"
#include "label_text.h"

namespace osao {

namespace {

// `label "TEXT" [at CORNER | at X Y] [fontsize PIXELS] [fontcolor C]` (not `size` and
// `color`: those are keywords of their own, and a label would take them from the next one).
void read_label(Cursor& c, Settings& s) {
  LabelSpec label;
  label.text = c.word("the text, in quotes: label \"step {step}\"");
  // An empty or blank text draws nothing: a mistake (a variable not substituted), not a label.
  if (label.text.find_first_not_of(' ') == std::string::npos)
    c.fail("keyword 'label': the text \"" + label.text +
           "\" is empty and would draw nothing; give it one, in quotes: label \"step {step}\"");
  if (std::string why = label_problem(label.text); !why.empty())
    c.fail("keyword 'label': " + why + " in \"" + label.text + "\"");
  while (c.has_value() && !is_setting_keyword(c.peek())) {
    const std::string part = c.choice({"at", "fontsize", "fontcolor"});
    if (part == "fontsize") {
      label.size = int(c.integer("the text's height in pixels", 4, 1000));
    } else if (part == "fontcolor") {
      label.color = c.color();
    } else if (c.has_value() && (std::isdigit(static_cast<unsigned char>(c.peek()[0])) ||
                                 c.peek()[0] == '.' || c.peek()[0] == '-' || c.peek()[0] == '+')) {
      // A position, also a negative one: refused as outside [0, 1], not as an unknown corner.
      label.corner.clear();
      label.x = c.number("the label's left edge, a fraction of the width", 0, 1);
      label.y = c.number("the label's top edge, a fraction of the height", 0, 1);
    } else {
      label.corner =
          c.choice({"top_left", "top", "top_right", "bottom_left", "bottom", "bottom_right"});
    }
  }
  s.labels.push_back(label);
}

// `legend yes|no [title "TEXT"]`: TEXT the name above the bar (default the color_by name; ""
// none).
void read_legend(Cursor& c, Settings& s) {
  s.legend = c.yes_no();
  while (c.has_value() && !is_setting_keyword(c.peek())) {
    c.choice({"title"});
    const std::string title = c.word("the title, in quotes: legend yes title \"E (eV)\"");
    if (std::string why = drawn_text_problem(title); !why.empty())
      c.fail("keyword 'legend': the title " + why);
    s.legend_title = title;
  }
}

// `scalebar LENGTH UNIT`
void read_scalebar(Cursor& c, Settings& s) {
  s.scalebar = c.number("the bar's length in the simulation's distance units", 1e-30, 1e30);
  s.scalebar_unit = c.word("the unit's name to write beside it (nm, A, sigma)");
  // A length without its unit tells the reader nothing: refused, not drawn as a bare number.
  if (s.scalebar_unit.find_first_not_of(' ') == std::string::npos)
    c.fail("keyword 'scalebar': the unit \"" + s.scalebar_unit +
           "\" is empty; give the unit's name to write beside the length (nm, A, sigma)");
  if (std::string why = drawn_text_problem(s.scalebar_unit); !why.empty())
    c.fail("keyword 'scalebar': the unit " + why);
}

}  // namespace

const KeywordTable& annotation_keywords() {
  static const KeywordTable h = {
      {"label", read_label},
      {"legend", read_legend},
      {"scalebar", read_scalebar},
      {"font", [](Cursor& c, Settings& s) { s.font = c.file_name("a TrueType font file"); }},
  };
  return h;
}

}  // namespace osao
