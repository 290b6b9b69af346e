#include "settings.h"

#include "text.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <sstream>

#include <glm/glm.hpp>

#include "keywords.h"
#include "palette.h"
#include "stream/image_io.h"
#include "stream/image_stream.h"

namespace osao {

namespace {

// Every keyword of the topic tables, in one table.
const KeywordTable& handlers() {
  static const KeywordTable all = [] {
    KeywordTable t;
    for (const KeywordTable* part : {&view_keywords(), &style_keywords(), &ao_keywords(),
                                     &output_keywords(), &run_keywords(), &annotation_keywords()})
      t.insert(part->begin(), part->end());
    return t;
  }();
  return all;
}

}  // namespace

bool is_setting_keyword(const std::string& word) {
  const auto& k = setting_keywords();
  return std::find(k.begin(), k.end(), word) != k.end();
}

const std::vector<std::string>& setting_keywords() {
  static const std::vector<std::string> k = [] {
    std::vector<std::string> v;
    for (const auto& [name, h] : handlers()) v.push_back(name);
    for (const auto& [name, target] : keyword_aliases()) v.push_back(name);
    for (const auto& [name, h] : dump_image_keywords()) v.push_back(name);
    return v;
  }();
  return k;
}

std::string nearest_word(const std::string& word, const std::vector<std::string>& known) {
  std::string best;
  size_t best_d = std::max<size_t>(2, word.size() / 3) + 1;
  for (const auto& k : known) {
    // The distance is at least the difference in length: long garbage is not compared.
    if (std::max(word.size(), k.size()) - std::min(word.size(), k.size()) >= best_d) continue;
    // Levenshtein distance, one row at a time.
    std::vector<size_t> row(k.size() + 1);
    for (size_t j = 0; j <= k.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= word.size(); ++i) {
      size_t diag = row[0];
      row[0] = i;
      for (size_t j = 1; j <= k.size(); ++j) {
        size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (word[i - 1] != k[j - 1])});
        diag = up;
      }
    }
    if (row[k.size()] < best_d) best_d = row[k.size()], best = k;
  }
  return best;
}

void apply_settings(const std::vector<Token>& tokens, Settings& s) {
  Cursor c(tokens);
  while (c.next_setting()) {
    std::string keyword = c.next_keyword();
    if (auto a = keyword_aliases().find(keyword); a != keyword_aliases().end()) keyword = a->second;
    auto h = handlers().find(keyword);
    if (h == handlers().end()) h = dump_image_keywords().find(keyword);
    if (h == dump_image_keywords().end()) {
      // dump image's positional colour and diameter arguments (`v_p type`, `c_pe element`)
      // pasted after its file name: what osao writes for them helps more than a near keyword.
      const bool quantity = keyword.size() > 2 && keyword[1] == '_' &&
                            std::string("cfvid").find(keyword[0]) != std::string::npos;
      if (quantity || keyword == "type" || keyword == "element")
        c.fail("unknown keyword '" + keyword + "': dump image's colour and diameter arguments " +
                   "are keywords here: color_by " + (quantity ? keyword : "QUANTITY") +
                   " MAP MIN MAX (MAP viridis, plasma, coolwarm or grey; MIN MAX or auto) colours "
                   "by a "
                   "per-atom value, type colours are the default, and adiam sets the diameters",
               "");
      if (keyword == "deck")  // a deck's own `deck` lines and fix osao's are read before this
        c.fail(
            "keyword 'deck' reads a deck file where it comes first: on the fix line or a deck's "
            "own line, or (osao-render) before the other keywords: deck FILE",
            "");
      char* end = nullptr;
      std::strtod(keyword.c_str(), &end);
      if (!keyword.empty() && *end == '\0')  // `size 640 480 480`: no keyword is near 480
        c.fail("unknown keyword '" + keyword +
                   "': a number where a keyword is due (one value too many for the keyword "
                   "before it, or a keyword missing before it)",
               "");
      c.fail("unknown keyword '" + keyword + "'", nearest_word(keyword, setting_keywords()));
    }
    h->second(c, s);
  }
  // Checked once all keywords are in: `format` may come after `output`, `up` after `views`.
  const int factor = sample_factor(s);
  if (std::max(s.width, s.height) * factor > kMaxImageSize)
    throw SettingsError("size " + std::to_string(s.width) + " " + std::to_string(s.height) +
                        " with " + std::to_string(s.samples) + " samples is drawn at " +
                        std::to_string(s.width * factor) + " x " +
                        std::to_string(s.height * factor) + ", beyond " +
                        std::to_string(kMaxImageSize) + " pixels: lower size or samples");
  if (!s.views.empty() && s.view.explicit_camera)
    throw SettingsError(
        "keyword 'views' turns the camera of view/zoom/center and cannot be used with `camera`; "
        "remove one of them");
  std::vector<NamedView> views = frame_views(s);
  for (const NamedView& v : views)
    if (std::string why = camera_problem(v.view); !why.empty())
      throw SettingsError("the camera" + (v.name.empty() ? "" : " of view '" + v.name + "'") +
                          " cannot be made: " + why);
  for (size_t i = 0; i < views.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (views[i].name == views[j].name)
        throw SettingsError("keyword 'views': two views are named '" + views[i].name +
                            "'; give each its own name");
  if (!s.movie_view.empty() && std::none_of(views.begin(), views.end(), [&](const NamedView& v) {
        return v.name == s.movie_view;
      }))
    throw SettingsError("keyword 'movie': there is no view named '" + s.movie_view +
                        "' in `views`");
  if (!s.write_images && s.movie.empty())
    throw SettingsError(
        "`output none` writes no images: add `movie FILE fps N`, or give `output` "
        "a file pattern" +
        (s.output_where.empty() ? "" : " (at " + s.output_where + ")"));
  if (!s.labels.empty() || s.legend || s.scalebar > 0) {
    try {
      TextRenderer font(s.font.empty() ? default_font_file() : s.font);  // opened, then closed
    } catch (const std::runtime_error& e) {
      throw SettingsError(std::string("the labels' font: ") + e.what());
    }
  }
  if (s.legend && !s.appearance.color_by_scalar)
    throw SettingsError("`legend yes` shows the colour map of color_by; add color_by NAME MAP ...");
  std::string pattern = output_pattern(s);
  const std::string problem =
      pattern.empty() ? "" : image_format_problem(output_name(pattern, 0), s.width, s.height);
  const std::string at = s.output_where.empty() ? "" : " at " + s.output_where;
  if (problem == "no image format" && !s.format.empty()) {
    const std::string hint = nearest_word(
        s.format, {"png", "jpg", "jpeg", "tif", "tiff", "exr", "gif", "bmp", "webp", "tga", "ppm"});
    throw SettingsError("keyword 'format': no image format '" + s.format + "'" +
                        (s.format_where.empty() ? "" : " at " + s.format_where) +
                        "; write png, jpg, tif, exr or another extension OpenImageIO writes" +
                        (hint.empty() ? "" : "; did you mean '" + hint + "'?"));
  }
  if (problem == "no image format")
    throw SettingsError("keyword 'output': no image format for '" + pattern + "'" + at +
                        "; end it in .png, .jpg, .tif or .exr, or add `format png`");
  if (!problem.empty())
    throw SettingsError("keyword 'output': cannot write '" + pattern + "'" + at + ": " + problem);
}

void apply_settings(const std::vector<std::string>& words, Settings& s) {
  std::vector<Token> tokens;
  for (const auto& w : words) tokens.push_back({w, ""});
  apply_settings(tokens, s);
}

std::string output_pattern(const Settings& s) {
  if (s.format.empty() || s.output.empty()) return s.output;
  std::string p = s.output;
  auto slash = p.find_last_of('/');
  auto dot = p.find_last_of('.');
  // The extension is what follows the last dot of the file name, if that is not the '*' part.
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash) &&
      p.find('*', dot) == std::string::npos)
    p.erase(dot);
  return p + "." + s.format;
}

std::vector<NamedView> frame_views(const Settings& s) {
  if (s.views.empty()) return {{"", s.view}};
  constexpr double kDeg = 3.14159265358979323846 / 180;
  std::vector<NamedView> out;
  for (const ViewSpec& v : s.views) {
    NamedView named{v.name, s.view};
    if (v.orbit == 0) {
      named.view.theta = v.theta, named.view.phi = v.phi;
      out.push_back(named);
      continue;
    }
    // The `view` direction (as make_camera builds it) turned about `up` (Rodrigues' formula).
    const double t = s.view.theta * kDeg, p = s.view.phi * kDeg;
    const glm::dvec3 d(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t));
    const glm::dvec3 up = glm::normalize(glm::dvec3(s.view.up[0], s.view.up[1], s.view.up[2]));
    const std::string last = std::to_string(v.orbit - 1);
    for (int k = 0; k < v.orbit; ++k) {
      const double a = 2 * 3.14159265358979323846 * k / v.orbit;
      glm::dvec3 r = d * std::cos(a) + glm::cross(up, d) * std::sin(a) +
                     up * glm::dot(up, d) * (1 - std::cos(a));
      named.view.theta = std::acos(std::clamp(r.z, -1.0, 1.0)) / kDeg;
      named.view.phi = std::atan2(r.y, r.x) / kDeg;
      std::string index = std::to_string(k);
      index.insert(0, std::max<size_t>(2, last.size()) - index.size(), '0');
      named.name = "orbit" + index;
      out.push_back(named);
    }
  }
  return out;
}

StreamSettings stream_settings(const Settings& s) {
  StreamSettings out;
  out.width = s.width, out.height = s.height;
  out.write_images = s.write_images;
  for (const NamedView& v : frame_views(s)) out.views.push_back(v.name);
  out.movie = s.movie, out.movie_fps = s.movie_fps;
  out.pad = s.pad;
  out.depth_channel = s.depth_channel, out.ambient_channel = s.ambient_channel;
  out.compression = s.compression;
  return out;
}

}  // namespace osao
