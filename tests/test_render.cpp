// Properties of rendered pictures: coverage, depth order, analytic depth, colours, framing,
// and that occlusion culling leaves the picture as it was.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "camera.h"
#include "frame/pipeline.h"
#include "particles.h"
#include "scenes.h"
#include "stream/image_stream.h"
#include "test_util.h"

namespace osao {
namespace {

using test::is_background;
using test::kRoundingPixels;
using test::pixel;
using test::renderer;

// Looking down -z at the origin, orthographic, `width` world units across.
Camera top_camera(int w, int h, double width) {
  ViewSettings v;
  v.explicit_camera = true;
  v.position = {0, 0, 10};
  v.look_at = {0, 0, 0};
  v.up = {0, 1, 0};
  v.ortho_width = width;
  return make_camera(v, Box{}, w, h);
}

Bounds bounds_of(const std::vector<Sphere>& s) {
  Bounds b;
  for (const auto& p : s) b.add(p.x, p.y, p.z, p.radius);
  return b;
}

FrameImage draw(const std::vector<Sphere>& s, const Camera& cam,
                RenderStyle style = test::marker_style()) {
  style.read_depth = true;
  return renderer().render(s.data(), s.size(), bounds_of(s), cam, style);
}

// View-space offset of pixel (x, row) from the image centre, in pixels, as dump image samples.
double dx_of(const Camera& c, int x) {
  return x - c.width / 2;
}
double dy_of(const Camera& c, int row) {
  return (c.height - 1 - row) - c.height / 2;
}

TEST(Render, SingleSphereCoversExactlyItsDisc) {
  Camera cam = top_camera(200, 150, 20.0);  // 10 pixels per unit
  const double r = 2.03;                    // 20.3 pixels: no pixel centre lies on the rim
  FrameImage im = draw({{0, 0, 0, float(r), pack_rgba(1, 1, 1)}}, cam);
  int wrong = 0, covered = 0;
  for (int row = 0; row < cam.height; ++row)
    for (int x = 0; x < cam.width; ++x) {
      double d2 = std::pow(dx_of(cam, x), 2) + std::pow(dy_of(cam, row), 2);
      bool inside = d2 <= std::pow(r / cam.pixel_size, 2);
      covered += inside;
      if (inside == is_background(im, x, row)) {
        ++wrong;
        ADD_FAILURE() << "pixel " << x << "," << row << (inside ? " not covered" : " covered")
                      << ", squared distance " << d2;
      }
    }
  EXPECT_GT(covered, 1250);  // pi * 20.3^2 = 1294
  EXPECT_EQ(wrong, 0);
}

TEST(Render, NearerSphereWinsWhateverTheOrder) {
  Camera cam = top_camera(100, 100, 10.0);
  Sphere red{0, 0, 0, 1.5f, pack_rgba(1, 0, 0)}, blue{0.5f, 0, 1.0f, 1.5f, pack_rgba(0, 0, 1)};
  for (auto order : {std::vector<Sphere>{red, blue}, std::vector<Sphere>{blue, red}}) {
    FrameImage im = draw(order, cam);
    // (The key light's white highlight adds to every channel: compare channels, not levels.)
    const uint8_t* p = pixel(im, 50, 49);  // the image centre: both spheres cover it
    EXPECT_GT(p[2], p[0] + 100);
    const uint8_t* q = pixel(im, 50 - 14, 49);  // x = -1.4: only the red sphere reaches
    EXPECT_GT(q[0], q[2] + 100);
  }
}

TEST(Render, DepthIsTheAnalyticDepthOfIntersectingSpheres) {
  Camera cam = top_camera(160, 120, 16.0);
  // Radii off the 0.1-unit pixel grid, so no pixel centre lies exactly on a rim.
  std::vector<Sphere> s = {{-1, 0, 0, 2.03f, pack_rgba(1, 0, 0)},
                           {1, 0, 0.5f, 2.03f, pack_rgba(0, 1, 0)}};
  FrameImage im = draw(s, cam);
  int checked = 0;
  double worst = 0;
  for (int row = 0; row < cam.height; ++row)
    for (int x = 0; x < cam.width; ++x) {
      double px = dx_of(cam, x) * cam.pixel_size, py = dy_of(cam, row) * cam.pixel_size;
      double best = INFINITY;
      for (const auto& p : s) {
        double q = (px - p.x) * (px - p.x) + (py - p.y) * (py - p.y);
        if (q <= p.radius * p.radius)
          best = std::min(best, -(p.z + std::sqrt(p.radius * p.radius - q)));
      }
      float d = im.depth[size_t(row) * cam.width + x];
      if (std::isinf(best)) {
        EXPECT_TRUE(std::isinf(d)) << x << "," << row;
        continue;
      }
      worst = std::max(worst, double(std::abs(best - d)));
      ++checked;
    }
  EXPECT_GT(checked, 2000);  // the union of two discs of 20.3 pixels, 20 pixels apart
  // A 32-bit float depth buffer over a depth range of ~5 units resolves ~1e-6 units.
  EXPECT_LT(worst, 1e-4);
  // Both spheres are visible, cut along their intersection.
  EXPECT_GT(pixel(im, 80 - 25, 60)[0], 100);
  EXPECT_GT(pixel(im, 80 + 25, 60)[1], 100);
}

TEST(Render, PerspectiveDepthAndShrinkingWithDistance) {
  ViewSettings v;
  v.explicit_camera = true;
  v.position = {0, 0, 20};
  v.look_at = {0, 0, 0};
  v.up = {0, 1, 0};
  v.fov = 30;
  Camera cam = make_camera(v, Box{}, 200, 200);
  std::vector<Sphere> near = {{0, 0, 0, 1, pack_rgba(1, 1, 1)}};
  std::vector<Sphere> far = {{0, 0, -10, 1, pack_rgba(1, 1, 1)}};
  FrameImage a = draw(near, cam), b = draw(far, cam);
  auto count = [](const FrameImage& im) {
    int n = 0;
    for (int row = 0; row < im.height; ++row)
      for (int x = 0; x < im.width; ++x) n += !is_background(im, x, row);
    return n;
  };
  EXPECT_GT(count(a), 1.8 * count(b));  // (30/20)^2 = 2.25 times the area
  // Along the axis the hit is at distance 20 - 1 from the eye.
  EXPECT_NEAR(a.depth[100 * 200 + 100], 19.0, 2e-3);
}

TEST(Render, TypeColoursComeOutAsSet) {
  std::vector<double> x = {-3, 0, 3, 0, 0, 0, 0, 0, 0};
  std::vector<int32_t> type = {1, 2, 3};
  ParticleView view;
  view.count = 3;
  // x holds x0 x1 x2 then y then z: three separate arrays with stride 8.
  view.x = &x[0], view.y = &x[3], view.z = &x[6];
  view.position_stride = sizeof(double);
  view.type = type.data();
  Appearance look;
  look.type_color = {{-1, -1, -1}, {1, 0, 0}, {1, 1, 1}, {0, 0.5f, 1}};
  look.default_radius = 1.0f;
  std::vector<Sphere> s;
  pack_spheres(view, look, s);
  Camera cam = top_camera(100, 100, 10.0);
  FrameImage im = draw(s, cam);
  // Facing the camera (n = 0 0 1), dump image's lights give diffuse 0.9 cos30 cos45 + 0.45
  // cos30 and a key highlight 0.9 * (n . h)^16.
  double key_z = std::cos(M_PI / 6) * std::cos(M_PI / 4), fill_z = std::cos(M_PI / 6);
  double hx = -std::cos(M_PI / 6) * std::sin(M_PI / 4), hy = 0.5, hz = key_z + 1;
  double h = hz / std::sqrt(hx * hx + hy * hy + hz * hz);
  double diffuse = 0.9 * key_z + 0.45 * fill_z, spec = 0.9 * std::pow(h, 16);
  const int xs[3] = {20, 50, 80};
  for (int i = 0; i < 3; ++i) {
    const Rgb& c = look.type_color[i + 1];
    const uint8_t* p = pixel(im, xs[i], 49);  // row 49 looks at y = 0
    // GL rounds to the nearest of 256 levels.
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(p[k], 255 * std::min(1.0, c[k] * diffuse + spec), 1.0) << "type " << i + 1;
  }
}

TEST(Render, AutoFramingKeepsEveryParticleInside) {
  std::mt19937 rng(7);
  Box box;
  box.hi = {30, 10, 20};
  std::vector<Sphere> s;
  std::uniform_real_distribution<float> u(0, 1);
  for (int i = 0; i < 3000; ++i)
    s.push_back({30 * u(rng), 10 * u(rng), 20 * u(rng), 0.5f, pack_rgba(1, 1, 1)});
  for (auto [w, h] : {std::pair{512, 512}, std::pair{1280, 720}, std::pair{640, 600}})
    for (auto [theta, phi] : {std::pair{60.0, 30.0}, std::pair{0.0, 0.0}, std::pair{90.0, 0.0},
                              std::pair{90.0, 90.0}, std::pair{135.0, -120.0}}) {
      ViewSettings v;
      v.theta = theta, v.phi = phi;
      Camera cam = make_camera(v, box, w, h);
      FrameImage im = draw(s, cam);
      int on_edge = 0;
      for (int x = 0; x < w; ++x)
        on_edge += !is_background(im, x, 0) + !is_background(im, x, h - 1);
      for (int row = 0; row < h; ++row)
        on_edge += !is_background(im, 0, row) + !is_background(im, w - 1, row);
      EXPECT_EQ(on_edge, 0) << w << "x" << h << " view " << theta << " " << phi;
      for (const auto& p : s) {
        glm::dvec3 q = cam.to_view({p.x, p.y, p.z});
        double px = q.x / cam.pixel_size + w / 2, py = q.y / cam.pixel_size + h / 2;
        ASSERT_TRUE(px > 0 && px < w - 1 && py > 0 && py < h - 1);
      }
    }
}

TEST(Render, OcclusionCullingLeavesThePictureUnchanged) {
  int k = 0;
  for (const auto& scene : {scenes::fcc_block(40000), scenes::random_gas(40000)}) {
    ParticleView view = scene.view();
    std::vector<Sphere> s;
    Bounds b = pack_spheres(view, Appearance{}, s);
    ViewSettings v;
    v.zoom = 1.7;
    Camera cam = make_camera(v, scene.box, 640, 360);
    RenderStyle style;
    SphereRenderer& r = renderer();
    bool was = r.culling(), cpu_shading = r.cpu_shading();
    r.set_cpu_shading(false);  // the same shader both ways (CpuShadingMatchesTheShader has it)
    r.set_culling(false);
    FrameImage all = r.render(s.data(), s.size(), b, cam, style);
    r.set_culling(true);
    FrameImage culled = r.render(s.data(), s.size(), b, cam, style);
    size_t drawn = r.times().drawn;
    r.set_culling(was);
    r.set_cpu_shading(cpu_shading);
    EXPECT_LT(drawn, s.size() / 2);
    const test::Tolerance rounding{0, size_t(kRoundingPixels * all.rgba.size() / 4)};
    const auto c = test::compare_frames(all, culled, rounding,
                                        std::string(k++ == 0 ? "culling_fcc" : "culling_gas"));
    EXPECT_TRUE(c.passed) << c.message << "\ndrew " << drawn << " of " << s.size();
  }
}

// The cells' hard cases (test_occlusion.cpp has them without GL): random order, radii from a
// tenth of a pixel to larger than a cell, depth outliers beyond the sampled range.
TEST(Render, CellCullingLeavesMixedScenesUnchanged) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<Sphere> s;
  for (int i = 0; i < 30000; ++i) {
    float r = u(rng) < 0.003f ? 1.0f + 2 * u(rng) : 0.03f + 0.3f * u(rng);
    s.push_back(
        {-5 + 50 * u(rng), -5 + 30 * u(rng), 20 * u(rng), r, pack_rgba(u(rng), u(rng), u(rng))});
  }
  for (int i = 0; i < 10; ++i)
    s.push_back(
        {40 * u(rng), 20 * u(rng), u(rng) < 0.5f ? 200.0f : -200.0f, 1, pack_rgba(1, 1, 1)});
  std::shuffle(s.begin(), s.end(), rng);
  Box box;
  box.hi = {40, 20, 20};
  SphereRenderer& r = renderer();
  const bool was = r.culling(), cpu_shading = r.cpu_shading();
  r.set_cpu_shading(false);  // the same shader both ways
  for (auto [theta, phi] : {std::pair{60.0, 30.0}, std::pair{100.0, -60.0}}) {
    ViewSettings v;
    v.theta = theta, v.phi = phi, v.zoom = 1.3;
    Camera cam = make_camera(v, box, 480, 270);
    r.set_culling(false);
    FrameImage all = r.render(s.data(), s.size(), bounds_of(s), cam, RenderStyle{});
    r.set_culling(true);
    FrameImage culled = r.render(s.data(), s.size(), bounds_of(s), cam, RenderStyle{});
    const size_t drawn = r.times().drawn;
    EXPECT_LT(drawn, s.size() / 2);
    const test::Tolerance rounding{0, size_t(kRoundingPixels * all.rgba.size() / 4)};
    const auto c =
        test::compare_frames(all, culled, rounding, "culling_mixed_" + std::to_string(int(theta)));
    EXPECT_TRUE(c.passed) << c.message << "\nview " << theta << " " << phi << ": drew " << drawn;
  }
  r.set_culling(was);
  r.set_cpu_shading(cpu_shading);
}

// The shading pass on the CPU (software rasterizers' default where the culler found the
// pixels' spheres) draws the shader's picture but for float rounding: every shade mode, with
// and without ambient occlusion, the near sample, highlights and ambient light, a periodic
// volume, the depth and the ambient factor read back.
TEST(Render, CpuShadingMatchesTheShader) {
  struct Case {
    const char* name;
    scenes::Scene scene;
    void (*change)(Settings&);
  };
  Case cases[] = {{"fcc, defaults", scenes::fcc_block(20000), [](Settings&) {}},
                  {"random gas, shade color", scenes::random_gas(20000),
                   [](Settings& s) { s.style.shade = ShadeMode::color; }},
                  {"random gas, shade ao, no near sample", scenes::random_gas(20000),
                   [](Settings& s) { s.style.shade = ShadeMode::ao, s.style.cone_near = 0; }},
                  {"fcc, ao_periodic, shiny 0.3, background", scenes::fcc_block(20000),
                   [](Settings& s) {
                     s.ao_periodic = true, s.style.shiny = 0.3f;
                     s.style.background = {0.2f, 0.3f, 0.9f};
                   }},
                  {"fcc, ao off, shiny 0", scenes::fcc_block(20000),
                   [](Settings& s) { s.style.ao = AoMode::off, s.style.shiny = 0; }},
                  {"random gas, small spheres", scenes::random_gas(60000),
                   [](Settings& s) { s.view.zoom = 0.5; }},
                  // Odd sizes (the centre pixel is floor(W/2)), spheres cut by every edge.
                  {"fcc, 321 x 239, zoomed in past the edges", scenes::fcc_block(20000),
                   [](Settings& s) { s.width = 321, s.height = 239, s.view.zoom = 3; }}};
  for (Case& c : cases) {
    SCOPED_TRACE(c.name);
    Settings s;
    s.width = 320, s.height = 240;
    s.depth_channel = s.ambient_channel = true;
    s.style.read_depth = s.style.read_ambient = true;
    c.change(s);
    FramePipeline p(s);
    const ParticleView view = c.scene.view();
    // What the CPU's shading needs (a GPU's defaults are off): the culler and the CPU cones.
    p.renderer().set_culling(true);
    p.renderer().set_cpu_cones(true);
    p.renderer().set_cpu_shading(false);
    const FrameImage gpu = p.render(view, &c.scene.box);
    p.draw_later(s.view);                        // the same frame again, left where it was drawn
    ASSERT_FALSE(p.renderer().pending_ready());  // on the GPU
    p.renderer().drop_pending();
    p.renderer().set_cpu_shading(true);
    const FrameImage cpu = p.render(view, &c.scene.box);
    p.draw_later(s.view);
    ASSERT_TRUE(p.renderer().pending_ready());  // the CPU shaded it: nothing on a GPU
    p.renderer().drop_pending();
    ASSERT_EQ(gpu.rgba.size(), cpu.rgba.size());
    ASSERT_EQ(cpu.depth.size(), gpu.rgba.size() / 4);
    ASSERT_EQ(gpu.depth.size(), cpu.depth.size());
    ASSERT_EQ(gpu.ambient.size(), cpu.ambient.size());
    ASSERT_EQ(gpu.ambient.size(), gpu.depth.size());
    int worst = 0;
    size_t sum = 0, covered = 0;  // over the pixels of spheres
    double worst_depth = 0, worst_ambient = 0;
    for (size_t i = 0; i < gpu.depth.size(); ++i) {
      ASSERT_EQ(std::isfinite(gpu.depth[i]), std::isfinite(cpu.depth[i])) << "pixel " << i;
      ASSERT_EQ(std::isnan(gpu.ambient[i]), std::isnan(cpu.ambient[i])) << "pixel " << i;
      const bool sphere = std::isfinite(gpu.depth[i]);
      for (int k = 0; k < 4; ++k) {
        const int d = std::abs(int(gpu.rgba[4 * i + k]) - int(cpu.rgba[4 * i + k]));
        // The background: the driver's conversion of a colour halfway between two steps (0.3
        // of 255) may round either way.
        worst = std::max(worst, d + 1 - sphere), sum += sphere * d;
      }
      if (!sphere) continue;
      ++covered;
      worst_depth = std::max(worst_depth, double(std::abs(gpu.depth[i] - cpu.depth[i])));
      worst_ambient = std::max(worst_ambient, double(std::abs(gpu.ambient[i] - cpu.ambient[i])));
    }
    ASSERT_GT(covered, gpu.depth.size() / 20);
    // A step of 8 bits from rounding (measured: under 0.1 % of the values of the spheres' pixels
    // differ), two where a rounding meets the highlight's steep rise; a wrong normal, light or
    // factor moves many by far more.
    EXPECT_LE(worst, 2);
    EXPECT_LT(double(sum) / (4 * covered), 0.01);
    EXPECT_LT(worst_depth, 1e-3);
    // Under a step of 8 bits: at a large sphere's rim the normal's z is a root of a difference
    // of squares, which the shader forms from view-space distances (more rounding), and the
    // near sample moves with the normal (measured: 2.2e-3 zoomed in, under 1e-3 in the other
    // cases).
    EXPECT_LT(worst_ambient, 1 / 255.0);
  }
}

TEST(Render, BoxOutlineIsDrawnWhenAsked) {
  Box box;
  box.hi = {10, 10, 10};
  std::vector<Sphere> s = {{5, 5, 5, 1, pack_rgba(1, 0, 0)}};
  Camera cam = make_camera(ViewSettings{}, box, 300, 300);
  RenderStyle style = test::marker_style();
  style.box_outline = true;
  FrameImage with = renderer().render(s.data(), 1, bounds_of(s), cam, style, &box);
  style.box_outline = false;
  FrameImage without = renderer().render(s.data(), 1, bounds_of(s), cam, style, &box);
  auto yellow = [](const FrameImage& im) {
    int n = 0;
    for (size_t i = 0; i < im.rgba.size(); i += 4)
      n += im.rgba[i] > 80 && im.rgba[i + 1] > 80 && im.rgba[i + 2] < 40;
    return n;
  };
  EXPECT_GT(yellow(with), 300);
  EXPECT_EQ(yellow(without), 0);
}

TEST(Render, EmptyFrameIsBackground) {
  Camera cam = top_camera(64, 48, 10.0);
  RenderStyle style;
  style.background = {0.2f, 0.4f, 0.6f};
  FrameImage im = renderer().render(nullptr, 0, Bounds{}, cam, style);
  for (int row = 0; row < 48; ++row)
    for (int x = 0; x < 64; ++x) ASSERT_TRUE(is_background(im, x, row, style));
}

}  // namespace
}  // namespace osao
