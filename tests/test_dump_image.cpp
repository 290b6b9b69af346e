// For the same atoms, view, zoom, centre, up and size, the spheres land on the same pixels as in
// a picture from LAMMPS `dump image` (Debian's lmp, run here): the silhouettes are compared.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>

#include "camera.h"
#include "image_stream.h"
#include "particle_file.h"
#include "particles.h"
#include "test_util.h"

namespace osao {
namespace {

struct Case {
  const char* name;
  int width, height;
  const char* view;  // dump image keywords after `size`
  ViewSettings settings;
};

std::vector<uint8_t> read_rgb(const std::string& path, int& w, int& h) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) return {};
  w = in->spec().width, h = in->spec().height;
  std::vector<uint8_t> px(size_t(w) * h * 3);
  in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data());
  return px;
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
    int w = 0, h = 0;
    std::vector<uint8_t> lammps = read_rgb(lmp_png, w, h);
    ASSERT_EQ(w, c.width);
    ASSERT_EQ(h, c.height);

    Camera cam = make_camera(c.settings, frame.box, c.width, c.height);
    // Pure blue cannot be a lit red or green atom (the highlight is white): it marks background.
    RenderStyle style;
    style.background = {0, 0, 1};
    FrameImage ours = test::renderer().render(spheres.data(), spheres.size(), bounds, cam, style);
    int differ = 0, covered = 0;
    std::string where;
    for (size_t i = 0; i < size_t(w) * h; ++i) {
      auto atom = [](const uint8_t* p) { return !(p[0] == 0 && p[1] == 0 && p[2] == 255); };
      bool a = atom(&lammps[i * 3]), b = atom(&ours.rgba[i * 4]);
      covered += a;
      differ += a != b;
      if (a != b && differ <= 12)
        where += " (" + std::to_string(i % w) + "," + std::to_string(i / w) +
                 (a ? " lammps)" : " osao)");
    }
    write_image(dir + "/osao_" + c.name + ".png", ours);
    std::printf("%s %dx%d: %d of %d covered pixels differ from dump image\n", c.name, w, h, differ,
                covered);
    // LAMMPS tests coverage in double precision, we in float: pixels whose centre lies within
    // a float's rounding of a rim can fall either way (measured: none, in all four cases).
    EXPECT_GT(covered, w * h / 20) << c.name;
    EXPECT_LE(differ, 4) << c.name << ": " << differ << " of " << covered
                         << " covered pixels differ:" << where << "; see " << dir;
  }
}

}  // namespace
}  // namespace osao
