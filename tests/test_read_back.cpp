// Issue 17: with a queue, each frame's pictures are left on the GPU (pixel pack buffers behind a
// fence) and fetched at the next rendered step, at osao_flush or at osao_finalize; those the CPU
// shaded go to the writer within their own step. Nothing may be
// lost or reordered: the frames equal those of `queue 0`, pixel for pixel, in step order, and a
// read-back that fails reports its own frame's step under the error policy.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "api_util.h"
#include "egl_context.h"
#include "osao/osao.h"
#include "osao/osao_query.h"
#include "run.h"

namespace {

namespace fs = std::filesystem;
using osao::test::Lattice;
using osao::test::manifest_files;

// Every channel of an image file as floats (the EXR's colour, Z and AO); empty if unreadable.
std::vector<float> channels(const fs::path& file) {
  auto in = OIIO::ImageInput::open(file.string());
  if (!in) return {};
  const OIIO::ImageSpec& spec = in->spec();
  std::vector<float> v(size_t(spec.width) * spec.height * spec.nchannels);
  in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, v.data());
  return v;
}

// NaN (the AO channel's background) equals NaN here: the pictures are compared bit for bit.
bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

std::string frame(const std::string& view, int step) {
  return "f." + view + ".00000000" + std::to_string(step) + ".exr";
}

// Two views a step, with the depth and AO channels that the read-back fetches besides colour.
// `ao fragment`: drawn by the GPU's passes on any renderer (a software rasterizer's CPU shading
// takes only vertex_cones and no AO), so that the pictures are left on the GPU.
std::string deck_for(const fs::path& dir, int queue) {
  return "size 96 64 every 1 log none ao fragment views front 90 0 top 0 0 depth yes ao_channel "
         "yes queue " +
         std::to_string(queue) + "\noutput " + (dir / "f.*.exr").string() + "\n";
}

// Steps 0..4 of a lattice that moves a little each step; with `queue` > 0 checks that a step's
// frame is not written when its execute returns (it is on the GPU), that with `queue 1` the
// frame before it is (fetched and written at the next step, the queue's one frame in flight),
// that osao_flush delivers step 3 and osao_finalize step 4.
void run_moving_lattice(const fs::path& dir, int queue) {
  osao_context* c = osao::test::start(deck_for(dir, queue));
  ASSERT_TRUE(c);
  for (int step = 0; step < 5; ++step) {
    Lattice atoms(0.15 * step);
    osao_particles p = atoms.view();
    ASSERT_EQ(osao_execute(c, step, 0.1 * step, &p, &atoms.box), OSAO_OK) << osao_last_error(c);
    if (queue == 0) {
      EXPECT_TRUE(fs::exists(dir / frame("top", step))) << "queue 0 writes inside the step";
      continue;
    }
    EXPECT_FALSE(fs::exists(dir / frame("front", step))) << "step " << step << ": not deferred";
    if (queue == 1 && step > 0)
      EXPECT_TRUE(fs::exists(dir / frame("top", step - 1))) << "step " << step - 1 << " is late";
    if (step == 3) {
      ASSERT_EQ(osao_flush(c), OSAO_OK) << osao_last_error(c);
      EXPECT_TRUE(fs::exists(dir / frame("front", 3)) && fs::exists(dir / frame("top", 3)))
          << "osao_flush did not deliver the frame left on the GPU";
    }
  }
  ASSERT_EQ(osao_finalize(c), OSAO_OK);
}

TEST(ReadBack, DeferredFramesEqualThoseOfQueueZeroPixelForPixelInStepOrder) {
  const fs::path now = osao::test::fresh_dir("read_back_queue0");
  const fs::path later = osao::test::fresh_dir("read_back_queue2");
  const fs::path next = osao::test::fresh_dir("read_back_queue1");
  run_moving_lattice(now, 0);
  run_moving_lattice(later, 2);
  run_moving_lattice(next, 1);
  std::vector<std::string> expected;
  for (int step = 0; step < 5; ++step)
    for (const char* view : {"front", "top"}) expected.push_back(frame(view, step));
  EXPECT_EQ(manifest_files(now), expected);
  EXPECT_EQ(manifest_files(later), expected) << "frames lost or out of step order";
  EXPECT_EQ(manifest_files(next), expected) << "frames lost or out of step order";
  for (const std::string& f : expected) {
    const std::vector<float> a = channels(now / f);
    ASSERT_EQ(a.size(), size_t(96) * 64 * 6) << f << ": RGBA, Z and AO expected";
    EXPECT_TRUE(same_bits(a, channels(later / f))) << f << ": queue 2 differs from queue 0";
    EXPECT_TRUE(same_bits(a, channels(next / f))) << f << ": queue 1 differs from queue 0";
  }
  // The steps differ, so that equal files also mean the right step's picture in each.
  EXPECT_FALSE(same_bits(channels(later / frame("front", 0)), channels(later / frame("front", 1))));
}

// The ranks of one process, with the read-back agreement failing at the given calls (1: the
// first frame's first view), as a GL error in fetching a frame would.
class FailingReadBack : public osao::Ranks {
 public:
  explicit FailingReadBack(std::set<int> failing) : failing_(std::move(failing)) {}
  bool agree(const char* stage, bool ok, osao_status& status, std::string& why) override {
    if (std::string(stage) == "read back" && failing_.count(++calls_))
      ok = false, status = OSAO_ERROR_GL, why = "read back failure injected by the test";
    return Ranks::agree(stage, ok, status, why);
  }

 private:
  std::set<int> failing_;
  int calls_ = 0;
};

// `ao`: fragment for pictures left on the GPU (as deck_for), vertex_cones for those a software
// rasterizer's CPU shades.
osao_context* start_failing(const fs::path& dir, const std::string& policy, std::set<int> failing,
                            const std::string& ao = "fragment") {
  const std::string deck = "size 64 48 every 1 log none queue 2 ao " + ao + " on_error " + policy +
                           "\noutput " + (dir / "f.*.png").string() + "\n";
  osao_context* c = nullptr;
  EXPECT_EQ(osao::initialize_with(std::make_unique<FailingReadBack>(std::move(failing)), nullptr,
                                  deck.c_str(), &c),
            OSAO_OK)
      << osao_last_error(nullptr);
  return c;
}

std::string png(int step) {
  return "f.00000000" + std::to_string(step) + ".png";
}

TEST(ReadBack, UnderWarnAFailedDeferredFrameIsReportedWithItsOwnStepAndTheRunGoesOn) {
  const fs::path dir = osao::test::fresh_dir("read_back_fail_warn");
  osao_context* c = start_failing(dir, "warn", {2, 4});  // frames 1 and 3
  ASSERT_TRUE(c);
  osao::test::Reported reported;
  osao_set_error_callback(c, osao::test::on_error, &reported);
  Lattice atoms;
  osao_particles p = atoms.view();
  for (int step = 0; step < 4; ++step) {
    EXPECT_EQ(osao_execute(c, step, 0.0, &p, &atoms.box), OSAO_OK) << osao_last_error(c);
    // Frame 1's failure comes when it is fetched: at step 2.
    EXPECT_EQ(reported.calls, step < 2 ? 0 : 1) << reported.all;
  }
  EXPECT_NE(reported.last.find("step 1: read back failure injected"), std::string::npos)
      << reported.all;
  // The last frame's failure comes at finalize, with its step.
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  ASSERT_EQ(reported.calls, 2) << reported.all;
  EXPECT_NE(reported.last.find("step 3: read back failure injected"), std::string::npos)
      << reported.all;
  EXPECT_EQ(manifest_files(dir), (std::vector<std::string>{png(0), png(2)}));
}

TEST(ReadBack, UnderAbortAFailedDeferredFrameIsTheStatusOfTheCallThatFetchesIt) {
  const fs::path dir = osao::test::fresh_dir("read_back_fail_abort");
  osao_context* c = start_failing(dir, "abort", {2, 3});  // frames 1 and 3 (2 is not rendered)
  ASSERT_TRUE(c);
  Lattice atoms;
  osao_particles p = atoms.view();
  EXPECT_EQ(osao_execute(c, 0, 0.0, &p, &atoms.box), OSAO_OK);
  EXPECT_EQ(osao_execute(c, 1, 0.0, &p, &atoms.box), OSAO_OK);
  EXPECT_EQ(osao_execute(c, 2, 0.0, &p, &atoms.box), OSAO_ERROR_GL);
  EXPECT_NE(std::string(osao_last_error(c)).find("step 1: read back failure"), std::string::npos)
      << osao_last_error(c);
  osao_frame_report report{};
  ASSERT_EQ(osao_last_report(c, &report), OSAO_OK);
  EXPECT_EQ(report.step, 1);  // step 2 was not rendered: the abort came first
  EXPECT_TRUE(report.dropped);
  EXPECT_EQ(osao_execute(c, 3, 0.0, &p, &atoms.box), OSAO_OK);
  EXPECT_EQ(osao_flush(c), OSAO_ERROR_GL);
  EXPECT_NE(std::string(osao_last_error(c)).find("step 3: read back failure"), std::string::npos)
      << osao_last_error(c);
  EXPECT_EQ(osao_flush(c), OSAO_OK) << "nothing is left to fetch";
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  EXPECT_EQ(manifest_files(dir), std::vector<std::string>{png(0)});
}

// Pictures the CPU shaded (a software rasterizer's, the default AO) are finished when their
// step's execute returns: with a queue they go to the writer within that step (so they reach
// the disk a frame sooner), and a failure in handing them over is that step's.
TEST(ReadBack, PicturesTheCpuShadedGoToTheWriterWithinTheirOwnStep) {
  if (!osao::EglContext().is_software())
    GTEST_SKIP() << "the CPU shades frames only on a software rasterizer";
  const fs::path dir = osao::test::fresh_dir("read_back_cpu");
  osao_context* c = start_failing(dir, "abort", {2}, "vertex_cones");  // step 1's frame fails
  ASSERT_TRUE(c);
  Lattice atoms;
  osao_particles p = atoms.view();
  ASSERT_EQ(osao_execute(c, 0, 0.0, &p, &atoms.box), OSAO_OK) << osao_last_error(c);
  // No other call: the writer thread writes it (a frame left on the GPU would wait for the
  // next rendered step).
  for (int k = 0; k < 200 && !fs::exists(dir / png(0)); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_TRUE(fs::exists(dir / png(0))) << "step 0's frame was not handed over in its own step";
  EXPECT_EQ(osao_execute(c, 1, 0.0, &p, &atoms.box), OSAO_ERROR_GL);
  EXPECT_NE(std::string(osao_last_error(c)).find("step 1: read back failure"), std::string::npos)
      << osao_last_error(c);
  osao_frame_report report{};
  ASSERT_EQ(osao_last_report(c, &report), OSAO_OK);
  EXPECT_EQ(report.step, 1);
  EXPECT_TRUE(report.dropped);
  EXPECT_EQ(osao_execute(c, 2, 0.0, &p, &atoms.box), OSAO_OK) << osao_last_error(c);
  EXPECT_EQ(osao_flush(c), OSAO_OK) << osao_last_error(c);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  EXPECT_EQ(manifest_files(dir), (std::vector<std::string>{png(0), png(2)}));
}

}  // namespace
