// Ellipsoid impostors: silhouette and depth against the analytic ray hit (orthographic and
// perspective), intersections with spheres, culling, ambient occlusion; the pack of shapes
// and orientations; and the `shiny` highlight.
#include <gtest/gtest.h>

#include <glm/glm.hpp>

#include <cmath>
#include <vector>

#include "camera.h"
#include "config/settings.h"
#include "osao/osao.h"
#include "osao/osao_query.h"
#include "particles.h"
#include "test_util.h"

namespace osao {
namespace {

using test::is_background;
using test::kRoundingPixels;
using test::pixel;
using test::renderer;

// Body to world, as LAMMPS's MathExtra::quat_to_mat (columns: the body axes in the world).
glm::dmat3 rotation(const float q[4]) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return glm::dmat3(1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y),
                    2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x),
                    2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y));
}

Ellipsoid ellipsoid(glm::dvec3 c, glm::dvec3 shape, glm::dvec3 axis, double degrees,
                    uint32_t rgba) {
  axis = glm::normalize(axis);
  const double h = degrees * M_PI / 360;
  Ellipsoid e;
  e.sphere = Sphere{float(c.x), float(c.y), float(c.z),
                    float(std::cbrt(shape.x * shape.y * shape.z)), rgba};
  for (int k = 0; k < 3; ++k) e.shape[k] = float(shape[k]);
  e.quat[0] = float(std::cos(h));
  for (int k = 0; k < 3; ++k) e.quat[k + 1] = float(std::sin(h) * axis[k]);
  return e;
}

// The ray's first hit (distance along dir), and how far the ray is from grazing: the
// discriminant over its scale (near 0: on the rim, where float rounding may go either way).
struct Hit {
  double t, margin;
};
Hit hit(const Ellipsoid& e, glm::dvec3 o, glm::dvec3 dir) {
  glm::dmat3 rt = glm::transpose(rotation(e.quat));
  glm::dvec3 s(e.shape[0], e.shape[1], e.shape[2]);
  glm::dvec3 lo = rt * (o - glm::dvec3(e.sphere.x, e.sphere.y, e.sphere.z)) / s;
  glm::dvec3 ld = rt * dir / s;
  double a = glm::dot(ld, ld), b = glm::dot(lo, ld), c = glm::dot(lo, lo) - 1;
  double h = b * b - a * c;
  if (h < 0) return Hit{INFINITY, h / a};
  return Hit{(-b - std::sqrt(h)) / a, h / a};
}

Hit hit(const Sphere& s, glm::dvec3 o, glm::dvec3 dir) {
  glm::dvec3 oc = o - glm::dvec3(s.x, s.y, s.z);
  double b = glm::dot(oc, dir), h = b * b - (glm::dot(oc, oc) - double(s.radius) * s.radius);
  if (h < 0) return Hit{INFINITY, h};
  return Hit{-b - std::sqrt(h), h};
}

// World ray through the centre of pixel (x, row) (rows from the top), as the camera samples.
void pixel_ray(const Camera& cam, int x, int row, glm::dvec3& o, glm::dvec3& dir) {
  const double dx = (x - cam.width / 2) * cam.pixel_size;
  const double dy = ((cam.height - 1 - row) - cam.height / 2) * cam.pixel_size;
  glm::dvec3 p = cam.center + dx * cam.right + dy * cam.up;
  if (cam.projection == Projection::perspective) {
    o = cam.eye();
    dir = glm::normalize(p - o);
  } else {
    o = p;
    dir = -cam.back;
  }
}

Camera camera(Projection projection) {
  ViewSettings v;
  v.explicit_camera = true;
  v.position = {3, -4, 12};
  v.look_at = {0, 0, 0};
  v.up = {0, 0, 1};
  v.projection = projection;
  v.fov = 40;
  v.ortho_width = 12;
  return make_camera(v, Box{}, 240, 200);
}

FrameImage draw(const std::vector<Sphere>& spheres, const std::vector<Ellipsoid>& ellipsoids,
                const Camera& cam, RenderStyle style = test::marker_style()) {
  style.read_depth = true;
  style.ao = AoMode::off;
  Bounds b;
  for (const auto& s : spheres) b.add(s.x, s.y, s.z, s.radius);
  for (const auto& e : ellipsoids) b.add(e.sphere.x, e.sphere.y, e.sphere.z, e.bounding_radius());
  return renderer().render(spheres.data(), spheres.size(), b, cam, style, nullptr,
                           ellipsoids.data(), ellipsoids.size());
}

// Every pixel against the analytic first hit of the spheres and ellipsoids: covered exactly
// where a ray hits (pixels that graze a rim, within float rounding, are not judged), at the
// hit's depth, and in the colour (red or green channel) of what it hits first.
void expect_analytic(const std::vector<Sphere>& spheres, const std::vector<Ellipsoid>& ellipsoids,
                     const Camera& cam, int min_covered) {
  FrameImage im = draw(spheres, ellipsoids, cam);
  int covered = 0, wrong = 0;
  double worst = 0;
  for (int row = 0; row < cam.height; ++row)
    for (int x = 0; x < cam.width; ++x) {
      glm::dvec3 o, dir;
      pixel_ray(cam, x, row, o, dir);
      double best = INFINITY, second = INFINITY, margin = INFINITY;
      uint32_t color = 0;
      auto take = [&](Hit h, uint32_t rgba) {
        margin = std::min(margin, std::abs(h.margin));
        if (h.t < best) {
          second = best, best = h.t, color = rgba;
        } else {
          second = std::min(second, h.t);
        }
      };
      for (const auto& s : spheres) take(hit(s, o, dir), s.rgba);
      for (const auto& e : ellipsoids) take(hit(e, o, dir), e.sphere.rgba);
      if (margin < 1e-3) continue;  // grazing a rim
      const bool inside = std::isfinite(best);
      covered += inside;
      if (inside == is_background(im, x, row)) {
        if (++wrong < 10) ADD_FAILURE() << "pixel " << x << "," << row << " " << inside;
        continue;
      }
      if (!inside) continue;
      // Depth: along the view direction from the eye (perspective) or the centre plane.
      const glm::dvec3 p = o + best * dir;
      const double expected = cam.projection == Projection::perspective
                                  ? glm::dot(cam.eye() - p, cam.back)
                                  : glm::dot(cam.center - p, cam.back);
      worst = std::max(worst, std::abs(expected - im.depth[size_t(row) * cam.width + x]));
      const uint8_t* px = pixel(im, x, row);
      // Not on an intersection curve, and lit enough to tell red from green.
      if (second - best < 1e-3 || std::max(px[0], px[1]) < 10) continue;
      const bool red = (color & 0xff) > 0;
      EXPECT_EQ(red, px[0] > px[1]) << x << "," << row;
    }
  EXPECT_GT(covered, min_covered);
  EXPECT_EQ(wrong, 0);
  // A 32-bit float depth buffer over ~10 units resolves ~1e-6; the GPU's float ray ~1e-5.
  EXPECT_LT(worst, 2e-4);
}

const uint32_t kRed = pack_rgba(1, 0, 0), kGreen = pack_rgba(0, 1, 0);

TEST(Ellipsoid, OrthographicSilhouetteAndDepthAreAnalytic) {
  // Elongated and tilted out of every axis: its projection is a rotated ellipse.
  expect_analytic({}, {ellipsoid({0.3, -0.2, 0.1}, {4, 1.5, 0.7}, {1, 2, 3}, 50, kRed)},
                  camera(Projection::orthographic), 2500);
}

TEST(Ellipsoid, PerspectiveSilhouetteAndDepthAreAnalytic) {
  expect_analytic({}, {ellipsoid({0.3, -0.2, 0.1}, {4, 1.5, 0.7}, {1, 2, 3}, 50, kRed)},
                  camera(Projection::perspective), 2500);
}

TEST(Ellipsoid, IntersectsSpheresAndEllipsoidsAtTheirDepths) {
  // A sphere through an ellipsoid, and two crossed ellipsoids: each pixel shows the nearer.
  std::vector<Sphere> spheres = {{2.5f, 0, 0.3f, 1.4f, kGreen}};
  std::vector<Ellipsoid> ellipsoids = {ellipsoid({0, 0, 0}, {4, 1, 1}, {0, 0, 1}, 10, kRed),
                                       ellipsoid({-2, 1, 0}, {3, 0.8, 1.2}, {1, 0, 1}, 70, kGreen)};
  expect_analytic(spheres, ellipsoids, camera(Projection::orthographic), 4000);
  expect_analytic(spheres, ellipsoids, camera(Projection::perspective), 4000);
}

TEST(Ellipsoid, CullingLeavesThePictureUnchanged) {
  // A wall of spheres in front of and behind a layer of ellipsoids: the ellipsoids' bounding
  // spheres must not hide the spheres that show between them.
  std::vector<Sphere> spheres;
  std::vector<Ellipsoid> ellipsoids;
  for (int i = -5; i <= 5; ++i)
    for (int j = -5; j <= 5; ++j) {
      spheres.push_back({float(i), float(j), -2, 0.45f, kGreen});
      if ((i + j) % 3 == 0) spheres.push_back({float(i) + 0.5f, float(j), 2, 0.3f, kGreen});
      ellipsoids.push_back(
          ellipsoid({i + 0.3, j + 0.2, 0}, {0.9, 0.2, 0.3}, {i, j, 1}, 20.0 * (i + j), kRed));
    }
  // And a block of ellipsoids only, which hide each other by the spheres inside them.
  std::vector<Ellipsoid> block;
  for (int i = -4; i <= 4; ++i)
    for (int j = -4; j <= 4; ++j)
      for (int k = -4; k <= 0; ++k)
        block.push_back(ellipsoid({i, j, k}, {0.8, 0.55, 0.5}, {i, k, 2}, 15.0 * (i - j), kRed));
  const Camera cam = camera(Projection::orthographic);
  const bool was = renderer().culling();
  for (const auto* e : {&ellipsoids, &block}) {
    const std::vector<Sphere> s = e == &block ? std::vector<Sphere>() : spheres;
    renderer().set_culling(false);
    FrameImage all = draw(s, *e, cam);
    renderer().set_culling(true);
    FrameImage culled = draw(s, *e, cam);
    const size_t drawn = renderer().times().drawn;
    const size_t pixels = all.rgba.size() / 4;
    const auto c =
        test::compare_frames(all, culled, test::Tolerance{0, size_t(kRoundingPixels * pixels)},
                             e == &block ? "culling_block" : "culling_ellipsoids");
    EXPECT_TRUE(c.passed) << c.message;
    // The CPU's depths of the spheres against the GPU's: apart from rounding, only at rims,
    // where the square root of a rounded discriminant magnifies it.
    int depth_differs = 0;
    for (size_t p = 0; p < pixels; ++p)
      depth_differs += std::isinf(all.depth[p]) != std::isinf(culled.depth[p]) ||
                       std::abs(all.depth[p] - culled.depth[p]) > 1e-4f;
    EXPECT_LE(depth_differs, kRoundingPixels * pixels);
    EXPECT_LT(drawn, s.size() + e->size());                   // the culling did hide some
    if (e == &block) EXPECT_LT(drawn, block.size() * 3 / 4);  // the inside is hidden
  }
  renderer().set_culling(was);
}

TEST(Ellipsoid, IsAmbientOccludedAsASphereIs) {
  // Alone it reads no occlusion in the cone modes (its own splat is subtracted); among spheres
  // it is darker in every mode.
  std::vector<Sphere> crowd;
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j)
      for (int k = -3; k <= 0; ++k)
        if (i || j || k) crowd.push_back({i * 1.1f, j * 1.1f, k * 1.1f, 0.5f, kGreen});
  const Ellipsoid e = ellipsoid({0, 0, 0.3}, {1.2, 0.5, 0.4}, {1, 1, 0}, 30, kRed);
  for (AoMode mode :
       {AoMode::fragment, AoMode::vertex, AoMode::fragment_cones, AoMode::vertex_cones}) {
    double mean[2];
    for (int crowded = 0; crowded < 2; ++crowded) {
      std::vector<Sphere> spheres = crowded ? crowd : std::vector<Sphere>();
      std::vector<Sphere> splat = spheres;
      splat.push_back(e.sphere);
      VolumeGrid grid = make_volume_grid(Box{{-5, -5, -5}, {5, 5, 5}}, 0.5, {0, 0, 0},
                                         Splat::trilinear, uses_cones(mode) ? 4 : 1, 0.75);
      renderer().build_volume(splat.data(), splat.size(), grid);
      RenderStyle style = test::marker_style();
      style.ao = mode;
      style.read_ambient = true;
      style.read_depth = true;
      Bounds b;
      for (const auto& s : spheres) b.add(s.x, s.y, s.z, s.radius);
      b.add(e.sphere.x, e.sphere.y, e.sphere.z, e.bounding_radius());
      Camera cam = camera(Projection::orthographic);
      FrameImage im =
          renderer().render(spheres.data(), spheres.size(), b, cam, style, nullptr, &e, 1);
      // The ellipsoid's pixels: red ones.
      double sum = 0, low = 1;
      int n = 0;
      for (int row = 0; row < cam.height; ++row)
        for (int x = 0; x < cam.width; ++x) {
          const uint8_t* p = pixel(im, x, row);
          if (p[0] <= p[1] || is_background(im, x, row)) continue;
          const float a = im.ambient[size_t(row) * cam.width + x];
          sum += a, low = std::min<double>(low, a), ++n;
        }
      ASSERT_GT(n, 300) << int(mode);
      mean[crowded] = sum / n;
      // The cone modes subtract the particle's own splat (the paper's modes do not).
      if (!crowded && uses_cones(mode)) EXPECT_GT(low, 0.97) << "alone, mode " << int(mode);
    }
    EXPECT_LT(mean[1], mean[0] - 0.05) << "mode " << int(mode);
  }
  renderer().drop_volume();
}

TEST(Ellipsoid, PackSplitsEllipsoidsFromSpheres) {
  // Four particles: a sphere (shape 0 0 0), an ellipsoid, one with a zero quaternion, and one
  // of three equal semi-axes (the Gay-Berne decks' LJ spheres): a sphere of that radius.
  std::vector<double> xyz = {0, 0, 0, 1, 2, 3, 4, 4, 4, 6, 6, 6};
  std::vector<double> shape = {0, 0, 0, 2, 1, 0.5, 1, 1, 0.5, 0.7, 0.7, 0.7};
  std::vector<double> quat = {0, 0, 0, 0, 0, 0, 2, 0,
                              0, 0, 0, 0, 1, 0, 0, 0};  // (0, 0, 2, 0): 180 deg y
  ParticleView p;
  p.count = 4;
  p.x = &xyz[0], p.y = &xyz[1], p.z = &xyz[2];
  p.position_stride = 24;
  p.shape = shape.data(), p.shape_stride = 24;
  p.orientation = quat.data(), p.orientation_stride = 32;
  Appearance a;
  std::vector<Sphere> spheres;
  std::vector<Ellipsoid> ellipsoids;
  PackCounts counts;
  pack_spheres(p, a, spheres, nullptr, 1, nullptr, nullptr, &counts);
  Bounds b = pack_ellipsoids(p, a, ellipsoids, nullptr, 1, nullptr, &counts);
  ASSERT_EQ(spheres.size(), 2u);
  EXPECT_EQ(spheres[0].radius, 0.5f);  // by type
  EXPECT_EQ(spheres[1].radius, 0.7f);  // its semi-axis
  ASSERT_EQ(ellipsoids.size(), 1u);
  const Ellipsoid& e = ellipsoids[0];
  EXPECT_EQ(e.sphere.x, 1);
  EXPECT_EQ(e.shape[0], 2);
  EXPECT_FLOAT_EQ(e.sphere.radius, 1);  // cbrt(2 x 1 x 0.5)
  EXPECT_EQ(e.quat[0], 0);
  EXPECT_EQ(e.quat[2], 1);          // normalized
  EXPECT_EQ(counts.nonfinite, 1u);  // the zero quaternion
  EXPECT_EQ(counts.drawn, 3u);      // the spheres and the ellipsoid, each counted once
  EXPECT_DOUBLE_EQ(b.lo[0], -1);    // x 1 minus the largest semi-axis
  // The volume holds the spheres' and the ellipsoid's volumes, 4/3 pi (r^3 ... + a b c).
  DensityVolume v;
  v.grid = make_volume_grid(Box{{-5, -5, -5}, {10, 10, 10}}, 0.5, {0, 0, 0}, Splat::voxel, 1, 1.5);
  pack_spheres(p, a, spheres, &v, 1);
  pack_ellipsoids(p, a, ellipsoids, &v, 1);
  double mass = 0;
  for (float d : v.density) mass += d;
  EXPECT_NEAR(mass * v.grid.voxel_volume(), 4.0 / 3 * M_PI * (0.125 + 0.343 + 1), 1e-3);
}

TEST(Ellipsoid, ThroughTheCApi) {
  // Two ellipsoids and a sphere, in place: shapes and quaternions of a struct array.
  struct Atom {
    double x[3], shape[3], quat[4];
    int32_t type;
  };
  std::vector<Atom> atoms = {{{0, 0, 0}, {2, 0.5, 0.5}, {1, 0, 0, 0}, 1},
                             {{0, 2, 0}, {0, 0, 0}, {0, 0, 0, 0}, 2},
                             {{2, 2, 0}, {1.5, 0.4, 0.8}, {0.9239, 0, 0, 0.3827}, 1}};
  osao_particles p{};
  p.count = atoms.size();
  p.real = OSAO_FLOAT64;
  p.x = &atoms[0].x[0], p.y = &atoms[0].x[1], p.z = &atoms[0].x[2];
  p.position_stride = sizeof(Atom);
  p.type = &atoms[0].type, p.type_stride = sizeof(Atom);
  p.shape = atoms[0].shape, p.shape_stride = sizeof(Atom);
  p.orientation = atoms[0].quat, p.orientation_stride = sizeof(Atom);
  const auto dir = test::fresh_dir("ellipsoid_api");
  const std::string deck = "size 160 120 log none every 1\noutput " + (dir / "e.*.png").string();
  osao_context* c = nullptr;
  ASSERT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK)
      << osao_last_error(nullptr);
  EXPECT_EQ(osao_execute(c, 0, 0, &p, nullptr), OSAO_OK) << osao_last_error(c);
  EXPECT_EQ(osao_flush(c), OSAO_OK) << osao_last_error(c);  // the frame is written behind
  osao_frame_report report{};
  ASSERT_EQ(osao_last_report(c, &report), OSAO_OK);
  EXPECT_EQ(report.dropped, 0);
  EXPECT_EQ(report.particles, 3u);  // ellipsoids are particles too
  EXPECT_FALSE(test::pixels(dir / "e.000000000.png").empty());
  // Strides too short for their values, and an orientation without a shape, are refused.
  osao_particles bad = p;
  bad.shape_stride = 16;
  EXPECT_EQ(osao_execute(c, 1, 0, &bad, nullptr), OSAO_OK);  // `on_error warn`: reported
  EXPECT_NE(std::string(osao_last_error(c)).find("shape_stride must hold 3 semi-axes"),
            std::string::npos)
      << osao_last_error(c);
  bad = p;
  bad.shape = nullptr;
  EXPECT_EQ(osao_execute(c, 2, 0, &bad, nullptr), OSAO_OK);
  EXPECT_NE(std::string(osao_last_error(c)).find("orientation is given without shape"),
            std::string::npos)
      << osao_last_error(c);
  osao_finalize(c);
}

TEST(Shiny, IsAKeywordFromZeroToOne) {
  Settings s;
  apply_settings(std::vector<std::string>{"shiny", "0.25"}, s);
  EXPECT_FLOAT_EQ(s.style.shiny, 0.25f);
  try {
    apply_settings(std::vector<std::string>{"shiny", "2"}, s);
    ADD_FAILURE() << "shiny 2 accepted";
  } catch (const SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("outside [0, 1]"), std::string::npos) << e.what();
  }
}

TEST(Shiny, ScalesTheHighlightAsDumpImage) {
  ViewSettings v;
  v.explicit_camera = true;
  v.position = {0, 0, 10};
  v.look_at = {0, 0, 0};
  v.up = {0, 1, 0};
  v.ortho_width = 6;
  const Camera cam = make_camera(v, Box{}, 120, 120);
  const std::vector<Sphere> s = {{0, 0, 0, 2.5f, pack_rgba(0.2f, 0.2f, 0.6f)}};
  RenderStyle style = test::marker_style();
  style.background = {0, 0, 0};
  style.ao = AoMode::off;
  Bounds b;
  b.add(0, 0, 0, 2.5);
  auto draw_shiny = [&](float shiny) {
    style.shiny = shiny;
    return renderer().render(s.data(), s.size(), b, cam, style).rgba;
  };
  const std::vector<uint8_t> one = draw_shiny(1), half = draw_shiny(0.5f), none = draw_shiny(0);
  // The red channel is the highlight where the key light's half vector meets the surface.
  auto brightest_red = [](const std::vector<uint8_t>& im) {
    int m = 0;
    for (size_t i = 0; i < im.size(); i += 4) m = std::max(m, int(im[i]));
    return m;
  };
  EXPECT_GT(brightest_red(one), 200);
  EXPECT_LT(brightest_red(none), 0.2 * 255 * 2.7);  // diffuse only: base x (0.9+0.45+0.9)
  EXPECT_LT(brightest_red(half), brightest_red(one));
  EXPECT_GT(brightest_red(half), brightest_red(none));
  // Without a highlight no pixel is brighter.
  for (size_t i = 0; i < one.size(); ++i) EXPECT_LE(none[i], one[i]) << i;
  // At 0.5 the highlight is weaker but wider (exponent 8 against 16): more pixels carry one.
  auto highlighted = [&](const std::vector<uint8_t>& im) {
    int n = 0;
    for (size_t i = 0; i < im.size(); i += 4) n += im[i] > none[i] + 10;
    return n;
  };
  EXPECT_GT(highlighted(half), highlighted(one));
  EXPECT_GT(highlighted(one), 50);
  // (Shiny 1 is the default, and the default picture is the one before `shiny` existed:
  // tests/golden, Golden.*.)
  EXPECT_EQ(RenderStyle().shiny, 1);
}

}  // namespace
}  // namespace osao
