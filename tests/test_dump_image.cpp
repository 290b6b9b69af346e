// For the same atoms, view, zoom, centre, up and size, the spheres land on the same pixels as in
// a picture from LAMMPS `dump image` (Debian's lmp, run here): the silhouettes are compared.
#include <gtest/gtest.h>
#include <array>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>

#include "camera.h"
#include "frame/pipeline.h"
#include "particles.h"
#include "stream/image_stream.h"
#include "test_util.h"
#include "tools/particle_file.h"

namespace osao {
namespace {

struct Case {
  const char* name;
  int width, height;
  const char* view;  // dump image keywords after `size`
  ViewSettings settings;
};

std::vector<uint8_t> read_rgb(const std::string& path, int& w, int& h) {
  test::Picture p = test::read_rgb(path);
  w = p.width, h = p.height;
  return p.data;
}

// Pure blue, the background of these pictures, cannot be a lit red or green atom (the highlight
// is white).
bool is_atom(const uint8_t* p) {
  return !(p[0] == 0 && p[1] == 0 && p[2] == 255);
}

// A picture's silhouette: white where an atom covers the pixel, black where the background
// shows (`channels` 3 from LAMMPS, 4 from osao).
test::Picture silhouette(const uint8_t* px, int channels, int w, int h) {
  test::Picture s{w, h, 3, std::vector<uint8_t>(size_t(w) * h * 3, 0)};
  for (size_t i = 0; i < size_t(w) * h; ++i)
    if (is_atom(px + i * channels)) std::fill_n(&s.data[i * 3], 3, uint8_t(255));
  return s;
}

// Compares the silhouette of `ours` with that of the picture dump image wrote to `lmp_png`.
// Tolerance: LAMMPS tests coverage in double precision, we in float, so a pixel whose centre
// lies within a float's rounding of a rim can fall either way; at most 4 may. At least
// 1/`coverage` of the pixels must be covered, or the comparison says little. On failure the
// diff and report are DIR/silhouette_NAME.diff.png and .report.txt.
void expect_same_silhouette(const std::string& lmp_png, const FrameImage& ours,
                            const std::string& name, const std::string& dir, int coverage = 50) {
  int w = 0, h = 0;
  std::vector<uint8_t> lammps = read_rgb(lmp_png, w, h);
  ASSERT_EQ(w, ours.width) << lmp_png;
  ASSERT_EQ(h, ours.height) << lmp_png;
  write_image(dir + "/osao_" + name + ".png", ours);
  const test::Picture theirs = silhouette(lammps.data(), 3, w, h);
  const size_t covered = std::count(theirs.data.begin(), theirs.data.end(), 255) / 3;
  const auto r = test::compare_pictures(theirs, silhouette(ours.rgba.data(), 4, w, h),
                                        test::Tolerance{0, 4}, dir + "/silhouette_" + name);
  std::printf("%s %dx%d: %zu of %zu covered pixels differ from dump image\n", name.c_str(), w, h,
              r.over, covered);
  EXPECT_GT(covered, size_t(w) * h / coverage) << name;
  EXPECT_TRUE(r.passed) << name << " (" << lmp_png << "): " << r.message;
}

TEST(DumpImage, SilhouettesMatchLammps) {
  std::string dir = test::output_path("dump_image");
  std::filesystem::create_directories(dir);
  // A non-cubic box of random atoms (two types), so that framing, centre and aspect all matter.
  {
    std::ofstream deck(dir + "/in.atoms");
    deck << "units lj\natom_style atomic\nregion box block 0 14 0 9 0 6\ncreate_box 2 box\n"
            "create_atoms 1 random 500 4821 box\ncreate_atoms 2 random 300 1177 box\n"
            "mass * 1.0\nwrite_dump all custom "
         << dir << "/atoms.dump id type x y z modify format float %.9g\n";
  }
  ASSERT_EQ(
      std::system(("cd " + dir + " && " OSAO_LMP " -in in.atoms -log none -screen none").c_str()),
      0);
  ParticleFileReader reader(dir + "/atoms.dump");
  ParticleFrame frame;
  ASSERT_TRUE(reader.next(frame));

  std::vector<Case> cases;
  {
    Case c{"default", 512, 512, "", {}};
    cases.push_back(c);
  }
  {
    Case c{"zoomed", 640, 480, "view 70 -20 zoom 1.7", {}};
    c.settings.theta = 70, c.settings.phi = -20, c.settings.zoom = 1.7;
    cases.push_back(c);
  }
  {
    Case c{"odd", 501, 301, "view 90 90 zoom 2.5 center s 0.3 0.6 0.5 up 0 1 1", {}};
    c.settings.theta = 90, c.settings.phi = 90, c.settings.zoom = 2.5;
    c.settings.center = {0.3, 0.6, 0.5};
    c.settings.up = {0, 1, 1};
    cases.push_back(c);
  }
  {
    Case c{"top", 400, 400, "view 0 0 zoom 1.2", {}};
    c.settings.theta = 0, c.settings.phi = 0, c.settings.zoom = 1.2;
    cases.push_back(c);
  }

  ParticleView view;
  view.count = frame.count();
  view.x = &frame.position[0], view.y = &frame.position[1], view.z = &frame.position[2];
  view.position_stride = 24;
  view.type = frame.type.data();
  std::vector<Sphere> spheres;
  Bounds bounds = pack_spheres(view, Appearance{}, spheres);  // diameter 1, as dump image

  for (const Case& c : cases) {
    std::string lmp_png = dir + "/lammps_" + c.name + ".png";
    {
      std::ofstream deck(dir + "/in." + c.name);
      deck << "units lj\natom_style atomic\nregion box block 0 14 0 9 0 6\ncreate_box 2 box\n"
              "mass * 1.0\nread_dump atoms.dump 0 x y z add yes box no\n"
              "write_dump all image "
           << lmp_png << " type type size " << c.width << " " << c.height << " box no 0.02 "
           << c.view << " modify backcolor blue\n";
    }
    ASSERT_EQ(
        std::system(("cd " + dir + " && " OSAO_LMP " -in in." + c.name + " -log none -screen none")
                        .c_str()),
        0);
    Camera cam = make_camera(c.settings, frame.box, c.width, c.height);
    RenderStyle style;
    style.background = {0, 0, 1};
    FrameImage ours = test::renderer().render(spheres.data(), spheres.size(), bounds, cam, style);
    expect_same_silhouette(lmp_png, ours, c.name, dir, 20);
  }
}

// ---- Boxes as LAMMPS has them: triclinic, atoms below a periodic face, shrink-wrapped -------

// Runs `deck` (text) with Debian's lmp in `dir`.
void run_lammps(const std::string& dir, const std::string& name, const std::string& deck) {
  std::ofstream(dir + "/in." + name) << deck;
  ASSERT_EQ(std::system(("cd " + dir + " && " OSAO_LMP " -in in." + name + " -log log." + name +
                         " -screen none")
                            .c_str()),
            0)
      << "see " << dir << "/log." << name;
}

std::vector<ParticleFrame> read_frames(const std::string& path) {
  ParticleFileReader reader(path);
  std::vector<ParticleFrame> frames(1);
  while (reader.next(frames.back())) frames.emplace_back();
  frames.pop_back();
  return frames;
}

// Settings of a frame compared with dump image: no AO, pure blue background, as osao-render and
// the fix draw it (box, framing and volume through FramePipeline).
Settings compared(int w, int h, const ViewSettings& view) {
  Settings s;
  s.width = w, s.height = h, s.view = view;
  s.style.background = {0, 0, 1};
  s.style.ao = AoMode::off;
  return s;
}

const char* const kRandomAtoms =
    "create_atoms 1 random 500 4821 box\ncreate_atoms 2 random 300 1177 box\nmass * 1.0\n";

TEST(DumpImage, TriclinicMatchesLammps) {
  const std::string dir = test::fresh_dir("dump_image_triclinic");
  // A tilted cell (all three tilts), drawn by dump image and dumped for osao in the same run.
  std::string deck =
      "units lj\natom_style atomic\nregion box prism 0 14 0 9 0 6 3 -2 1.5\n"
      "create_box 2 box\n" +
      std::string(kRandomAtoms) +
      "write_dump all custom tri.dump id type x y z modify format float %.9g\n";
  struct View {
    const char* name;
    const char* keywords;
    ViewSettings v;
  };
  std::vector<View> views(2);
  views[0].name = "tri_default", views[0].keywords = "";
  views[1].name = "tri_side", views[1].keywords = "view 80 -30 zoom 1.5";
  views[1].v.theta = 80, views[1].v.phi = -30, views[1].v.zoom = 1.5;
  for (const View& v : views)
    deck += std::string("write_dump all image lammps_") + v.name +
            ".png type type size 480 360 box no 0.02 " + v.keywords + " modify backcolor blue\n";
  run_lammps(dir, "tri", deck);
  auto frames = read_frames(dir + "/tri.dump");
  ASSERT_EQ(frames.size(), 1u);
  ASSERT_TRUE(frames[0].box.triclinic());  // the reader kept the tilt
  EXPECT_EQ(frames[0].box.tilt, (std::array<double, 3>{3, -2, 1.5}));
  // The atoms fill the tilted cell, not its bounds: some lie where only a tilted cell reaches.
  double max_x = 0;
  for (size_t i = 0; i < frames[0].count(); ++i) max_x = std::max(max_x, frames[0].position[3 * i]);
  EXPECT_GT(max_x, 14.5);
  for (const View& v : views) {
    FramePipeline pipeline(compared(480, 360, v.v));
    const FrameImage& ours = pipeline.render(particle_view(frames[0]), &frames[0].box);
    expect_same_silhouette(dir + "/lammps_" + v.name + ".png", ours, v.name, dir);
  }
}

TEST(DumpImage, SlabBelowAPeriodicFaceIsDrawnWhereItIs) {
  const std::string dir = test::fresh_dir("dump_image_slab");
  // A bottom layer moving down through the periodic face z = 0, with no re-neighbouring (so no
  // wrap) until the dumps: LAMMPS has it a little below 0, as between re-neighbourings.
  const std::string deck =
      "units lj\natom_style atomic\nboundary p p p\nregion box block 0 14 0 9 0 6\n"
      "create_box 2 box\nregion bottom block INF INF INF INF 0 0.3\n"
      "create_atoms 1 random 300 4821 bottom\nregion middle block INF INF INF INF 2 3\n"
      "create_atoms 2 random 150 1177 middle\nmass * 1.0\nvelocity all set 0 0 -1\n"
      "pair_style zero 1.0\npair_coeff * *\nneigh_modify every 1000 delay 1000 check no\n"
      "fix 1 all nve\ntimestep 0.005\nrun 80\n"
      "write_dump all custom slab.dump id type x y z modify format float %.9g\n"
      "write_dump all image lammps_slab.png type type size 480 360 box no 0.02 view 80 -30 "
      "modify backcolor blue\n";
  run_lammps(dir, "slab", deck);
  auto frames = read_frames(dir + "/slab.dump");
  ASSERT_EQ(frames.size(), 1u);
  const ParticleFrame& f = frames[0];
  size_t below = 0;
  for (size_t i = 0; i < f.count(); ++i) below += f.position[3 * i + 2] < 0;
  ASSERT_GE(below, 250u) << "the premise: most of the bottom layer lies below z = 0";
  ASSERT_TRUE(f.box.periodic[2]);
  ViewSettings v;
  v.theta = 80, v.phi = -30;
  FramePipeline pipeline(compared(480, 360, v));
  expect_same_silhouette(dir + "/lammps_slab.png", pipeline.render(particle_view(f), &f.box),
                         "slab", dir);
}

// Mean pixel (x, row) of the pixels where green leads: type 2 of dump image's colours.
glm::dvec2 green_centre(const uint8_t* px, int w, int h, int channels, int& count) {
  glm::dvec2 sum(0);
  count = 0;
  for (int i = 0; i < w * h; ++i) {
    const uint8_t* p = px + size_t(i) * channels;
    if (p[1] > p[0] + 40 && p[1] > p[2] + 40) sum += glm::dvec2(i % w, i / w), ++count;
  }
  return count ? sum / double(count) : sum;
}

TEST(DumpImage, ShrinkWrappedBoxKeepsItsFraming) {
  // Stock indent (2-D, boundary p s p): the fixed bottom rows (type 2) must stay where they are
  // in the picture while the shrink-wrapped box grows above them, as in dump image.
  const std::string dir = test::fresh_dir("dump_image_indent");
  std::ifstream stock("/usr/share/lammps/examples/indent/in.indent");
  ASSERT_TRUE(stock) << "Debian package lammps-examples";
  std::string deck, line;
  while (std::getline(stock, line) && line.rfind("run\t", 0) != 0 && line.rfind("run ", 0) != 0)
    deck += line + "\n";
  // dump image takes its camera from the box when the dump is defined: after `run 0`, the
  // shrink-wrapped box of step 0, the box of osao's first frame.
  deck +=
      "dump 1 all custom 30000 indent.dump id type x y z\ndump_modify 1 format float %.9g\n"
      "run 0\ndump 2 all image 30000 lammps_indent.*.png type type size 400 300 box no 0.02\n"
      "dump_modify 2 backcolor blue\nrun 30000\n";
  run_lammps(dir, "indent", deck);
  auto frames = read_frames(dir + "/indent.dump");
  ASSERT_EQ(frames.size(), 2u);
  ASSERT_EQ(frames[1].step, 30000);
  ASSERT_GT(frames[1].box.hi[1] - frames[0].box.hi[1], 0.2) << "the premise: the box grew";

  ViewSettings v;  // dump image's 2-D view
  v.theta = 0, v.phi = 0, v.up = {0, 1, 0};
  glm::dvec2 lammps_at[2], osao_at[2], following_at[2];
  FramePipeline pipeline(compared(400, 300, v));
  ViewSettings follow = v;
  follow.center_follows = true;  // the box framed anew each frame (osao before)
  FramePipeline following(compared(400, 300, follow));
  for (int k = 0; k < 2; ++k) {
    const ParticleFrame& f = frames[k];
    const std::string png = dir + "/lammps_indent." + std::to_string(f.step) + ".png";
    int w = 0, h = 0, n = 0;
    std::vector<uint8_t> lammps = read_rgb(png, w, h);
    ASSERT_EQ(w, 400);
    lammps_at[k] = green_centre(lammps.data(), w, h, 3, n);
    ASSERT_GT(n, 400) << png;
    const FrameImage& ours = pipeline.render(particle_view(f), &f.box);
    osao_at[k] = green_centre(ours.rgba.data(), w, h, 4, n);
    expect_same_silhouette(png, ours, "indent." + std::to_string(f.step), dir);
    const FrameImage& old = following.render(particle_view(f), &f.box);
    following_at[k] = green_centre(old.rgba.data(), w, h, 4, n);
  }
  std::printf("fixed rows moved %.2f px in dump image, %.2f in osao, %.2f framed anew\n",
              glm::length(lammps_at[1] - lammps_at[0]), glm::length(osao_at[1] - osao_at[0]),
              glm::length(following_at[1] - following_at[0]));
  // A few of the fixed atoms' rim pixels change as the atoms above them move.
  EXPECT_LT(glm::length(lammps_at[1] - lammps_at[0]), 0.3);
  EXPECT_LT(glm::length(osao_at[1] - osao_at[0]), 0.3);
  EXPECT_GT(glm::length(following_at[1] - following_at[0]), 2) << "the test sees jitter";
}

// ---- Framing keywords and axes ----------------------------------------------------------------

// Covered (not background) pixels of a picture: their count and bounding rectangle.
struct Coverage {
  int count = 0, x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
  glm::dvec2 centre{0};
};
Coverage coverage(const uint8_t* px, int w, int h, int channels) {
  Coverage c;
  for (int i = 0; i < w * h; ++i) {
    if (!is_atom(px + size_t(i) * channels)) continue;
    const int x = i % w, y = i / w;
    ++c.count, c.centre += glm::dvec2(x, y);
    c.x0 = std::min(c.x0, x), c.x1 = std::max(c.x1, x);
    c.y0 = std::min(c.y0, y), c.y1 = std::max(c.y1, y);
  }
  if (c.count) c.centre /= double(c.count);
  return c;
}
Coverage coverage(const FrameImage& im) {
  return coverage(im.rgba.data(), im.width, im.height, 4);
}

TEST(Framing, ZoomFitKeepsTheFirstParticlesFramingGrowsItOrFollows) {
  // A cluster of 300 atoms in a corner of a large, mostly empty box (a pour's first frames).
  Box box;
  box.hi = {100, 100, 100};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(5, 15);
  std::vector<double> at(900);
  for (double& v : at) v = u(rng);
  ParticleView view;
  view.count = 300;
  view.x = &at[0], view.y = &at[1], view.z = &at[2];
  view.position_stride = 24;
  auto shifted = [&](double dx) {
    for (size_t i = 0; i < 300; ++i) at[3 * i] += dx;
  };
  ViewSettings dump_image, fit, follow;
  fit.framing = follow.framing = Framing::fit;
  follow.follow = true;
  FramePipeline by_box(compared(256, 256, dump_image)), by_fit(compared(256, 256, fit)),
      by_follow(compared(256, 256, follow));
  const ParticleView empty;
  by_fit.render(empty, &box);  // an empty first frame frames nothing yet
  const Coverage small = coverage(by_box.render(view, &box));
  const Coverage fitted = coverage(by_fit.render(view, &box));
  by_follow.render(view, &box);
  write_image(test::output_path("framing_fit.png"), by_fit.render(view, &box));
  std::printf("cluster covers %d pixels framed by the box, %d fitted\n", small.count, fitted.count);
  EXPECT_GT(fitted.count, 20 * small.count);
  // It fills the picture, 2 % margin on the limiting side.
  // (The bounds' corners are fitted: a cube of atoms seen askew leaves its corners empty.)
  std::printf("fitted cluster spans %d x %d pixels of 256 x 256\n", fitted.x1 - fitted.x0 + 1,
              fitted.y1 - fitted.y0 + 1);
  EXPECT_TRUE(fitted.x1 - fitted.x0 >= 0.75 * 256 || fitted.y1 - fitted.y0 >= 0.75 * 256);
  EXPECT_GE(std::min(fitted.x0, fitted.y0), 2);
  EXPECT_LE(std::max(fitted.x1, fitted.y1), 253);
  // The cluster contracts to half its size about its middle: the kept framing shows it half as
  // wide; `follow` fits it anew, as wide as before.
  std::vector<double> before = at;
  for (double& v : at) v = 10 + 0.5 * (v - 10);
  const Coverage kept = coverage(by_fit.render(view, &box));
  const Coverage refit = coverage(by_follow.render(view, &box));
  EXPECT_LT(kept.x1 - kept.x0, 0.6 * (fitted.x1 - fitted.x0));
  EXPECT_GT(refit.x1 - refit.x0, 0.9 * (fitted.x1 - fitted.x0));
  at = before;
  // All of them move 30 units along x, out of the first bounds: the framing grows to take them
  // in (zooms out), so none is cut at the picture's edge.
  shifted(30);
  const Coverage grown = coverage(by_fit.render(view, &box));
  EXPECT_GE(std::min(grown.x0, grown.y0), 2);
  EXPECT_LE(std::max(grown.x1, grown.y1), 253);
  EXPECT_LT(grown.count, fitted.count / 2);
}

// Perspective: `zoom box` and `zoom fit` fit the corners as projected, the near ones larger;
// fitted orthographically in the centre plane, the near corner of a cube seen from below ran
// off the picture.
TEST(Framing, PerspectiveFitsTheNearCornersToo) {
  Box box;
  box.hi = {20, 20, 20};
  std::vector<double> at;
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 20; ++i)
        for (double v : {0.5 + i, 0.5 + j, 0.5 + k}) at.push_back(v);
  ParticleView view;
  view.count = at.size() / 3;
  view.x = &at[0], view.y = &at[1], view.z = &at[2];
  view.position_stride = 24;
  for (Framing framing : {Framing::box, Framing::fit}) {
    ViewSettings v;
    v.theta = 60, v.phi = -30, v.framing = framing;
    v.projection = Projection::perspective, v.fov = 40;
    FramePipeline p(compared(200, 150, v));
    const Coverage c = coverage(p.render(view, &box));
    SCOPED_TRACE(framing == Framing::box ? "zoom box" : "zoom fit");
    EXPECT_GT(c.count, 200 * 150 / 4);
    EXPECT_GE(std::min(c.x0, c.y0), 1);
    EXPECT_LE(c.x1, 198);
    EXPECT_LE(c.y1, 148);
  }
}

// `axes yes` stands off the box's corner by a tenth of its longest edge: `zoom box` and `zoom
// fit` take it into the picture (it ran off the edge).
TEST(Framing, ZoomBoxAndFitFrameTheAxesToo) {
  Box box;
  box.hi = {20, 10, 10};
  box.periodic = {true, true, true};  // no room added at the sides
  std::vector<double> at = {10, 5, 5, 2, 2, 2, 18, 8, 8};
  ParticleView view;
  view.count = 3;
  view.x = &at[0], view.y = &at[1], view.z = &at[2];
  view.position_stride = 24;
  for (Framing framing : {Framing::box, Framing::fit}) {
    ViewSettings v;
    v.framing = framing, v.theta = 70, v.phi = -40;
    Settings s = compared(200, 150, v);
    s.style.axes = true;
    FramePipeline p(s);
    const FrameImage im = p.render(view, &box);
    SCOPED_TRACE(framing == Framing::box ? "zoom box" : "zoom fit");
    int red = 0, red_at_edge = 0;  // the x axis, dump image's red
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        const uint8_t* px = &im.rgba[4 * (size_t(y) * im.width + x)];
        const bool is_red = px[0] > 120 && px[1] < 60 && px[2] < 60;
        red += is_red;
        red_at_edge += is_red && (x == 0 || y == 0 || x == im.width - 1 || y == im.height - 1);
      }
    EXPECT_GT(red, 20);
    EXPECT_EQ(red_at_edge, 0);
  }
}

TEST(DumpImage, AxesAsLammpsDrawsThem) {
  const std::string dir = test::fresh_dir("dump_image_axes");
  // No atoms: the box's outline and axes alone, triclinic so that the axes follow its edges.
  run_lammps(dir, "axes",
             "units lj\natom_style atomic\nregion box prism 0 14 0 9 0 6 3 -2 1.5\n"
             "create_box 1 box\nmass 1 1.0\n"
             "write_dump all image lammps_axes.png type type size 480 360 box yes 0.02 "
             "axes yes 0.8 0.05 zoom 1.3\n");
  int w = 0, h = 0;
  std::vector<uint8_t> lammps = read_rgb(dir + "/lammps_axes.png", w, h);
  ASSERT_EQ(w, 480);
  Settings s;
  s.width = 480, s.height = 360, s.view.zoom = 1.3;
  s.style.box_outline = true;
  s.style.axes = true, s.style.axes_length = 0.8, s.style.axes_diameter = 0.05;
  s.style.ao = AoMode::off;
  FramePipeline pipeline(s);
  const Box box = Box::cell({0, 0, 0}, {14, 9, 6}, {3, -2, 1.5});
  const FrameImage& ours = pipeline.render(ParticleView{}, &box);
  write_image(dir + "/osao_axes.png", ours);
  // Each of red, green and blue (x, y, z) and yellow (the box) where dump image has it: the
  // same pixels covered, and each colour's pixels centred on the same place. (Shading differs:
  // dump image's cylinders are lit without a highlight band.)
  auto classify = [](const uint8_t* p) {
    const int r = p[0], g = p[1], b = p[2];
    if (r < 30 && g < 30 && b < 30) return 0;  // background (black)
    if (r > g + 40 && r > b + 40) return 1;
    if (g > r + 40 && g > b + 40) return 2;
    if (b > r + 40 && b > g + 40) return 3;
    if (r > b + 40 && g > b + 40) return 4;
    return 5;  // highlights, dark rims
  };
  const char* names[6] = {"background", "x axis", "y axis", "z axis", "box", "other"};
  int counts[2][6] = {}, differ = 0, lines = 0;
  glm::dvec2 centre[2][6] = {};
  for (int i = 0; i < w * h; ++i) {
    const int a = classify(&lammps[size_t(i) * 3]), b = classify(&ours.rgba[size_t(i) * 4]);
    const glm::dvec2 at(i % w, i / w);
    ++counts[0][a], ++counts[1][b], centre[0][a] += at, centre[1][b] += at;
    differ += (a == 0) != (b == 0), lines += a != 0;
  }
  for (int k = 1; k < 5; ++k) {
    const glm::dvec2 ca = centre[0][k] / double(counts[0][k]);
    const glm::dvec2 cb = centre[1][k] / double(counts[1][k]);
    std::printf("%s: %d pixels in dump image, %d in osao, centres %.2f px apart\n", names[k],
                counts[0][k], counts[1][k], glm::length(ca - cb));
    EXPECT_GT(counts[0][k], 100) << names[k];
    EXPECT_NEAR(counts[1][k], counts[0][k], 0.2 * counts[0][k]) << names[k] << "; see " << dir;
    EXPECT_LT(glm::length(ca - cb), 1.0) << names[k] << "; see " << dir;
  }
  // Strips against dump image's rasterized cylinders: rim pixels may fall either way.
  std::printf("axes and box: %d of %d pixels covered in one picture only\n", differ, lines);
  EXPECT_LT(differ, lines / 20);
}

#ifdef OSAO_LAMMPS
// A stock deck as osao-lammps runs it: `fix_line` before its first `run`, every run shortened.
std::string stock_with_fix(const std::string& deck, const std::string& fix_line, int run) {
  std::ifstream in("/usr/share/lammps/examples/" + deck);
  EXPECT_TRUE(in) << deck << " (Debian package lammps-examples)";
  std::string out, line;
  bool inserted = false;
  while (std::getline(in, line)) {
    const size_t start = line.find_first_not_of(" \t");
    if (start != std::string::npos && line.compare(start, 3, "run") == 0 &&
        (line[start + 3] == ' ' || line[start + 3] == '\t')) {
      if (!inserted) out += fix_line + "\n", inserted = true;
      line = "run " + std::to_string(run);
    }
    out += line + "\n";
  }
  return out;
}

void run_osao_lammps(const std::string& dir, const std::string& name, const std::string& deck) {
  std::ofstream(dir + "/in." + name) << deck;
  ASSERT_EQ(std::system(("cd " + dir + " && " OSAO_LAMMPS " -in in." + name + " -log log." + name +
                         " -screen none")
                            .c_str()),
            0)
      << "see " << dir << "/log." << name;
}

TEST(Framing, TwoDimensionalRunsFillThePicture) {
  // Stock indent (2-D): the box, not half of the picture's height as in dump image.
  const std::string dir = test::fresh_dir("framing_2d");
  run_osao_lammps(
      dir, "indent",
      stock_with_fix(
          "indent/in.indent",
          "fix viz all osao 1000 " + dir + "/indent.*.png size 400 300 ao off background blue", 0));
  int w = 0, h = 0;
  const std::vector<uint8_t> px = read_rgb(dir + "/indent.000000000.png", w, h);
  ASSERT_EQ(w, 400);
  const Coverage c = coverage(px.data(), w, h, 3);
  std::printf("indent spans %d x %d pixels of 400 x 300\n", c.x1 - c.x0 + 1, c.y1 - c.y0 + 1);
  EXPECT_GE(c.y1 - c.y0 + 1, 0.8 * h);         // the box is the narrower: its height limits
  EXPECT_GE(std::min(c.y0, h - 1 - c.y1), 6);  // with room on its shrink-wrapped sides
}

TEST(DumpImage, FixDefaultsAreDumpImages) {
  // Eight atoms of types 1..8 in a row, drawn by fix osao and by dump image with neither's
  // colours or box set: the same colour per type (dump image's six, repeating; its green is
  // 0 128 0, not lime) and the box outline in both.
  const std::string dir = test::fresh_dir("dump_image_fix_defaults");
  std::string deck =
      "units lj\natom_style atomic\nregion box block 0 8 0 4 0 1\ncreate_box 8 box\n"
      "mass * 1\n";
  for (int t = 1; t <= 8; ++t)
    deck += "create_atoms " + std::to_string(t) + " single " + std::to_string(t - 0.5) + " 2 0.5\n";
  const std::string camera = " size 800 200 view 0 0 up 0 1 0 zoom 1 ";
  deck += "fix viz all osao 1 " + dir + "/osao.*.png" + camera + "ao off\n";
  deck += "dump d all image 1 " + dir + "/lammps.*.png type type" + camera + "adiam 0.9\n";
  deck += "fix viz2 all osao 1 " + dir + "/sized.*.png" + camera + "ao off adiam 0.9\nrun 0\n";
  run_osao_lammps(dir, "defaults", deck);
  int w = 0, h = 0;
  const std::vector<uint8_t> ours = read_rgb(dir + "/sized.000000000.png", w, h);
  const std::vector<uint8_t> theirs = read_rgb(dir + "/lammps.0.png", w, h);
  ASSERT_EQ(w, 800);
  // Each atom's brightest channel at its centre, relative to type 1's red: the lighting differs
  // (osao's AO and highlight), the colour's channels and their ratios must not.
  auto centre = [&](const std::vector<uint8_t>& px, int t) {
    const int x = int(w / 2 + (t - 0.5 - 4) * h / 16.0), y = h / 2;
    const uint8_t* p = &px[3 * (size_t(y) * w + x)];
    return std::array<double, 3>{double(p[0]), double(p[1]), double(p[2])};
  };
  const double our_red = centre(ours, 1)[0], their_red = centre(theirs, 1)[0];
  ASSERT_GT(our_red, 0);
  ASSERT_GT(their_red, 0);
  for (int t = 1; t <= 8; ++t) {
    const auto a = centre(ours, t), b = centre(theirs, t);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(a[k] / our_red, b[k] / their_red, 0.2)
          << "type " << t << " channel " << k << ": osao " << a[k] << ", dump image " << b[k]
          << "; see " << dir;
  }
  // The box: dump image's yellow outline, in osao's picture too (rows away from the atoms').
  auto yellow = [&](const std::vector<uint8_t>& px) {
    int n = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; std::abs(y - h / 2) > h / 16 && x < w; ++x) {
        const uint8_t* p = &px[3 * (size_t(y) * w + x)];
        n += p[0] > 150 && p[1] > 150 && p[2] < 60;
      }
    return n;
  };
  ASSERT_GT(yellow(theirs), 100) << "see " << dir;
  EXPECT_GT(yellow(ours), yellow(theirs) / 2) << "see " << dir;
}

TEST(Framing, TwoDimensionalRunsLeaveRoomOnNonPeriodicSides) {
  // A 2-D surface in a `p s p` box, as the stock NEB hop decks: its top row risen by most of a
  // diameter after the first frame (whose framing is kept, as dump image keeps it) stays inside
  // the picture, and the rows at the shrink-wrapped sides do not touch its edges.
  const std::string dir = test::fresh_dir("framing_2d_room");
  const std::string deck =
      "dimension 2\nboundary p s p\natom_style atomic\nlattice hex 0.9\n"
      "region box block 0 20 0 10 -0.25 0.25\ncreate_box 1 box\ncreate_atoms 1 box\nmass 1 1\n"
      "fix viz all osao 1 " +
      dir +
      "/s.*.png size 400 300 ao off background blue box no\n"
      "run 0\nvariable top equal bound(all,ymax)\n"
      "region up block INF INF $(v_top-0.01) INF INF INF units box\ngroup toprow region up\n"
      "displace_atoms toprow move 0 0.8 0 units box\nrun 0\n";
  run_osao_lammps(dir, "hop", deck);
  for (const char* name : {"/s.000000000.png"}) {  // the second run 0's, which replaced the first
    int w = 0, h = 0;
    const std::vector<uint8_t> px = read_rgb(dir + name, w, h);
    ASSERT_EQ(h, 300);
    const Coverage c = coverage(px.data(), w, h, 3);
    std::printf("%s: rows %d .. %d of %d\n", name, c.y0, c.y1, h);
    EXPECT_GE(c.y0, 3) << name << ": the top row cut or touching; see " << dir;
    EXPECT_LE(c.y1, h - 4) << name << ": the bottom row cut or touching; see " << dir;
    EXPECT_GE(c.y1 - c.y0 + 1, 0.75 * h) << name << ": the surface should still fill the picture";
  }
}

TEST(DumpImage, FixOnATriclinicBoxMatchesLammps) {
  // Stock melt tilted by change_box, drawn by fix osao (osao_box with its tilt) and by dump
  // image at the same step.
  const std::string dir = test::fresh_dir("dump_image_fix_triclinic");
  std::string deck = stock_with_fix(
      "melt/in.melt",
      "change_box all triclinic|change_box all xy final 2 xz final -1.5 yz final 1 remap units "
      "box|fix viz all osao 100 " +
          dir +
          "/osao.*.png size 320 240 view 70 -20 ao off background blue box no|dump 2 all image "
          "100 " +
          dir +
          "/lammps.*.png type type size 320 240 view 70 -20 box no 0.02|dump_modify 2 "
          "backcolor blue",
      0);
  for (size_t at; (at = deck.find('|')) != std::string::npos;) deck[at] = '\n';
  run_osao_lammps(dir, "melt", deck);
  int w = 0, h = 0;
  const std::vector<uint8_t> px = read_rgb(dir + "/osao.000000000.png", w, h);
  ASSERT_EQ(w, 320);
  FrameImage ours;
  ours.width = w, ours.height = h;
  for (size_t i = 0; i < px.size(); i += 3)
    ours.rgba.insert(ours.rgba.end(), {px[i], px[i + 1], px[i + 2], 255});
  expect_same_silhouette(dir + "/lammps.0.png", ours, "fix_triclinic", dir);
}

TEST(Framing, GranularFunnelFillsThePictureWithZoomFit) {
  // Stock granregion funnel: 2000 grains of diameter 0.5-1 poured into a 30 x 30 x 70 box. By
  // dump image's rule they cover a few per cent of the picture; `zoom fit` frames the grains,
  // and grows the framing as they fall into the funnel below where they were poured.
  const std::string dir = test::fresh_dir("framing_funnel");
  const std::string fix = "fix viz all osao 2000 " + dir +
                          "/box.*.png size 300 300 background blue box no|fix fit all osao 2000 " +
                          dir + "/fit.*.png size 300 300 background blue zoom fit box no";
  std::string deck = stock_with_fix("granregion/in.granregion.funnel", fix, 2000);
  for (size_t at; (at = deck.find('|')) != std::string::npos;) deck[at] = '\n';
  run_osao_lammps(dir, "funnel", deck);
  for (int step = 2000; step <= 6000; step += 2000) {
    char name[32];
    std::snprintf(name, sizeof name, "%09d.png", step);
    int w = 0, h = 0;
    const std::vector<uint8_t> by_box = read_rgb(dir + "/box." + name, w, h);
    const std::vector<uint8_t> fit = read_rgb(dir + "/fit." + name, w, h);
    ASSERT_EQ(w, 300) << name;
    const Coverage a = coverage(by_box.data(), w, h, 3), b = coverage(fit.data(), w, h, 3);
    std::printf("funnel step %d: %.1f %% of the pixels by the box, %.1f %% with zoom fit\n", step,
                100.0 * a.count / (w * h), 100.0 * b.count / (w * h));
    EXPECT_GT(b.count, w * h / 5) << name;
    EXPECT_GT(b.count, 4 * a.count) << name;
    EXPECT_GE(std::min({b.x0, b.y0, w - 1 - b.x1, h - 1 - b.y1}), 1) << name << ": cut at an edge";
  }
}
#endif

}  // namespace
}  // namespace osao

namespace osao {
namespace {

// Bonds: three chains of a LAMMPS data file (atom style bond) drawn by dump image with `bond
// atom 0.4` and by osao from the same file: the cylinders and spheres on the same pixels. The
// chains keep off the periodic faces: there dump image caps a half bond with a half sphere and
// osao with a flat disc.
TEST(DumpImage, BondsMatchLammps) {
  const std::string dir = test::fresh_dir("dump_image_bonds");
  std::ostringstream data;
  data << "chains\n\n15 atoms\n12 bonds\n2 atom types\n1 bond types\n\n0 12 xlo xhi\n0 9 ylo "
          "yhi\n0 6 zlo zhi\n\nMasses\n\n1 1\n2 1\n\nAtoms # bond\n\n";
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < 5; ++k)
      data << 5 * c + k + 1 << " " << c + 1 << " " << 1 + k % 2 << " " << 2.3 + 1.7 * k << " "
           << 2 + 2.5 * c + 0.6 * (k % 2) << " " << 1.5 + 1.2 * c + 0.8 * (k % 3) << "\n";
  data << "\nBonds\n\n";
  for (int c = 0, id = 1; c < 3; ++c)
    for (int k = 0; k < 4; ++k, ++id)
      data << id << " 1 " << 5 * c + k + 1 << " " << 5 * c + k + 2 << "\n";
  std::ofstream(dir + "/chains.data") << data.str();
  run_lammps(dir, "bonds",
             "units lj\natom_style bond\nboundary p p p\nread_data chains.data\n"
             "write_dump all image lammps_bonds.png type type size 480 360 box no 0.02 view 70 "
             "30 bond atom 0.4 modify backcolor blue\n");
  auto frames = read_frames(dir + "/chains.data");
  ASSERT_EQ(frames.size(), 1u);
  ASSERT_EQ(frames[0].bonds.size(), 24u);
  ViewSettings v;
  v.theta = 70, v.phi = 30;
  Settings s = compared(480, 360, v);
  s.appearance.bonds.draw = true;
  s.appearance.bonds.diameter = 0.4;
  FramePipeline pipeline(s);
  expect_same_silhouette(dir + "/lammps_bonds.png",
                         pipeline.render(particle_view(frames[0]), &frames[0].box), "bonds", dir,
                         100);
}

}  // namespace
}  // namespace osao
