// The camera follows LAMMPS `dump image`: direction, screen axes, scale and centre.
#include <gtest/gtest.h>

#include <cmath>

#include "ao_params.h"
#include "camera.h"
#include "frame/pipeline.h"

namespace osao {
namespace {

constexpr double kDeg = M_PI / 180;

TEST(Camera, ViewAnglesAndScaleAreThoseOfDumpImage) {
  Box box;
  box.lo = {0, 0, 0};
  box.hi = {10, 20, 5};
  ViewSettings v;  // view 60 30, up 0 0 1, zoom 1
  v.zoom = 2;
  Camera c = make_camera(v, box, 640, 480);
  EXPECT_NEAR(c.back.x, std::sin(60 * kDeg) * std::cos(30 * kDeg), 1e-12);
  EXPECT_NEAR(c.back.y, std::sin(60 * kDeg) * std::sin(30 * kDeg), 1e-12);
  EXPECT_NEAR(c.back.z, std::cos(60 * kDeg), 1e-12);
  glm::dvec3 right = glm::normalize(glm::cross(glm::dvec3(0, 0, 1), c.back));
  EXPECT_NEAR(glm::length(c.right - right), 0, 1e-12);
  EXPECT_NEAR(glm::length(c.up - glm::cross(c.back, c.right)), 0, 1e-12);
  // Image height spans 2 max(L) / zoom.
  EXPECT_NEAR(c.pixel_size * 480, 2 * 20 / 2.0, 1e-12);
  EXPECT_NEAR(glm::length(c.center - glm::dvec3(5, 10, 2.5)), 0, 1e-12);
}

TEST(Camera, CenterIsAFractionOfTheBox) {
  Box box;
  box.lo = {-2, 0, 0};
  box.hi = {2, 8, 4};
  ViewSettings v;
  v.center = {0.25, 1.0, 0};
  Camera c = make_camera(v, box, 100, 100);
  EXPECT_NEAR(glm::length(c.center - glm::dvec3(-1, 8, 0)), 0, 1e-12);
}

TEST(Camera, UpParallelToViewIsNudgedNotRefused) {
  Box box;
  box.hi = {1, 1, 1};
  ViewSettings v;
  v.theta = 0, v.phi = 0;  // looking straight down the up axis
  Camera c = make_camera(v, box, 64, 64);
  EXPECT_NEAR(glm::length(c.right), 1, 1e-9);
  EXPECT_NEAR(glm::dot(c.right, c.back), 0, 1e-9);
  EXPECT_GT(c.back.z, 0.999999);
}

TEST(Camera, ExplicitCameraGivesPositionLookAtAndWidth) {
  ViewSettings v;
  v.explicit_camera = true;
  v.position = {0, -10, 0};
  v.look_at = {0, 0, 0};
  v.up = {0, 0, 1};
  v.ortho_width = 8;
  Camera c = make_camera(v, Box{}, 400, 200);
  EXPECT_EQ(c.projection, Projection::orthographic);
  EXPECT_NEAR(c.pixel_size, 8.0 / 400, 1e-15);
  EXPECT_NEAR(glm::length(c.back - glm::dvec3(0, -1, 0)), 0, 1e-12);
  v.ortho_width = 0;
  v.fov = 90;
  Camera p = make_camera(v, Box{}, 400, 200);
  EXPECT_EQ(p.projection, Projection::perspective);
  EXPECT_NEAR(p.distance, 10, 1e-12);
  EXPECT_NEAR(p.pixel_size * 200, 2 * 10 * std::tan(45 * kDeg), 1e-9);
  v.position = v.look_at;
  EXPECT_THROW(make_camera(v, Box{}, 10, 10), std::invalid_argument);
}

// camera_problem names exactly the views make_camera refuses, and says what to do.
TEST(Camera, ProblemsAreNamedBeforeACameraIsMade) {
  ViewSettings v;
  EXPECT_EQ(camera_problem(v), "");
  v.up = {1e-300, 0, 0};  // not zero, yet normalizing it underflows
  EXPECT_NE(camera_problem(v).find("too short"), std::string::npos);
  EXPECT_THROW(make_camera(v, Box{}, 10, 10), std::invalid_argument);
  v.explicit_camera = true;
  v.position = {0, 0, 5}, v.look_at = {0, 0, 0}, v.up = {0, 0, 7};
  EXPECT_EQ(camera_problem(v),
            "the up vector (0 0 7) lies along the line of sight from the camera to look_at; give "
            "an up across it, such as 1 0 0, instead");
  EXPECT_THROW(make_camera(v, Box{}, 10, 10), std::invalid_argument);
  v.up = {0, 1, 0};
  EXPECT_EQ(camera_problem(v), "");
  v.position = v.look_at;
  EXPECT_EQ(camera_problem(v),
            "the camera position (0 0 0) is its look_at point; move the camera or the point it "
            "looks at");
}

TEST(Camera, PixelCentresSampleWhereDumpImageSamples) {
  // Pixel ix looks at (ix - floor(W/2)) * w from the centre, also for odd sizes.
  ViewSettings v;
  v.explicit_camera = true;
  v.position = {0, 0, 5};
  v.look_at = {0, 0, 0};
  v.up = {0, 1, 0};
  v.ortho_width = 7;
  Camera c = make_camera(v, Box{}, 7, 5);  // one unit per pixel
  glm::mat4 m = c.projection_matrix(-10, 10) * c.view_matrix();
  for (int ix = 0; ix < 7; ++ix) {
    glm::vec4 clip = m * glm::vec4(float(ix - 7 / 2), float(1 - 5 / 2), 0, 1);
    double window_x = (clip.x / clip.w * 0.5 + 0.5) * 7,
           window_y = (clip.y / clip.w * 0.5 + 0.5) * 5;
    EXPECT_NEAR(window_x, ix + 0.5, 1e-5);
    EXPECT_NEAR(window_y, 1.5, 1e-5);
  }
}

TEST(Camera, TriclinicFramesTheBoundsAsDumpImage) {
  // dump image frames a triclinic cell by its bounding box (boxlo_bound, boxhi_bound).
  Box cell = Box::cell({0, 0, 0}, {10, 8, 6}, {2, -1, 1.5});
  EXPECT_EQ(cell.lo, (std::array<double, 3>{-1, 0, 0}));
  EXPECT_EQ(cell.hi, (std::array<double, 3>{12, 9.5, 6}));
  EXPECT_TRUE(cell.triclinic());
  EXPECT_FALSE(Box::cell({0, 0, 0}, {1, 1, 1}, {0, 0, 0}).triclinic());
  Camera c = make_camera(ViewSettings{}, cell, 400, 300);
  EXPECT_NEAR(c.pixel_size * 300, 2 * 13.0, 1e-12);  // the bounds' longest edge, 13
  EXPECT_NEAR(glm::length(c.center - glm::dvec3(5.5, 4.75, 3)), 0, 1e-12);
}

// The largest distance of the box's corners from the image centre, in pixels, right and up.
glm::dvec2 corner_reach(const Camera& c, const Box& box) {
  glm::dvec2 reach(0);
  for (int k = 0; k < 8; ++k) {
    const auto p = box.corner(k);
    const glm::dvec3 v = c.to_view(glm::dvec3(p[0], p[1], p[2])) / c.pixel_size;
    reach = glm::max(reach, glm::abs(glm::dvec2(v.x, v.y)));
  }
  return reach;
}

TEST(Camera, ZoomFitPutsEveryCornerInsideWithAMargin) {
  Box box = Box::cell({0, 0, 0}, {30, 4, 2}, {3, 0, 1});
  for (const auto& [w, h] : {std::pair{512, 512}, {640, 200}, {200, 640}}) {
    for (Framing f : {Framing::fit, Framing::box}) {
      ViewSettings v;
      v.framing = f;
      v.theta = 70, v.phi = -20;
      const Camera c = make_camera(v, box, w, h);
      const glm::dvec2 reach = corner_reach(c, box);
      // The corners reach 2 % short of the limiting side, and no further on the other.
      EXPECT_LE(reach.x, 0.5 * w / 1.04 + 1e-9);
      EXPECT_LE(reach.y, 0.5 * h / 1.04 + 1e-9);
      EXPECT_TRUE(std::abs(reach.x - 0.5 * w / 1.04) < 1e-6 ||
                  std::abs(reach.y - 0.5 * h / 1.04) < 1e-6)
          << w << "x" << h << ": " << reach.x << " " << reach.y;
    }
  }
}

TEST(Camera, TriclinicVolumeCoversTheBoundsAndIsNotWrapped) {
  Box cell = Box::cell({0, 0, 0}, {10, 8, 6}, {2, -1, 1.5});
  cell.periodic = {true, true, false};
  const Box d = volume_domain(&cell, Bounds(), 0.5, false, 1);  // grown by one voxel (1 diameter)
  EXPECT_EQ(d.lo, (std::array<double, 3>{-2, -1, -1}));
  EXPECT_EQ(d.hi, (std::array<double, 3>{13, 10.5, 7}));
  try {
    volume_domain(&cell, Bounds(), 0.5, true, 1);
    ADD_FAILURE() << "ao_periodic yes wrapped a triclinic box";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("write `ao_periodic no`"), std::string::npos);
  }
  cell.periodic = {false, false, false};  // nothing to wrap: the bounds, as they are
  EXPECT_EQ(volume_domain(&cell, Bounds(), 0.5, true, 1).hi, cell.hi);
}

// A 2-D run's box (z a fraction of a diameter) is a layer: its volume is flat, and the cones
// attenuate by the flat calibration there (ao_params.cpp kFlatConeStrength), elsewhere not.
TEST(Camera, ALayersVolumeIsFlatAndItsConesAttenuateLess) {
  Box layer, slab;
  layer.hi = {20, 20, 0.1};
  slab.hi = {20, 20, 10};
  bool flat = false;
  const Box d = volume_domain(&layer, Bounds(), 0.5, false, 1, &flat);
  EXPECT_TRUE(flat);
  EXPECT_DOUBLE_EQ(d.hi[2] - d.lo[2], 2.0);  // one diameter on each side of the plane
  volume_domain(&slab, Bounds(), 0.5, false, 1, &flat);
  EXPECT_FALSE(flat);
  VolumeGrid g = make_volume_grid(slab, 0.5, {0, 0, 0}, Splat::trilinear, 4, 0.75);
  RenderStyle style;
  style.mean_radius = 0.5f;
  const float bulk = ao_params(style, g).cone_attenuation;
  g.flat = true;
  EXPECT_FLOAT_EQ(ao_params(style, g).cone_attenuation, 0.6f * bulk);
}

}  // namespace
}  // namespace osao
