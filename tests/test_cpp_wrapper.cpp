// The header-only C++ wrapper osao.hpp: rendered flags, files, deck errors as exceptions, moves.
#include <osao/osao.hpp>

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace {

// A fresh directory under the system temp dir, removed after each test.
class CppWrapper : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "osao_cpp_wrapper_XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  // Deck text rendering every second step into dir_/w.*.png at 64 x 48.
  std::string deck() const {
    return "every 2\noutput " + (dir_ / "w.*.png").string() + "\nsize 64 48\n";
  }
  // The file osao writes for `step` (the step zero-padded to 9 digits).
  fs::path frame(int step) const {
    std::string digits = std::to_string(step);
    return dir_ / ("w." + std::string(9 - digits.size(), '0') + digits + ".png");
  }

  fs::path dir_;
};

// 27 atoms on a 3 x 3 x 3 lattice of spacing 1.5, as LAMMPS x[i][3], with types 1..3.
struct Lattice {
  std::vector<double> xyz;
  std::vector<int32_t> type;
  Lattice() {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) {
          xyz.insert(xyz.end(), {1.5 * i + 0.75, 1.5 * j + 0.75, 1.5 * k + 0.75});
          type.push_back(1 + (i + j + k) % 3);
        }
  }
  size_t count() const { return type.size(); }
};

TEST_F(CppWrapper, RendersEverySecondStep) {
  Lattice lat;
  osao::sim::Box box({0, 0, 0}, {4.5, 4.5, 4.5});
  auto ctx = osao::sim::Context::from_text(deck());
  ASSERT_TRUE(ctx);
  for (int step = 0; step <= 4; ++step) {
    auto particles = osao::sim::Particles::aos(lat.xyz.data(), lat.count()).types(lat.type.data());
    bool rendered = ctx.execute(step, 0.01 * step, particles, box);
    EXPECT_EQ(rendered, step % 2 == 0) << "step " << step;
  }
  ctx.finalize();
  EXPECT_FALSE(ctx);
  for (int step = 0; step <= 4; ++step)
    EXPECT_EQ(fs::exists(frame(step)), step % 2 == 0) << frame(step);
}

// The log lines, the settings and the frame report reach C++ as they reach C, and the log
// handler survives a move of its Context.
TEST_F(CppWrapper, LogLinesSettingsAndTheReport) {
  Lattice lat;
  osao::sim::Box box({0, 0, 0}, {4.5, 4.5, 4.5});
  auto made = osao::sim::Context::from_text(deck() + "log none\nqueue 0\n");
  std::vector<std::string> lines;
  made.on_log([&](const char* line) { lines.push_back(line); });
  osao::sim::Context ctx = std::move(made);
  EXPECT_EQ(ctx.output(), (dir_ / "w.*.png").string());
  EXPECT_EQ(ctx.log(), "none");
  EXPECT_EQ(ctx.color_by(), "");
  EXPECT_EQ(ctx.every(), 2);
  std::vector<uint8_t> mask(lat.count(), 1);
  for (size_t i = 0; i < 7; ++i) mask[i] = 0;
  auto particles = osao::sim::Particles::aos(lat.xyz.data(), lat.count()).types(lat.type.data());
  ASSERT_TRUE(ctx.execute(2, 0.0, particles.mask(mask.data()), box));
  const osao::sim::Report r = ctx.last_report();
  EXPECT_EQ(r.step, 2);
  EXPECT_EQ(r.status, OSAO_OK);
  EXPECT_FALSE(r.dropped);
  EXPECT_EQ(r.particles, lat.count() - 7);  // what was drawn, after the mask
  EXPECT_EQ(r.file, frame(2).string());
  EXPECT_EQ(r.frames, 1);
  EXPECT_EQ(r.failures, 0);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].rfind("step 2: 20 particles, ms volume ", 0), 0u) << lines[0];
  ctx.finalize();
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_NE(lines[1].find("1 frames written, 0 failed"), std::string::npos) << lines[1];
}

// Per-particle opacity: 0 leaves a particle out; without it the next frame draws all.
TEST_F(CppWrapper, OpacityPerParticle) {
  Lattice lat;
  osao::sim::Box box({0, 0, 0}, {4.5, 4.5, 4.5});
  auto ctx = osao::sim::Context::from_text(deck() + "queue 0\n");
  std::vector<float> opacity(lat.count(), 0.5f);
  for (size_t i = 0; i < 5; ++i) opacity[i] = 0;
  auto particles = osao::sim::Particles::aos(lat.xyz.data(), lat.count()).types(lat.type.data());
  ASSERT_TRUE(ctx.execute(0, 0.0, osao::sim::Particles(particles).opacity(opacity.data()), box));
  EXPECT_EQ(ctx.last_report().particles, lat.count() - 5);
  ASSERT_TRUE(ctx.execute(2, 0.0, particles, box));
  EXPECT_EQ(ctx.last_report().particles, lat.count());
  ctx.finalize();
}

// finalize frees the context once: a second one throws and reaches no osao_finalize.
TEST_F(CppWrapper, ASecondFinalizeThrowsAndFreesNothing) {
  auto ctx = osao::sim::Context::from_text(deck());
  ctx.finalize();
  try {
    ctx.finalize();
    FAIL() << "a second finalize was accepted";
  } catch (const osao::sim::Error& e) {
    EXPECT_EQ(e.status(), OSAO_ERROR_ARGUMENT);
    EXPECT_NE(std::string(e.what()).find("finalize on an empty (moved-from or finalized)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(ctx);
}

// finalize from another thread than the one that made the context is refused (osao_finalize
// frees nothing there) and leaves the Context owning it, so that its own thread can finalize it.
TEST_F(CppWrapper, FinalizeFromAnotherThreadKeepsTheContext) {
  auto ctx = osao::sim::Context::from_text(deck());
  std::string what;
  osao_status status = OSAO_OK;
  std::thread([&] {
    try {
      ctx.finalize();
    } catch (const osao::sim::Error& e) {
      status = e.status();
      what = e.what();
    }
  }).join();
  EXPECT_EQ(status, OSAO_ERROR_ARGUMENT);
  EXPECT_NE(what.find("thread"), std::string::npos) << what;
  ASSERT_TRUE(ctx) << "the context was let go, never to be freed";
  EXPECT_NO_THROW(ctx.finalize());
  EXPECT_FALSE(ctx);
}

// A Context destroyed in another thread cannot finalize its context (osao refuses: its GL
// context is current in the thread that made it), which lives on, unowned; its handlers are
// freed and taken back from it, so that a later callback (here a refused call through the raw
// handle) does not call freed ones: it did (a use after free that AddressSanitizer reports).
TEST_F(CppWrapper, ADestroyedContextsHandlersAreNotCalledAfterwards) {
  auto ctx = osao::sim::Context::from_text(deck());
  const auto said = std::make_shared<std::vector<std::string>>();
  ctx.on_error([said](osao_status, const char* message) { said->push_back(message); });
  ctx.on_log([said](const char* line) { said->push_back(line); });
  osao_context* raw = ctx.get();
  std::thread([c = std::move(ctx)]() mutable { c = osao::sim::Context(nullptr); }).join();
  ASSERT_EQ(said->size(), 1u);  // the refusal, said through the handler while it lived
  EXPECT_NE(said->at(0).find("another thread"), std::string::npos) << said->at(0);
  EXPECT_EQ(said.use_count(), 1) << "the handlers were not freed";
  // A refused frame (`on_error warn`: OSAO_OK), said on stderr, not through the freed handler.
  EXPECT_EQ(osao_execute(raw, 0, 0, nullptr, nullptr), OSAO_OK);
  EXPECT_EQ(said->size(), 1u);
  EXPECT_EQ(osao_finalize(raw), OSAO_OK);  // its own thread can still free it
}

// finalize() from the context's own error handler: osao refuses it (the frame in progress needs
// the context), and the Context keeps it; it let it go, never to be freed, and stayed empty.
TEST_F(CppWrapper, FinalizeFromItsOwnErrorHandlerKeepsTheContext) {
  auto ctx = osao::sim::Context::from_text(deck() + "queue 0\n");
  Lattice atoms;
  osao_status status = OSAO_OK;
  std::string what;
  ctx.on_error([&](osao_status, const char*) {
    try {
      ctx.finalize();
    } catch (const osao::sim::Error& e) {
      status = e.status();
      what = e.what();
    }
  });
  atoms.xyz[0] = std::nan("");  // a warning inside the frame: the handler runs there
  EXPECT_TRUE(ctx.execute(0, 0.0, osao::sim::Particles::aos(atoms.xyz.data(), atoms.count())));
  EXPECT_EQ(status, OSAO_ERROR_ARGUMENT);
  EXPECT_NE(what.find("in progress"), std::string::npos) << what;
  ASSERT_TRUE(ctx) << "the context was let go, never to be freed";
  EXPECT_TRUE(fs::exists(frame(0)));
  ctx.on_error(nullptr);
  EXPECT_NO_THROW(ctx.finalize());
  EXPECT_FALSE(ctx);
}

TEST_F(CppWrapper, SoaFloatsWithoutBox) {
  std::vector<float> x{0, 1, 2, 3}, y{0, 1, 0, 1}, z{0, 0, 1, 1};
  auto ctx = osao::sim::Context::from_text(deck());
  EXPECT_TRUE(
      ctx.execute(6, 0.0, osao::sim::Particles::soa(x.data(), y.data(), z.data(), x.size())));
  EXPECT_FALSE(
      ctx.execute(7, 0.0, osao::sim::Particles::soa(x.data(), y.data(), z.data(), x.size())));
  ctx.finalize();
  EXPECT_TRUE(fs::exists(frame(6)));
}

TEST_F(CppWrapper, InvalidDeckThrowsDeckError) {
  try {
    osao::sim::Context::from_text(deck() + "zom 2\n");
    FAIL() << "an unknown keyword was accepted";
  } catch (const osao::sim::Error& e) {
    EXPECT_EQ(e.status(), OSAO_ERROR_DECK);
    EXPECT_NE(std::string(e.what()).find("zom"), std::string::npos) << e.what();
  }
}

TEST_F(CppWrapper, MissingDeckFileThrows) {
  EXPECT_THROW(osao::sim::Context::from_file((dir_ / "no_such.deck").string()), osao::sim::Error);
}

TEST_F(CppWrapper, MoveTransfersOwnership) {
  Lattice lat;
  auto particles = osao::sim::Particles::aos(lat.xyz.data(), lat.count());
  auto a = osao::sim::Context::from_text(deck());
  osao_context* handle = a.get();
  osao::sim::Context b(std::move(a));
  EXPECT_FALSE(a);
  EXPECT_EQ(b.get(), handle);
  EXPECT_TRUE(b.execute(0, 0.0, particles));
  try {
    a.execute(2, 0.0, particles);
    FAIL() << "a moved-from context executed";
  } catch (const osao::sim::Error& e) {
    EXPECT_EQ(e.status(), OSAO_ERROR_ARGUMENT);
  }
  osao::sim::Context c(nullptr);
  c = std::move(b);  // move assignment
  EXPECT_FALSE(b);
  EXPECT_EQ(c.get(), handle);
  EXPECT_TRUE(c.execute(2, 0.0, particles));
  std::vector<osao::sim::Context> contexts;
  contexts.push_back(std::move(c));  // destroyed (finalized) at the end of the test
  EXPECT_FALSE(contexts[0].execute(3, 0.0, particles));
  contexts[0].flush();  // the frames are written behind the run: all in place now
  EXPECT_TRUE(fs::exists(frame(0)));
  EXPECT_TRUE(fs::exists(frame(2)));
  EXPECT_TRUE(contexts[0]);  // and the context goes on
}

// Five particles without positions: a bad particle description on a rendered step.
osao::sim::Particles no_positions() {
  return osao::sim::Particles::aos(static_cast<const double*>(nullptr), 5);
}

TEST_F(CppWrapper, FailedFrameWithOnErrorWarnGoesOn) {
  auto ctx = osao::sim::Context::from_text(deck());
  std::vector<osao_status> seen;
  ctx.on_error([&](osao_status s, const char*) { seen.push_back(s); });
  EXPECT_TRUE(ctx.execute(0, 0.0, no_positions()));  // reported, skipped, no exception
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back(), OSAO_ERROR_ARGUMENT);
  EXPECT_FALSE(ctx.message().empty());
  ctx.on_error(nullptr);  // removing the handler is allowed
  EXPECT_TRUE(ctx.execute(2, 0.0, no_positions()));
  EXPECT_EQ(seen.size(), 1u);
}

TEST_F(CppWrapper, FailedFrameWithOnErrorAbortThrows) {
  auto ctx = osao::sim::Context::from_text(deck() + "on_error abort\n");
  try {
    ctx.execute(0, 0.0, no_positions());
    FAIL() << "particles without positions were accepted";
  } catch (const osao::sim::Error& e) {
    EXPECT_EQ(e.status(), OSAO_ERROR_ARGUMENT);
    EXPECT_NE(std::string(e.what()).find("NULL"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(ctx.execute(1, 0.0, no_positions()));  // still usable: not a frame, skipped
}

// The builder only describes the arrays: pointers and strides as the C API documents them.
TEST(CppWrapperParticles, DescribesArraysInPlace) {
  double x[4][3] = {};
  int32_t t[4] = {1, 2, 1, 2};
  double r[4] = {0.5, 0.6, 0.7, 0.8};
  uint8_t m[4] = {1, 0, 1, 1};
  auto p = osao::sim::Particles::aos(&x[0][0], 4).types(t).radii(r).mask(m);
  const osao_particles& c = p.c();
  EXPECT_EQ(c.count, 4u);
  EXPECT_EQ(c.real, OSAO_FLOAT64);
  EXPECT_EQ(c.x, &x[0][0]);
  EXPECT_EQ(c.y, &x[0][1]);
  EXPECT_EQ(c.z, &x[0][2]);
  EXPECT_EQ(c.position_stride, 24u);
  EXPECT_EQ(c.type, t);
  EXPECT_EQ(c.type_stride, sizeof(int32_t));
  EXPECT_EQ(c.radius, r);
  EXPECT_EQ(c.mask, m);
  EXPECT_EQ(c.scalar, nullptr);

  float fx[2] = {0, 1}, fy[2] = {0, 1}, fz[2] = {0, 1}, fs_[2] = {3, 4};
  auto q = osao::sim::Particles::soa(fx, fy, fz, 2).scalars(fs_);
  EXPECT_EQ(q.c().real, OSAO_FLOAT32);
  EXPECT_EQ(q.c().position_stride, sizeof(float));
  EXPECT_EQ(q.c().scalar, fs_);
  EXPECT_THROW(q.radii(r), osao::sim::Error);                   // double radii, float positions
  EXPECT_THROW(p.types(osao::sim::Strided<int32_t>::of(t, 3)),  // too few for 4 particles
               osao::sim::Error);

  struct Atom {
    double pos[3];
    int32_t type;
  } atoms[3] = {};
  auto s = osao::sim::Particles::strided(
               osao::sim::Strided<double>::of(&atoms[0].pos[0], 3, sizeof(Atom)),
               osao::sim::Strided<double>::of(&atoms[0].pos[1], 3, sizeof(Atom)),
               osao::sim::Strided<double>::of(&atoms[0].pos[2], 3, sizeof(Atom)))
               .types(osao::sim::Strided<int32_t>::of(&atoms[0].type, 3, sizeof(Atom)));
  EXPECT_EQ(s.c().position_stride, sizeof(Atom));
  EXPECT_EQ(s.c().type_stride, sizeof(Atom));
  osao::sim::Strided<double> view =
      osao::sim::Strided<double>::of(&atoms[0].pos[1], 3, sizeof(Atom));
  atoms[2].pos[1] = 7;
  EXPECT_EQ(view[2], 7);
  EXPECT_EQ(view.size(), 3u);
}

TEST(CppWrapperBox, MirrorsTheCStruct) {
  double lo[3] = {-1, -2, -3}, hi[3] = {1, 2, 3};
  osao::sim::Box b(lo, hi, {true, false, true});
  EXPECT_EQ(b.c().lo[1], -2);
  EXPECT_EQ(b.c().hi[2], 3);
  EXPECT_EQ(b.c().periodic[0], 1);
  EXPECT_EQ(b.c().periodic[1], 0);
}

TEST(CppWrapperError, CarriesStatusAndMessage) {
  osao::sim::Error e(OSAO_ERROR_IO, "cannot write");
  EXPECT_EQ(e.status(), OSAO_ERROR_IO);
  EXPECT_STREQ(e.what(), "cannot write");
  EXPECT_STREQ(osao::sim::status_name(OSAO_ERROR_DECK), "OSAO_ERROR_DECK");
}

}  // namespace
