// The camera keywords (config/keywords.h): image size, view direction, zoom and framing, the up
// vector, centre, projection, an explicit camera, and the named views of each frame.
#include <cmath>
#include "keywords.h"

#include <array>
#include <cctype>
#include <string>

namespace osao {

namespace {

// `size`
void read_size(Cursor& c, Settings& s) {
  s.width = c.integer("the width in pixels", 1, kMaxImageSize);
  s.height = c.integer("the height in pixels", 1, kMaxImageSize);
}

// `samples N`: N samples per pixel, a square (1, 4, 9 or 16).
void read_samples(Cursor& c, Settings& s) {
  const long long n = c.integer("the samples per pixel (1, 4, 9 or 16)", 1, 16);
  const int f = int(std::lround(std::sqrt(double(n))));
  if (f * f != n)
    c.fail("keyword 'samples': " + std::to_string(n) +
           " is not a square; the samples lie on a grid in each pixel: 1, 4, 9 or 16");
  s.samples = int(n);
}

// `view`
void read_view(Cursor& c, Settings& s) {
  s.view.theta = c.number("theta (degrees)", -360, 360);
  s.view.phi = c.number("phi (degrees)", -360, 360);
  s.view.explicit_camera = false;
}

// `zoom`
void read_zoom(Cursor& c, Settings& s) {
  // `zoom Z` as dump image, or `zoom fit|auto|box [follow]`.
  s.view.framing = Framing::zoom, s.view.follow = false;
  const std::string w = c.has_value() ? c.peek() : "";
  if (w != "fit" && w != "auto" && w != "box") {
    const std::string hint = nearest_word(w, {"fit", "auto", "box"});
    if (!hint.empty() && !std::isdigit(static_cast<unsigned char>(w[0])))
      c.word("a factor"),
          c.fail("keyword 'zoom' takes a factor, fit, auto or box, got '" + w + "'", hint);
    s.view.zoom = c.number("the zoom factor", 1e-3, 1e3);
    return;
  }
  c.word("fit, auto or box");
  s.view.framing = w == "box" ? Framing::box : Framing::fit;
  if (c.has_value() && c.peek() == "follow") s.view.follow = true, c.word("follow");
}

// `up`
void read_up(Cursor& c, Settings& s) {
  for (auto& v : s.view.up) v = c.number("an up-vector component", -1e6, 1e6);
  if (s.view.up[0] == 0 && s.view.up[1] == 0 && s.view.up[2] == 0)
    c.fail("keyword 'up': the up vector must not be zero");
  // Also against a `camera` given before it, whose up this replaces.
  if (std::string why = camera_problem(s.view); !why.empty())
    c.fail("keyword 'up': " + why, "", true);
}

// `center`
void read_center(Cursor& c, Settings& s) {
  std::string flag = c.word("s or d, then three box fractions");
  if (flag != "s" && flag != "d")
    c.fail("keyword 'center' takes s or d, then cx cy cz, got '" + flag + "'");
  for (auto& v : s.view.center) v = c.number("a box fraction", -10, 10);
  s.view.center_follows = flag == "d";  // dump image: the centre follows the box
}

// `projection`
void read_projection(Cursor& c, Settings& s) {
  std::string p = c.word("ortho or persp");
  if (p == "ortho") {
    s.view.projection = Projection::orthographic;
  } else if (p == "persp") {
    s.view.projection = Projection::perspective;
    if (c.has_value() && std::isdigit(static_cast<unsigned char>(c.peek()[0])))
      s.view.fov = c.number("the field of view (degrees)", 1, 170);
  } else {
    c.fail("keyword 'projection' takes ortho or persp, got '" + p + "'");
  }
}

// `camera`
void read_camera(Cursor& c, Settings& s) {
  // camera X Y Z look_at X Y Z up X Y Z (fov DEG | ortho WIDTH)
  auto triple = [&](std::array<double, 3>& v, const char* what) {
    for (auto& x : v) x = c.number(what, -1e12, 1e12);
  };
  triple(s.view.position, "a camera position coordinate");
  auto expect = [&](const char* word) {
    std::string w = c.word(word);
    if (w != word)
      c.fail(std::string("keyword 'camera': expected '") + word + "', got '" + w +
             "' (camera X Y Z look_at X Y Z up X Y Z fov DEG|ortho W)");
  };
  expect("look_at");
  triple(s.view.look_at, "a look-at coordinate");
  expect("up");
  triple(s.view.up, "an up-vector component");
  std::string kind = c.word("fov DEG or ortho WIDTH");
  if (kind == "fov") {
    s.view.fov = c.number("the field of view (degrees)", 1, 170);
    s.view.ortho_width = 0;
  } else if (kind == "ortho") {
    s.view.ortho_width = c.number("the image width in world units", 1e-12, 1e12);
  } else {
    c.fail("keyword 'camera': expected fov or ortho, got '" + kind + "'");
  }
  s.view.explicit_camera = true;
  if (std::string why = camera_problem(s.view); !why.empty())
    c.fail("keyword 'camera': " + why, "", true);
}

// `views`
void read_views(Cursor& c, Settings& s) {
  // The list ends at the line end or at the next keyword, so that it also reads on a
  // LAMMPS fix line: views front 90 0 top 0 0 size 512 512.
  s.views.clear();
  while (c.has_value() && !is_setting_keyword(c.peek())) {
    ViewSpec v;
    std::string w = c.word("a view name or orbit");
    if (w == "orbit") {
      v.orbit = int(c.integer("the number of views in the orbit", 2, 360));
    } else {
      if (!valid_view_name(w) || is_setting_keyword(w))
        c.fail("keyword 'views': '" + w +
               "' is not a view name (a letter, then letters, digits, '_' or '-', at most "
               "32, not a keyword): write views NAME THETA PHI ... or views orbit K");
      v.name = w;
      v.theta = c.number("theta (degrees)", -360, 360);
      v.phi = c.number("phi (degrees)", -360, 360);
    }
    s.views.push_back(v);
  }
  if (s.views.empty())
    c.fail(
        "keyword 'views' needs NAME THETA PHI or orbit K after it (views front 90 0 "
        "top 0 0, or views orbit 12)");
}

}  // namespace

const KeywordTable& view_keywords() {
  static const KeywordTable h = {
      {"size", read_size},     {"view", read_view},     {"zoom", read_zoom},
      {"up", read_up},         {"center", read_center}, {"projection", read_projection},
      {"camera", read_camera}, {"views", read_views},   {"samples", read_samples},
  };
  return h;
}

}  // namespace osao
