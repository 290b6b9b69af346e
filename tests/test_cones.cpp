// Multi-scale ambient occlusion (the cone modes): the mip pyramid on the GPU, a sphere that does
// not occlude itself, periodic faces lit like any surface, and `ao_periodic yes` with the paper's
// modes drawing what osao drew before the cone modes existed.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "cpu/cones.h"
#include "frame/pipeline.h"
#include "scenes.h"
#include "test_util.h"

namespace osao {
namespace {

Settings ao_only(AoMode mode) {
  Settings s;
  s.width = s.height = 160;
  s.style.ao = mode;
  s.style.shade = ShadeMode::ao;
  s.ambient_channel = true;
  s.style.read_ambient = true;
  return s;
}

struct Mean {
  double mean = 0, min = 1, max = 0;
  size_t n = 0;
};

Mean mean_ambient(const FrameImage& im) {
  Mean m;
  for (float a : im.ambient)
    if (std::isfinite(a))
      m.mean += a, m.min = std::min(m.min, double(a)), m.max = std::max(m.max, double(a)), ++m.n;
  if (m.n) m.mean /= m.n;
  return m;
}

// Every level of a GPU-built volume is the mean of its children, and equals the CPU's level
// (the upload of a CPU volume is exact).
TEST(Cones, GpuPyramidMatchesCpuPyramid) {
  scenes::Scene scene = scenes::random_gas(6000);
  const ParticleView view = scene.view();
  Settings settings = ao_only(AoMode::vertex_cones);
  FramePipeline cpu(settings);
  cpu.prepare(view, &scene.box);
  const VolumeGrid& g = cpu.volume().grid;
  ASSERT_GT(g.levels, 3);
  settings.volume_gen = VolumeGenerator::gpu;
  FramePipeline gpu(settings);
  gpu.prepare(view, &scene.box);
  for (int l = 0; l < g.levels; ++l) {
    SCOPED_TRACE(testing::Message() << "level " << l);
    ASSERT_EQ(cpu.renderer().read_volume(l), cpu.volume().level(l));
    const VolumeData built = gpu.renderer().read_volume(l);
    const VolumeData& want = cpu.volume().level(l);
    ASSERT_EQ(built.size(), want.size());
    // 1e-4: the GPU sums level 0 in fixed point (2^-20 per particle in a voxel) and averages
    // level by level in float; a misplaced child is off by the density itself (~0.1-1).
    for (size_t v = 0; v < built.size(); ++v)
      ASSERT_NEAR(built[v], want[v], 1e-4 * std::max(1.0f, want[v])) << "voxel " << v;
    if (l == 0) continue;
    const VolumeData child = gpu.renderer().read_volume(l - 1);
    const auto cd = g.level_dims(l - 1), pd = g.level_dims(l);
    const int k[3] = {cd[0] / pd[0], cd[1] / pd[1], cd[2] / pd[2]};
    for (int z = 0; z < pd[2]; ++z)
      for (int y = 0; y < pd[1]; ++y)
        for (int x = 0; x < pd[0]; ++x) {
          double sum = 0;
          for (int c = 0; c < k[0] * k[1] * k[2]; ++c)
            sum += child[(size_t(k[2] * z + c / (k[0] * k[1])) * cd[1] +
                          (k[1] * y + c / k[0] % k[1])) *
                             cd[0] +
                         (k[0] * x + c % k[0])];
          ASSERT_NEAR(built[(size_t(z) * pd[1] + y) * pd[0] + x], sum / (k[0] * k[1] * k[2]), 1e-6)
              << "GPU level " << l << " voxel " << x << " " << y << " " << z;
        }
  }
}

// vertex_cones' per-sphere pass on the CPU (software rasterizers' default) gives the shader's
// factors but for float rounding: periodic and closed boxes, trilinear and voxel splats, axes of
// two and of one texel repeating (own_share's closed forms).
TEST(Cones, CpuPassMatchesTheShader) {
  struct Case {
    const char* name;
    scenes::Scene scene;
    bool wrap;
    Splat splat;
    float cone_start = RenderStyle().cone_start;
  };
  scenes::Scene slab = scenes::fcc_block(8000), sheet = scenes::fcc_block(8000);
  slab.box.hi[2] = slab.box.lo[2] + 1.2;    // two periodic texels thick
  sheet.box.hi[2] = sheet.box.lo[2] + 0.5;  // one
  Case cases[] = {
      {"fcc, ao_periodic yes", scenes::fcc_block(20000), true, Splat::trilinear},
      {"random gas, closed", scenes::random_gas(6000), false, Splat::trilinear},
      {"random gas, voxel splat", scenes::random_gas(6000), false, Splat::voxel},
      {"periodic slab of two texels", slab, true, Splat::trilinear},
      {"periodic sheet of one texel", sheet, true, Splat::trilinear},
      // Level-0 samples within a voxel of the sphere's own splat, not beyond it.
      {"random gas, closed, near cones", scenes::random_gas(6000), false, Splat::trilinear, 0.3f},
      {"fcc, ao_periodic yes, near cones", scenes::fcc_block(20000), true, Splat::trilinear, 0.3f}};
  for (Case& c : cases) {
    SCOPED_TRACE(c.name);
    Settings s = ao_only(AoMode::vertex_cones);
    s.width = 320, s.height = 240;
    s.ao_periodic = c.wrap;
    s.splat = c.splat;
    s.style.cone_start = c.cone_start;
    FramePipeline p(s);
    const ParticleView view = c.scene.view();
    // The GPU's shading both ways: only the cone pass differs (CpuShadingMatchesTheShader has
    // the CPU's shading).
    p.renderer().set_cpu_shading(false);
    p.renderer().set_cpu_cones(false);
    const FrameImage gpu = p.render(view, &c.scene.box);
    p.renderer().set_cpu_cones(true);
    const FrameImage cpu = p.render(view, &c.scene.box);
    ASSERT_EQ(gpu.ambient.size(), cpu.ambient.size());
    double worst = 0, sum = 0, spread = 0;
    size_t n = 0;
    for (size_t i = 0; i < gpu.ambient.size(); ++i) {
      if (!std::isfinite(gpu.ambient[i]) || !std::isfinite(cpu.ambient[i])) continue;
      const double d = std::abs(double(gpu.ambient[i]) - cpu.ambient[i]);
      worst = std::max(worst, d), sum += d, ++n;
      spread += std::abs(gpu.ambient[i] - 1.0);
    }
    ASSERT_GT(n, 1000u);
    // The factors are stored in 8 bits: rounding moves one by a step at most; a misread texel
    // or level moves many by far more. The scene must be occluded for this to say anything.
    EXPECT_LE(worst, 2.0 / 255 + 1e-6);
    EXPECT_LT(sum / n, 0.2 / 255);
    EXPECT_GT(spread / n, 0.05);
  }
}

// A see-through sphere (`opacity`) is splatted at its opacity's share of its mass, and the cones
// take out that share of its own splat: its six factors are those it has when opaque (the others'
// density is the same), where level-0 samples reach its own splat (cone_start 0.3).
TEST(Cones, ASeeThroughSpheresOwnSplatIsTakenOutAtItsOpacity) {
  const scenes::Scene scene = scenes::random_gas(6000);
  const size_t k = 1234;
  std::array<uint32_t, 2> factors[2];
  for (int see_through = 0; see_through < 2; ++see_through) {
    Settings s = ao_only(AoMode::vertex_cones);
    s.style.cone_start = 0.3f;
    std::vector<float> opacity(scene.count(), -1.0f);  // the type's: opaque
    opacity[k] = see_through ? 0.5f : -1.0f;
    ParticleView view = scene.view();
    view.opacity = opacity.data();
    FramePipeline p(s);
    p.renderer().set_cpu_cones(true);
    p.prepare(view, &scene.box);
    RenderStyle style = s.style;
    style.mean_radius = 0.5f;
    const DensityVolume& volume = p.volume();
    const Sphere sphere{float(scene.position[3 * k]), float(scene.position[3 * k + 1]),
                        float(scene.position[3 * k + 2]), 0.5f,
                        pack_rgba(1, 1, 1, see_through ? 0.5f : 1.0f)};
    cone_ambient(volume, ao_params(style, volume.grid), &sphere, 1, factors[see_through].data());
  }
  for (int w = 0; w < 2; ++w)
    for (int a = 0; a < 3; ++a) {
      const int opaque = int(factors[0][w] >> (8 * a) & 0xff);
      const int half = int(factors[1][w] >> (8 * a) & 0xff);
      EXPECT_NEAR(half, opaque, 1) << "word " << w << " axis " << a;
    }
}

// A lone sphere is not occluded by its own density, per sphere and per pixel.
// At several places within a voxel (0.75 wide here), so that the cones' level-0 samples fall on
// the texels of the sphere's own splat and on its neighbours.
TEST(Cones, LoneSphereIsUnoccluded) {
  Box box;
  box.hi = {10, 10, 10};
  for (const std::array<double, 3>& xyz : {std::array<double, 3>{5.3, 4.8, 5.1},
                                           {5.0, 5.0, 5.0},
                                           {5.37, 5.71, 4.62},
                                           {4.9, 5.2, 5.45}})
    for (AoMode mode : {AoMode::vertex_cones, AoMode::fragment_cones}) {
      ParticleView one;
      one.count = 1, one.x = &xyz[0], one.y = &xyz[1], one.z = &xyz[2], one.position_stride = 24;
      Settings s = ao_only(mode);
      s.view.zoom = 5;
      FramePipeline p(s);
      Mean m = mean_ambient(p.render(one, &box));
      SCOPED_TRACE(testing::Message() << "mode " << int(mode) << " at " << xyz[0] << " " << xyz[1]
                                      << " " << xyz[2] << ": " << m.min << ".." << m.max);
      EXPECT_GT(m.n, 1000u);
      // 1/255: vertex_cones stores its six factors in 8 bits; a self-occluding sphere would read
      // its own density (~0.1-0.5 here) and fall far below.
      EXPECT_GT(m.min, 1 - 1.0 / 255 - 1e-6);
    }
}

// The default does not wrap the volume: the faces of a periodic block are lit as those of the
// same atoms in a closed box; `ao_periodic yes` makes them bulk, darker, but not black.
TEST(Cones, PeriodicFacesAreNotDarkerThanClosedOnes) {
  scenes::Scene scene = scenes::fcc_block(20000);
  ASSERT_TRUE(scene.box.periodic[0] && scene.box.periodic[1] && scene.box.periodic[2]);
  Box closed = scene.box;
  closed.periodic = {false, false, false};
  const ParticleView view = scene.view();
  auto mean_of = [&](const Box& box, bool wrap) {
    Settings s = ao_only(AoMode::vertex_cones);
    s.ao_periodic = wrap;
    FramePipeline p(s);
    return mean_ambient(p.render(view, &box)).mean;
  };
  const double periodic = mean_of(scene.box, false), open = mean_of(closed, false),
               wrapped = mean_of(scene.box, true);
  SCOPED_TRACE(testing::Message() << "periodic " << periodic << " closed " << open
                                  << " ao_periodic yes " << wrapped);
  // 1e-3: the same volume either way; only float rounding could differ.
  EXPECT_GE(periodic, open - 1e-3);
  // The wrapped block's faces see bulk across them: measured ~0.2 darker.
  EXPECT_LT(wrapped, periodic - 0.1);
  // Not black: through the wrapped volume, an infinite crystal, every cone beyond the first
  // level met matter at every step and the factor was 0 (ao_params.cpp); measured 0.17.
  EXPECT_GT(wrapped, 0.1);
}

// `ao_periodic yes` with the paper's single fetch per fragment (and six per sphere) draws what
// osao drew before the cone modes: the pictures of tests/golden were made by that code
// (commit 2af3f57) from the same dump and words, before the light took the factor with a gain
// (`ao_gain 1` is what it was then).
TEST(Cones, PaperModesWithAoPeriodicDrawThePreviousPictures) {
  namespace fs = std::filesystem;
  const fs::path golden = OSAO_GOLDEN, out = test::fresh_dir("cones_golden");
  const char* words[2] = {"shade ao ao fragment", "ao vertex ao_gain 1"};
  const char* names[2] = {"periodic_gas_fragment.png", "periodic_gas_vertex.png"};
  for (int k = 0; k < 2; ++k) {
    const fs::path pattern = out / (std::string("m") + char('0' + k) + ".*.png");
    const std::string command = std::string(OSAO_RENDER_TOOL) + " " +
                                (golden / "periodic_gas.dump").string() +
                                " size 160 160 zoom 1.2 ao_periodic yes " + words[k] + " output '" +
                                pattern.string() + "' >/dev/null 2>&1 </dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    const fs::path made = out / (std::string("m") + char('0' + k) + ".000000000.png");
    // Tolerance 0: the same volume, texture and shader as the code that drew the goldens, on a
    // deterministic rasterizer, so any pixel that moves is a change of the drawing.
    const auto r = test::compare_images(golden / names[k], made, test::Tolerance{0, 0});
    EXPECT_TRUE(r.passed) << r.message;
  }
}

// A `volume` the driver cannot hold is refused when the pipeline is made, with the largest that
// fits, instead of failing every frame (volume 1024^3 took 14.5 s and 4.4 GB, then
// GL_OUT_OF_MEMORY, each frame).
TEST(Cones, AVolumeTooLargeForTheDriverIsRefusedAtSetUp) {
  Settings s = ao_only(AoMode::vertex_cones);
  s.volume_cells = {1024, 1024, 1024};
  try {
    FramePipeline p(s);
    FAIL() << "volume 1024 1024 1024 was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("volume 1024 1024 1024 needs"), std::string::npos) << m;
    EXPECT_NE(m.find("write `volume auto` or at most"), std::string::npos) << m;
  }
  s.volume_cells = {64, 64, 64};
  EXPECT_NO_THROW(FramePipeline p(s));
}

// One pipeline from frame to frame trades its volume's buffers with the renderer's and keeps
// their room: its volumes and pictures must be those of a fresh pipeline, whether the occupied
// part of the box (the crop) grows, shrinks or fills the box.
TEST(Cones, ReusedPipelineMatchesAFreshOneAsTheCropChanges) {
  const scenes::Scene gas = scenes::random_gas(6000);
  auto slab = [&](double from, double to) {
    scenes::Scene s;
    s.box = gas.box;
    for (size_t i = 0; i < gas.count(); ++i) {
      const double y = gas.position[3 * i + 1] / gas.box.hi[1];
      if (y < from || y > to) continue;
      s.position.insert(s.position.end(), &gas.position[3 * i], &gas.position[3 * i + 3]);
      s.type.push_back(gas.type[i]);
    }
    return s;
  };
  const Settings settings = ao_only(AoMode::vertex_cones);
  FramePipeline reused(settings);
  for (const scenes::Scene& scene : {slab(0.4, 0.5), slab(0.2, 0.6), gas, slab(0.45, 0.5)}) {
    SCOPED_TRACE(testing::Message() << scene.count() << " particles");
    const FrameImage again = reused.render(scene.view(), &scene.box);
    FramePipeline fresh(settings);
    const FrameImage first = fresh.render(scene.view(), &scene.box);
    ASSERT_EQ(reused.volume().grid.dims(), fresh.volume().grid.dims());
    for (int l = 0; l < fresh.volume().grid.levels; ++l)
      EXPECT_EQ(reused.volume().level(l), fresh.volume().level(l)) << "level " << l;
    // Tolerance 0: the same volume and shader make the same bytes, reused or fresh.
    const auto c = test::compare_frames(first, again, test::Tolerance{0, 0},
                                        "cones_reused_" + std::to_string(scene.count()));
    EXPECT_TRUE(c.passed) << c.message;
    ASSERT_EQ(again.ambient.size(), first.ambient.size());  // bit for bit (NaN off the spheres)
    EXPECT_EQ(std::memcmp(again.ambient.data(), first.ambient.data(),
                          first.ambient.size() * sizeof(float)),
              0);
  }
}

}  // namespace
}  // namespace osao
