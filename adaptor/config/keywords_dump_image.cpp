// LAMMPS `dump image` and `dump_modify` words on osao's lines (config/keywords.h): their
// spellings of osao's keywords, the ones osao reads in its own way, and the ones it refuses
// with what to write instead.
#include "keywords.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <string>

#include "palette.h"

namespace osao {

// `dump image` spellings, so a LAMMPS user's line works unchanged.
const std::map<std::string, std::string>& keyword_aliases() {
  static const std::map<std::string, std::string> a = {{"acolor", "color"},
                                                       {"adiam", "diameter"},
                                                       {"bgcolor", "background"},
                                                       {"backcolor", "background"}};
  return a;
}

namespace {

// The values of a refused keyword up to the next keyword, so that the message names the keyword
// and not a value after it.
void skip_values(Cursor& c) {
  while (c.has_value() && !is_setting_keyword(c.peek())) c.word("");
}

}  // namespace

// `dump image` and `dump_modify` keywords that osao reads in its own way, or refuses with what to
// write instead (docs/lammps.md has the table).
namespace {

// `ssao`
void read_ssao(Cursor& c, Settings& s) {
  // ssao yes SEED DFACTOR: dump image's screen-space AO; osao's own AO stands for it.
  const bool on = c.yes_no();
  for (int k = 0; k < 2 && c.has_value() && !is_setting_keyword(c.peek()); ++k)
    c.number(k ? "the darkening factor" : "the random seed", -1e18, 1e18);
  if (!on) s.style.ao = AoMode::off;
  s.notes.push_back(on ? "ssao yes: osao's object-space ambient occlusion (keyword ao) "
                         "stands for dump image's screen-space one; its seed and factor "
                         "are not used"
                       : "ssao no: ambient occlusion off (ao off); remove it for osao's "
                         "ambient occlusion");
}

// `element`
void read_element(Cursor& c, Settings& s) {
  // dump_modify element E1 E2 ...: type N is drawn in the colour and size of element EN.
  int type = 0;
  std::string recased;  // the symbols read in another case than the table's, for a note
  while (c.has_value() && !is_setting_keyword(c.peek())) {
    std::string name = c.word("an element symbol");
    auto e = element_style(name);
    if (!e) {
      // In any case (c, CL, cl as C, Cl): the symbols differ in more than case, so the one that
      // matches is the only one. A two-letter one is said (CA, a carbon alpha's name, is Ca).
      for (const std::string& symbol : element_symbols())
        if (symbol.size() == name.size() &&
            std::equal(symbol.begin(), symbol.end(), name.begin(), [](char a, char b) {
              return std::tolower(static_cast<unsigned char>(a)) ==
                     std::tolower(static_cast<unsigned char>(b));
            })) {
          if (name.size() > 1) recased += (recased.empty() ? "" : ", ") + name + " as " + symbol;
          name = symbol;
          e = element_style(name);
          break;
        }
    }
    if (!e)
      c.fail("keyword 'element': unknown element '" + name + "' (symbols like C, Fe, Cu)",
             nearest_word(name, element_symbols()));
    ++type;
    set_types(s.appearance.type_color, {type, type}, e->color, Rgb{-1, -1, -1});
    set_types(s.appearance.type_radius, {type, type}, float(0.5 * e->diameter), 0.f);
  }
  if (type == 0) c.fail("keyword 'element' needs an element symbol per atom type: element C H O");
  if (!recased.empty())
    s.notes.push_back("element: read " + recased +
                      " (element symbols are read in any case: a carbon alpha's CA is calcium, a "
                      "carbon is C)");
  if (type > s.highest_type)
    s.highest_type = type,
    s.highest_type_at = "keyword 'element'" + (c.where().empty() ? "" : " at " + c.where());
}

// `fsaa yes|no`: dump image's full-scene anti-aliasing, 4 samples a pixel (2 x 2, as its own).
void read_fsaa(Cursor& c, Settings& s) {
  s.samples = c.yes_no() ? 4 : 1;
}

// `pad`
void read_pad(Cursor& c, Settings& s) {
  s.pad = int(c.integer("the digits of the step in file names (0: not padded)", 0, 20));
}

// `atom`
void read_atom(Cursor& c, Settings&) {
  if (!c.yes_no())
    c.fail("keyword 'atom no': osao draws atoms; without them there is no picture", "", true);
}

// `bond COLOR WIDTH`, as dump image's: COLOR atom (each half its atom's colour), type (the
// bond type's, `bcolor`) or none (no bonds); WIDTH a diameter, atom (the smaller atom's), type
// (`bdiam`'s) or none.
void read_bond(Cursor& c, Settings& s) {
  BondLooks& b = s.appearance.bonds;
  const std::string color = c.choice({"atom", "type", "none"});
  b.draw = color != "none";
  b.by_type = color == "type";
  // The width words first: `atom` is a keyword of its own too (`atom yes`).
  const std::string width = c.has_value() ? c.peek() : "";
  if (width == "atom" || width == "type" || width == "none") {
    c.word("");
    if (width == "none") b.draw = false;
    b.width = width == "atom"   ? BondLooks::Width::atom
              : width == "type" ? BondLooks::Width::type
                                : b.width;
    return;
  }
  if (!c.has_value() || is_setting_keyword(width)) {
    if (b.draw)
      c.fail("keyword 'bond " + color +
             "' needs a width after it: a diameter, atom or type (bond atom 0.5)");
    return;
  }
  b.width = BondLooks::Width::number;
  b.diameter = c.number("the bond diameter (or atom, type, none)", 1e-9, 1e9);
}

// `bcolor TYPES COLOR`: the colour of bond types (with `bond type ...`), C1/C2/... cycling.
void read_bcolor(Cursor& c, Settings& s) {
  const auto range = c.type_range(kMaxTypes, nullptr, "bond type");
  std::vector<Rgb>& table = s.appearance.bonds.type_color;
  if (c.has_value() && c.peek().find('/') != std::string::npos) {
    const std::vector<Rgb> cycle = c.color_list();
    for (int t = range.first; t <= range.second; ++t)
      set_types(table, {t, t}, cycle[size_t(t - range.first) % cycle.size()], Rgb{-1, -1, -1});
    return;
  }
  set_types(table, range, c.color(), Rgb{-1, -1, -1});
}

// `bdiam TYPES D`: the diameter of bond types (with `bond ... type`).
void read_bdiam(Cursor& c, Settings& s) {
  const auto range = c.type_range(kMaxTypes, nullptr, "bond type");
  set_types(s.appearance.bonds.type_diameter, range, float(c.number("a bond diameter", 1e-9, 1e9)),
            0.f);
}

}  // namespace

const KeywordTable& dump_image_keywords() {
  auto refuse = [](const char* instead) {
    return [instead](Cursor& c, Settings&) {
      c.fail("keyword '" + c.keyword() + "' (dump image) is not supported by osao: " + instead, "",
             true);
    };
  };
  // yes/no keywords whose `no` is what osao does anyway.
  auto only_no = [](const char* why) {
    return [why](Cursor& c, Settings&) {
      if (c.yes_no()) c.fail("keyword '" + c.keyword() + " yes': " + why, "", true);
    };
  };
  static const KeywordTable h = {
      {"ssao", read_ssao},
      {"element", read_element},
      {"pad", read_pad},
      {"fsaa", read_fsaa},
      {"atom", read_atom},
      {"bond", read_bond},
      {"subbox", only_no("osao does not draw the processors' sub-domains; remove it")},
      {"amap", refuse("on the fix osao line it sets the range of color_by; elsewhere write "
                      "color_by NAME MAP MIN MAX (MAP viridis, plasma, coolwarm or grey)")},
      {"bcolor", read_bcolor},
      {"bdiam", read_bdiam},
      {"line", refuse("osao draws atoms as spheres; use dump image for line particles")},
      {"tri", refuse("osao draws atoms as spheres; use dump image for triangles")},
      {"body", refuse("osao draws atoms as spheres; use dump image for bodies")},
      {"fix", refuse("osao does not draw a fix's objects; use dump image for them")},
      {"persp", refuse("write projection persp FOV (a vertical field of view in degrees)")},
      {"framerate", refuse("write movie FILE fps N")},
      {"bitrate", refuse("write movie FILE fps N (ffmpeg picks the bit rate)")},
      {"gmap", refuse("osao draws atoms, not grids")},
      {"region", refuse("draw a group: `group NAME region REGION`, then fix ID NAME osao ...")},
      {"thresh",
       refuse("draw a dynamic group: `group NAME dynamic all var V`, then fix ID NAME osao ...")},
      {"first", refuse("the fix renders at each run's set-up (see docs/lammps.md)")},
      {"every/time", refuse("N on the fix line is the interval in steps")},
      {"sort", refuse("the order of atoms does not change the picture; remove it")},
      {"unwrap", refuse("osao draws atoms where the simulation has them; remove it")},
  };
  return h;
}

}  // namespace osao
