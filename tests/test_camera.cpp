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

// `zoom fit` and `zoom box` fit the corners into the picture less the overlays' bands (legend,
// labels, scale bar), centred in what is left, in orthographic and perspective views; `zoom Z`
// and an explicit camera keep the scale and centre the user gave. (The corners filled the whole
// picture, the legend and the labels drawn over the particles.)
TEST(Camera, ZoomFitAndBoxLeaveTheOverlaysBandsFree) {
  Box box = Box::cell({0, 0, 0}, {30, 20, 10}, {0, 0, 0});
  const Inset bands{0.05, 0.2, 0.1, 0.15};
  const int w = 640, h = 400;
  for (Projection projection : {Projection::orthographic, Projection::perspective}) {
    for (Framing f : {Framing::fit, Framing::box}) {
      ViewSettings v;
      v.framing = f, v.projection = projection;
      v.theta = 70, v.phi = -30;
      // The corners' pixels (columns from the left, rows from the top): x0, x1, y0, y1.
      auto corners = [&](const Inset& inset) {
        const Camera c = make_camera(v, box, w, h, nullptr, inset);
        glm::dvec4 span(w, 0, h, 0);
        for (int k = 0; k < 8; ++k) {
          const auto p = box.corner(k);
          const glm::dvec3 at = c.to_view(glm::dvec3(p[0], p[1], p[2]));
          const double near = projection == Projection::perspective ? c.distance / -at.z : 1;
          const double x = w / 2 + at.x * near / c.pixel_size;
          const double y = h / 2 - at.y * near / c.pixel_size;
          span = {std::min(span[0], x), std::max(span[1], x), std::min(span[2], y),
                  std::max(span[3], y)};
        }
        return span;
      };
      const glm::dvec4 all = corners({}), c = corners(bands);
      SCOPED_TRACE(projection == Projection::perspective ? "persp" : "ortho");
      EXPECT_GE(c[0], bands.left * w);
      EXPECT_LE(c[1], (1 - bands.right) * w);
      EXPECT_GE(c[2], bands.top * h);
      EXPECT_LE(c[3], (1 - bands.bottom) * h);
      // What is left is filled as the whole picture is without bands, along the limiting
      // direction (perspective's near corners take a little more room than they need).
      const double free_w = (1 - bands.left - bands.right) * w;
      const double free_h = (1 - bands.top - bands.bottom) * h;
      const double fill = std::max((c[1] - c[0]) / free_w, (c[3] - c[2]) / free_h);
      const double fill_all = std::max((all[1] - all[0]) / w, (all[3] - all[2]) / h);
      EXPECT_GT(fill, (projection == Projection::perspective ? 0.9 : 0.999) * fill_all);
      if (projection == Projection::perspective) continue;
      // Centred in it.
      EXPECT_NEAR(c[0] - bands.left * w, (1 - bands.right) * w - c[1], 1e-6 * w);
      EXPECT_NEAR(c[2] - bands.top * h, (1 - bands.bottom) * h - c[3], 1e-6 * h);
    }
  }
  ViewSettings zoom;
  zoom.zoom = 1.7;
  ViewSettings explicit_camera;
  explicit_camera.explicit_camera = true, explicit_camera.ortho_width = 40;
  explicit_camera.up = {0, 1, 0};
  for (const ViewSettings& v : {zoom, explicit_camera}) {
    const Camera set = make_camera(v, box, w, h), kept = make_camera(v, box, w, h, nullptr, bands);
    EXPECT_EQ(kept.pixel_size, set.pixel_size);
    EXPECT_EQ(kept.center, set.center);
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
