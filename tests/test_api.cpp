// The C API as a simulation uses it: schedule, zero-copy particle descriptions, the image
// stream and its manifest, and the failure policy.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "api_util.h"
#include "osao/osao.h"
#include "osao/osao_query.h"
#include "palette.h"
#include "test_util.h"

namespace {

using osao::test::kAddressSanitizer;

namespace fs = std::filesystem;
using osao::test::compare_images;
using osao::test::Lattice;
using osao::test::manifest_files;
using osao::test::on_error;
using osao::test::pixels;
using osao::test::Reported;
using osao::test::start;
using osao::test::Tolerance;

std::string deck_for(const fs::path& dir, const std::string& extra = "") {
  return "size 96 64 log none\noutput " + (dir / "f.*.png").string() + "\n" + extra;
}

TEST(Api, EveryRendersExactlyTheScheduledStepsAndTheManifestListsThem) {
  fs::path d = osao::test::fresh_dir("api_every");
  osao_context* c = start(deck_for(d, "every 3\n"));
  ASSERT_TRUE(c);
  Lattice atoms;
  osao_particles p = atoms.view();
  std::vector<std::string> expected;
  for (int64_t step = 0; step <= 10; ++step) {
    osao_status s = osao_execute(c, step, 0.005 * step, &p, &atoms.box);
    EXPECT_EQ(s, step % 3 == 0 ? OSAO_OK : OSAO_SKIPPED) << step;
    if (step % 3 == 0) expected.push_back("f.00000000" + std::to_string(step) + ".png");
  }
  // Skipped steps do not look at the particles at all.
  EXPECT_EQ(osao_execute(c, 11, 0, nullptr, nullptr), OSAO_SKIPPED);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  std::vector<std::string> present;
  for (const auto& e : fs::directory_iterator(d))
    if (e.path().extension() == ".png") present.push_back(e.path().filename().string());
  std::sort(present.begin(), present.end());
  EXPECT_EQ(present, expected);
  EXPECT_EQ(manifest_files(d), expected);
  std::ifstream in(osao::test::manifest_of(d));
  std::string first;
  std::getline(in, first);
  EXPECT_NE(first.find("\"step\":0,"), std::string::npos) << first;
  EXPECT_NE(first.find("\"particles\":216"), std::string::npos) << first;
  EXPECT_NE(first.find("\"ms\":{\"volume\":"), std::string::npos) << first;
}

TEST(Api, FloatDoubleAosAndSoaGiveTheSameImage) {
  fs::path d = osao::test::fresh_dir("api_layouts");
  Lattice atoms;
  const size_t n = atoms.type.size();
  std::vector<float> xf(n), yf(n), zf(n);
  std::vector<double> xd(n), yd(n), zd(n);
  std::vector<float> aos_f(3 * n);
  for (size_t i = 0; i < n; ++i) {
    xd[i] = xf[i] = float(atoms.xyz[3 * i]);
    yd[i] = yf[i] = float(atoms.xyz[3 * i + 1]);
    zd[i] = zf[i] = float(atoms.xyz[3 * i + 2]);
    for (int a = 0; a < 3; ++a) aos_f[3 * i + a] = float(atoms.xyz[3 * i + a]);
  }
  osao_context* c = start(deck_for(d, "every 1\n"));
  ASSERT_TRUE(c);
  osao_particles p = atoms.view();
  ASSERT_EQ(osao_execute(c, 0, 0, &p, &atoms.box), OSAO_OK);  // double AoS
  p.real = OSAO_FLOAT32;
  p.x = aos_f.data(), p.y = aos_f.data() + 1, p.z = aos_f.data() + 2, p.position_stride = 12;
  ASSERT_EQ(osao_execute(c, 1, 0, &p, &atoms.box), OSAO_OK);  // float AoS
  p.x = xf.data(), p.y = yf.data(), p.z = zf.data(), p.position_stride = 4;
  ASSERT_EQ(osao_execute(c, 2, 0, &p, &atoms.box), OSAO_OK);  // float SoA
  p.real = OSAO_FLOAT64;
  p.x = xd.data(), p.y = yd.data(), p.z = zd.data(), p.position_stride = 8;
  ASSERT_EQ(osao_execute(c, 3, 0, &p, &atoms.box), OSAO_OK);  // double SoA
  osao_finalize(c);
  // The lattice is exact in float: every layout gives the very same pixels (tolerance 0).
  for (const char* f : {"f.000000001.png", "f.000000002.png", "f.000000003.png"}) {
    const auto r = compare_images(d / "f.000000000.png", d / f, Tolerance{0, 0});
    EXPECT_TRUE(r.passed) << r.message;
  }
}

TEST(Api, NoCopyOfTheParticlesOutlivesExecute) {
  fs::path d = osao::test::fresh_dir("api_nocopy");
  osao_context* c = start(deck_for(d, "every 1\n"));
  ASSERT_TRUE(c);
  {
    // Frame 0 from arrays that are freed (and their memory reused) right after the call.
    auto first = std::make_unique<Lattice>(0.0);
    osao_particles p = first->view();
    ASSERT_EQ(osao_execute(c, 0, 0, &p, &first->box), OSAO_OK);
    std::fill(first->xyz.begin(), first->xyz.end(), std::nan(""));
  }
  Lattice moved(0.3);
  osao_particles p = moved.view();
  ASSERT_EQ(osao_execute(c, 1, 0, &p, &moved.box), OSAO_OK);
  osao_finalize(c);
  // Frame 1 is exactly what a fresh context makes of the moved lattice alone.
  fs::path e = osao::test::fresh_dir("api_nocopy_fresh");
  osao_context* fresh = start(deck_for(e, "every 1\n"));
  ASSERT_EQ(osao_execute(fresh, 1, 0, &p, &moved.box), OSAO_OK);
  osao_finalize(fresh);
  const auto r = compare_images(e / "f.000000001.png", d / "f.000000001.png", Tolerance{0, 0});
  EXPECT_TRUE(r.passed) << r.message;
  EXPECT_NE(pixels(d / "f.000000001.png"), pixels(d / "f.000000000.png"));
}

TEST(Api, MaskAndScalarColouring) {
  fs::path d = osao::test::fresh_dir("api_mask");
  osao_context* c = start(deck_for(d, "every 1\ncolor_by scalar coolwarm 0 1\n"));
  ASSERT_TRUE(c);
  Lattice atoms;
  osao_particles p = atoms.view();
  EXPECT_EQ(osao_execute(c, 0, 0, &p, &atoms.box), OSAO_OK);  // warn: skipped, reported
  EXPECT_NE(std::string(osao_last_error(c)).find("osao_particles.scalar is NULL"),
            std::string::npos);
  std::vector<double> scalar(atoms.type.size());
  for (size_t i = 0; i < scalar.size(); ++i) scalar[i] = double(i) / scalar.size();
  std::vector<uint8_t> none(atoms.type.size(), 0);
  p.scalar = scalar.data(), p.scalar_stride = 8;
  ASSERT_EQ(osao_execute(c, 1, 0, &p, &atoms.box), OSAO_OK);
  p.mask = none.data(), p.mask_stride = 1;
  ASSERT_EQ(osao_execute(c, 2, 0, &p, &atoms.box), OSAO_OK);
  osao_finalize(c);
  auto coloured = pixels(d / "f.000000001.png");
  const osao::test::Picture masked = osao::test::read_picture(d / "f.000000002.png");
  ASSERT_FALSE(coloured.empty());
  ASSERT_FALSE(masked.data.empty());
  size_t lit = 0;  // the colour channels: the default background is black
  for (size_t i = 0; i < masked.data.size(); ++i)
    lit += masked.data[i] != 0 && int(i % size_t(masked.channels)) < 3;
  EXPECT_EQ(lit, 0u);  // every particle masked out: background only
  EXPECT_FALSE(fs::exists(d / "f.000000000.png"));
}

// A frame whose particles are all removed (here by the mask) is the background alone, and the
// run says so once: a black movie with "0 particles" in each line was the only sign.
TEST(Api, AFrameWithNoParticleDrawnIsSaidOnce) {
  fs::path d = osao::test::fresh_dir("api_none_drawn");
  osao_context* c = start(deck_for(d, "every 1\n"));
  ASSERT_TRUE(c);
  Reported said;
  osao_set_error_callback(c, on_error, &said);
  Lattice atoms;
  std::vector<uint8_t> none(atoms.type.size(), 0);
  osao_particles p = atoms.view();
  p.mask = none.data(), p.mask_stride = 1;
  for (int step = 0; step < 3; ++step) EXPECT_EQ(osao_execute(c, step, 0, &p, &atoms.box), OSAO_OK);
  osao_particles empty = atoms.view();
  empty.count = 0;  // nothing handed over (a deck before its atoms are made): nothing to say
  EXPECT_EQ(osao_execute(c, 3, 0, &empty, &atoms.box), OSAO_OK);
  osao_finalize(c);
  EXPECT_EQ(said.calls, 1) << said.all;
  EXPECT_NE(said.last.find("step 0: none of the 216 particles is drawn"), std::string::npos)
      << said.last;
  EXPECT_TRUE(fs::exists(d / "f.000000002.png"));
}

// The median colour of a 96x64 picture's lit pixels (flat shading, no AO: each sphere its
// colour).
std::array<double, 3> median_lit(const std::vector<uint8_t>& px) {
  std::array<std::vector<uint8_t>, 3> lit;
  const size_t channels = px.size() / (96 * 64);
  for (size_t i = 0; channels >= 3 && i + channels <= px.size(); i += channels)
    if (px[i] || px[i + 1] || px[i + 2])
      for (int k = 0; k < 3; ++k) lit[k].push_back(px[i + k]);
  std::array<double, 3> median{};
  for (int k = 0; k < 3 && !lit[k].empty(); ++k) {
    std::nth_element(lit[k].begin(), lit[k].begin() + lit[k].size() / 2, lit[k].end());
    median[k] = lit[k][lit[k].size() / 2];
  }
  return median;
}

// color_by MIN MAX puts MIN at the map's low end, MAX at its high end and the middle between:
// the whole map is used (a halved scale drew MAX in the middle, half the map never shown).
TEST(Api, ColorByPutsTheRangeOnTheWholeMap) {
  Lattice atoms;
  std::vector<double> scalar(atoms.type.size());
  for (double t : {0.0, 0.25, 0.5, 0.75, 1.0}) {
    fs::path d = osao::test::fresh_dir("api_color_by_range");
    osao_context* c =
        start(deck_for(d, "every 1 box no ao off shade color color_by scalar viridis -2 6\n"));
    ASSERT_TRUE(c);
    std::fill(scalar.begin(), scalar.end(), -2 + 8 * t);
    osao_particles p = atoms.view();
    p.scalar = scalar.data(), p.scalar_stride = 8;
    ASSERT_EQ(osao_execute(c, 0, 0, &p, &atoms.box), OSAO_OK);
    osao_finalize(c);
    const auto got = median_lit(pixels(d / "f.000000000.png"));
    const osao::Rgb want = osao::colormap_color(osao::Colormap::viridis, t);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], want[k] * 255, 4) << t << " " << k;
  }
}

// color_by values the map cannot place: NaN and infinite ones are drawn grey (the map's low end
// would fake a value) and said once; all one value, however large, takes the map's middle (it
// took the low end above 2^53, where min - 1 == min); sentinels far larger than the rest
// (+-1.7e308) neither overflow the auto range (all took the low end) nor stretch it.
TEST(Api, ColorByValuesThatAreNoNumberAllOneOrFarApart) {
  Lattice atoms;
  std::vector<double> scalar(atoms.type.size());
  auto frames = [&](const std::string& name, std::vector<std::string>* lines, Reported* said) {
    fs::path d = osao::test::fresh_dir(name);
    osao_context* c =
        start(deck_for(d, "every 1 box no ao off shade color color_by scalar viridis auto\n"));
    if (!c) return std::array<double, 3>{};
    if (lines)
      osao_set_log_callback(
          c,
          [](const char* line, void* to) {
            static_cast<std::vector<std::string>*>(to)->push_back(line);
          },
          lines);
    if (said) osao_set_error_callback(c, on_error, said);
    osao_particles p = atoms.view();
    p.scalar = scalar.data(), p.scalar_stride = 8;
    for (int step = 0; step < 2; ++step)
      EXPECT_EQ(osao_execute(c, step, 0, &p, &atoms.box), OSAO_OK);
    osao_finalize(c);
    return median_lit(pixels(d / "f.000000001.png"));
  };
  const osao::Rgb middle = osao::colormap_color(osao::Colormap::viridis, 128 / 255.0f);
  for (double value : {double(NAN), double(INFINITY), 1e20}) {
    std::fill(scalar.begin(), scalar.end(), value);
    Reported said;
    const auto got = frames("api_color_by_one", nullptr, &said);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(got[k], std::isfinite(value) ? middle[k] * 255 : 127.5, 3) << value << " " << k;
    EXPECT_EQ(said.calls, std::isfinite(value) ? 0 : 1) << said.all;
    if (!std::isfinite(value))
      EXPECT_NE(said.last.find("216 particles have a color_by value that is NaN or infinite and "
                               "are drawn grey, a colour the map never takes"),
                std::string::npos)
          << said.last;
  }
  for (size_t i = 0; i < scalar.size(); ++i) scalar[i] = double(i % 10);
  scalar[0] = 1.7e308, scalar[1] = -1.7e308;
  std::vector<std::string> lines;
  frames("api_color_by_sentinels", &lines, nullptr);
  std::string range;
  for (const std::string& l : lines)
    if (l.find("auto: range") != std::string::npos) range = l;
  EXPECT_NE(range.find("range 0 .. 9"), std::string::npos) << range;
  // Values alike but for their rounding (1 and the next double), and one far off: alike, so the
  // whole range (the bins split 1 from 1 + 2^-52, a range of 1 .. 1 and the atoms at random).
  for (size_t i = 0; i < scalar.size(); ++i) scalar[i] = i % 2 ? std::nextafter(1.0, 2.0) : 1.0;
  scalar[7] = 2;
  lines.clear();
  frames("api_color_by_alike", &lines, nullptr);
  range.clear();
  for (const std::string& l : lines)
    if (l.find("auto: range") != std::string::npos) range = l;
  EXPECT_NE(range.find("range 1 .. 2 "), std::string::npos) << range;
}

TEST(Api, DeckErrorsAreReportedAtInitialize) {
  osao_context* c = reinterpret_cast<osao_context*>(1);
  EXPECT_EQ(osao_initialize(nullptr, "size 64 64\nzom 2\n", OSAO_NO_MPI, &c), OSAO_ERROR_DECK);
  EXPECT_EQ(c, nullptr);
  EXPECT_EQ(std::string(osao_last_error(nullptr)),
            "unknown keyword 'zom' at deck text:2:1; did you mean 'zoom'?");
  EXPECT_EQ(osao_initialize("/nonexistent/run.deck", nullptr, OSAO_NO_MPI, &c), OSAO_ERROR_DECK);
  EXPECT_NE(std::string(osao_last_error(nullptr)).find("/nonexistent/run.deck"), std::string::npos);
  EXPECT_EQ(osao_initialize(nullptr, nullptr, OSAO_NO_MPI, &c), OSAO_ERROR_ARGUMENT);
  // A deck file names itself and its line in messages.
  fs::path d = osao::test::fresh_dir("api_deckfile");
  std::ofstream(d / "run.deck") << "# render settings\nsize 64 64\nview 60 30 zoom abc\n";
  EXPECT_EQ(osao_initialize((d / "run.deck").c_str(), nullptr, OSAO_NO_MPI, &c), OSAO_ERROR_DECK);
  EXPECT_NE(std::string(osao_last_error(nullptr)).find("run.deck:3:17"), std::string::npos)
      << osao_last_error(nullptr);
}

TEST(Api, UnwritableOutputIsAnErrorAtInitialize) {
  fs::path d = osao::test::fresh_dir("api_unwritable");
  std::ofstream(d / "blocker") << "a file where a directory should be";
  osao_context* c = nullptr;
  std::string deck = "output " + (d / "blocker" / "f.*.png").string() + "\n";
  EXPECT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_ERROR_IO);
  EXPECT_NE(std::string(osao_last_error(nullptr)).find("cannot create the output directory"),
            std::string::npos)
      << osao_last_error(nullptr);
  // A file is named as one (it was "not a regular file").
  EXPECT_NE(std::string(osao_last_error(nullptr)).find("it is a regular file, not a directory"),
            std::string::npos)
      << osao_last_error(nullptr);
}

TEST(Api, FailedFramesAreSkippedUnderWarnAndReturnedUnderAbort) {
  for (const char* policy : {"warn", "abort"}) {
    fs::path d = osao::test::fresh_dir(std::string("api_policy_") + policy);
    // `color_by scalar` without scalars: every frame fails in the rendering stage.
    osao_context* c =
        start(deck_for(d, "every 1 max_failures 2 color_by scalar coolwarm 0 1 on_error " +
                              std::string(policy) + "\n"));
    ASSERT_TRUE(c);
    Reported reported;
    osao_set_error_callback(c, on_error, &reported);
    Lattice atoms;
    osao_particles p = atoms.view();
    osao_status s = osao_execute(c, 0, 0, &p, &atoms.box);
    if (std::string(policy) == "abort") {
      EXPECT_EQ(s, OSAO_ERROR_ARGUMENT);
      EXPECT_NE(std::string(osao_last_error(c)).find("step 0: the deck says `color_by scalar`"),
                std::string::npos)
          << osao_last_error(c);
    } else {
      EXPECT_EQ(s, OSAO_OK);
      EXPECT_EQ(osao_execute(c, 1, 0, &p, &atoms.box), OSAO_OK);
      // Two failures in a row (max_failures 2): rendering is off, the run goes on.
      EXPECT_EQ(osao_execute(c, 2, 0, &p, &atoms.box), OSAO_SKIPPED);
      EXPECT_NE(reported.last.find("rendering switched off"), std::string::npos) << reported.last;
      EXPECT_EQ(reported.calls, 3);
    }
    EXPECT_GE(reported.calls, 1);
    osao_finalize(c);
    for (const auto& e : fs::directory_iterator(d)) EXPECT_NE(e.path().extension(), ".png");
  }
}

TEST(Api, BadArgumentsAreRefusedNotCrashed) {
  fs::path d = osao::test::fresh_dir("api_args");
  osao_context* c = start(deck_for(d, "every 1 on_error abort\n"));
  ASSERT_TRUE(c);
  Lattice atoms;
  osao_particles p = atoms.view();
  p.x = nullptr;
  EXPECT_EQ(osao_execute(c, 0, 0, &p, &atoms.box), OSAO_ERROR_ARGUMENT);
  p = atoms.view();
  p.position_stride = 2;
  EXPECT_EQ(osao_execute(c, 1, 0, &p, &atoms.box), OSAO_ERROR_ARGUMENT);
  p = atoms.view();
  osao_box bad = atoms.box;
  bad.hi[1] = -1;
  EXPECT_EQ(osao_execute(c, 2, 0, &p, &bad), OSAO_ERROR_ARGUMENT);
  EXPECT_NE(std::string(osao_last_error(c)).find("axis 1"), std::string::npos);
  bad = atoms.box;  // a point: the picture framed on nothing
  for (int a = 0; a < 3; ++a) bad.lo[a] = bad.hi[a] = 0;
  EXPECT_EQ(osao_execute(c, 2, 0, &p, &bad), OSAO_ERROR_ARGUMENT);
  EXPECT_NE(std::string(osao_last_error(c)).find("lo == hi on every axis"), std::string::npos)
      << osao_last_error(c);
  EXPECT_EQ(osao_execute(c, -1, 0, &p, &atoms.box), OSAO_ERROR_ARGUMENT);
  EXPECT_NE(std::string(osao_last_error(c)).find("step -1 is negative"), std::string::npos)
      << osao_last_error(c);
  EXPECT_EQ(osao_execute(nullptr, 0, 0, &p, &atoms.box), OSAO_ERROR_ARGUMENT);
  EXPECT_NE(std::string(osao_last_error(nullptr))
                .find("osao_execute: the context is NULL: call osao_initialize first"),
            std::string::npos)
      << osao_last_error(nullptr);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  EXPECT_EQ(osao_finalize(nullptr), OSAO_OK);
  // The NULL context a failed osao_initialize left: its reason said again at each call.
  osao_context* failed = nullptr;
  EXPECT_EQ(osao_initialize(nullptr, "every 0\n", OSAO_NO_MPI, &failed), OSAO_ERROR_DECK);
  const std::string reason = osao_last_error(nullptr);
  EXPECT_EQ(osao_execute(failed, 0, 0, &p, &atoms.box), OSAO_ERROR_ARGUMENT);
  EXPECT_NE(std::string(osao_last_error(nullptr)).find("osao_initialize failed (" + reason + ")"),
            std::string::npos)
      << osao_last_error(nullptr);
  EXPECT_EQ(osao_set_value(failed, "e", 1), OSAO_ERROR_ARGUMENT);
  EXPECT_EQ(std::string(osao_last_error(nullptr)).find("osao_set_value: the context is NULL"), 0u);
  for (const auto& e : fs::directory_iterator(d))  // nothing drawn for any of them
    EXPECT_EQ(e.path().filename().string().find("-0"), std::string::npos) << e.path();
  // Whatever `every` says: -1 is no multiple of 100, and is refused all the same.
  c = start(deck_for(d, "every 100 on_error abort\n"));
  ASSERT_TRUE(c);
  EXPECT_EQ(osao_execute(c, -1, 0, &p, &atoms.box), OSAO_ERROR_ARGUMENT);
  EXPECT_EQ(osao_execute(c, 1, 0, &p, &atoms.box), OSAO_SKIPPED);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
}

// A bad enum value is refused without undefined behaviour (UBSan, in scripts/check, flags a
// load of it through the enum type), and a count that cannot be allocated is the caller's
// argument, said as such.
TEST(Api, BadEnumValuesAndUnallocatableCountsAreArgumentErrors) {
  fs::path d = osao::test::fresh_dir("api_enum_count");
  osao_context* c = start(deck_for(d, "every 1 on_error abort\n"));
  ASSERT_TRUE(c);
  Lattice atoms;
  osao_particles p = atoms.view();
  const int seven = 7;  // as a caller's uninitialized or mistyped field would hold
  static_assert(sizeof(p.real) == sizeof(seven), "osao_real is an int-sized enum");
  std::memcpy(&p.real, &seven, sizeof seven);
  EXPECT_EQ(osao_execute(c, 0, 0, &p, &atoms.box), OSAO_ERROR_ARGUMENT);
  EXPECT_EQ(std::string(osao_last_error(c)),
            "step 0: osao_particles.real must be OSAO_FLOAT64 or OSAO_FLOAT32");
  // Positions for 216 particles, a count of 2^52 (types and radii NULL: nothing is read before
  // the staging buffer is allocated). Within the address space at 24 bytes a particle: a count
  // past it is refused before (ACountNoArrayHoldsIsRefusedBeforeTheArraysAreRead). Not under
  // AddressSanitizer (scripts/check), whose allocator ends the process on a request it cannot
  // meet where the system's fails it with std::bad_alloc, and every count within the address
  // space is one a vector of spheres may ask for.
  if (!kAddressSanitizer) {
    p = atoms.view();
    p.type = nullptr;
    p.count = size_t(1) << 52;
    EXPECT_EQ(osao_execute(c, 1, 0, &p, &atoms.box), OSAO_ERROR_ARGUMENT);
    EXPECT_EQ(std::string(osao_last_error(c)),
              "step 1: cannot allocate memory for 4503599627370496 particles "
              "(osao_particles.count); is the count right? If it is, this process is short of "
              "memory: the frame is dropped");
  }
  p = atoms.view();
  EXPECT_EQ(osao_execute(c, 2, 0, &p, &atoms.box), OSAO_OK) << osao_last_error(c);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
}

// A negative count converted to size_t (int n = -1; p.count = n) with every array given: refused
// before anything reads the arrays. It read them across the whole count (the radius sample) and
// ended the process (SIGSEGV).
TEST(Api, ACountNoArrayHoldsIsRefusedBeforeTheArraysAreRead) {
  fs::path d = osao::test::fresh_dir("api_count_wrapped");
  osao_context* c = start(deck_for(d, "every 1 on_error abort\n"));
  ASSERT_TRUE(c);
  Lattice atoms;
  for (size_t count : {SIZE_MAX, SIZE_MAX / 2, size_t(UINT32_MAX) << 32}) {
    osao_particles p = atoms.view();
    p.count = count;
    EXPECT_EQ(osao_execute(c, 0, 0, &p, &atoms.box), OSAO_ERROR_ARGUMENT) << count;
    EXPECT_EQ(std::string(osao_last_error(c)),
              "step 0: osao_particles.count (" + std::to_string(count) +
                  ") is more particles than memory holds: its x array, 24 bytes apart, would "
                  "reach past the end of the address space (a negative count converted to "
                  "size_t?); is the count right?");
  }
  // The ghosts of bonds count too: the positions must hold them.
  osao_particles p = atoms.view();
  const int32_t pair[2] = {0, 1};
  osao_bonds bonds{};
  bonds.count = 1, bonds.atoms = pair, bonds.stride = 8;
  bonds.ghost_count = INT32_MAX;
  p.count = SIZE_MAX - 10;
  EXPECT_EQ(osao_execute_bonded(c, 1, 0, &p, &bonds, &atoms.box), OSAO_ERROR_ARGUMENT);
  EXPECT_NE(std::string(osao_last_error(c)).find("overflow size_t"), std::string::npos)
      << osao_last_error(c);
  p = atoms.view();
  EXPECT_EQ(osao_execute(c, 2, 0, &p, &atoms.box), OSAO_OK) << osao_last_error(c);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
}

// A host's callback that calls back into osao on the same context: a finalize there freed the
// context under the frame being drawn (SIGSEGV), an execute there drew its own particles into
// the frame on its way (step 0's pictures, both views, were those of the inner step). Refused
// now, the context and the frame left as they are, the last error saying why.
struct Reentry {
  osao_context* c = nullptr;
  osao_particles other{};
  osao_box box{};
  osao_status inner_execute = OSAO_OK, inner_flush = OSAO_OK, inner_finalize = OSAO_OK;
  std::string inner_error;
  int calls = 0;
};

void call_back_in(osao_status, const char*, void* user) {
  auto* r = static_cast<Reentry*>(user);
  if (r->calls++ > 0) return;
  r->inner_execute = osao_execute(r->c, 100, 0, &r->other, &r->box);
  r->inner_error = osao_last_error(r->c);
  r->inner_flush = osao_flush(r->c);
  r->inner_finalize = osao_finalize(r->c);
}

// A callback that throws (C++ through the C API) is caught where osao calls it, said, and called
// no more: the exception unwound the frame and the call returned OSAO_ERROR_INTERNAL, "a bug".
TEST(Api, ACallbackThatThrowsIsCalledNoMoreAndTheFrameIsDrawn) {
  fs::path d = osao::test::fresh_dir("api_throwing_callback");
  osao_context* c = start(deck_for(d, "every 1\n"));
  ASSERT_TRUE(c);
  static int calls = 0;
  calls = 0;
  ASSERT_EQ(osao_set_error_callback(
                c,
                [](osao_status, const char*, void*) {
                  ++calls;
                  throw std::runtime_error("the host's own");
                },
                nullptr),
            OSAO_OK);
  Lattice atoms;
  atoms.xyz[0] = std::nan("");  // a warning each frame
  osao_particles p = atoms.view();
  for (int step = 0; step < 2; ++step)
    EXPECT_EQ(osao_execute(c, step, 0, &p, &atoms.box), OSAO_OK) << osao_last_error(c);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(manifest_files(d).size(), 2u);
}

TEST(Api, ACallbackThatCallsBackIntoTheContextIsRefusedNotFollowed) {
  fs::path d = osao::test::fresh_dir("api_reentry");
  osao_context* c = start(deck_for(d, "every 1 views a 0 0 b 90 0\n"));
  ASSERT_TRUE(c);
  Lattice atoms, three;
  three.xyz.resize(9, 3.0), three.type.resize(3, 1);
  Reentry r;
  r.c = c, r.other = three.view(), r.box = atoms.box;
  ASSERT_EQ(osao_set_error_callback(c, call_back_in, &r), OSAO_OK);
  atoms.xyz[0] = std::nan("");  // a warning in the middle of the frame: the callback runs there
  osao_particles p = atoms.view();
  EXPECT_EQ(osao_execute(c, 0, 0, &p, &atoms.box), OSAO_OK) << osao_last_error(c);
  EXPECT_EQ(r.inner_execute, OSAO_ERROR_ARGUMENT);
  EXPECT_EQ(r.inner_flush, OSAO_ERROR_ARGUMENT);
  EXPECT_EQ(r.inner_finalize, OSAO_ERROR_ARGUMENT);
  EXPECT_EQ(r.inner_error,
            "osao_execute: called while another osao call on this context is in progress (from "
            "its error or log callback, or another thread): the callbacks must not call "
            "osao_execute, osao_flush or osao_finalize; refused, nothing done");
  EXPECT_EQ(r.calls, 1);  // the refusal is not said through the callback again
  osao_frame_report report{};
  ASSERT_EQ(osao_last_report(c, &report), OSAO_OK);
  EXPECT_EQ(report.step, 0);
  EXPECT_EQ(report.particles, 215u);
  // The context lives on: the next step is drawn, outside the callback a flush works.
  EXPECT_EQ(osao_execute(c, 1, 0, &p, &atoms.box), OSAO_OK) << osao_last_error(c);
  EXPECT_EQ(osao_flush(c), OSAO_OK);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  const std::vector<std::string> files = manifest_files(d);
  EXPECT_EQ(files.size(), 4u);
  for (const std::string& f : files) EXPECT_EQ(f.find("100"), std::string::npos) << f;
  // The pictures of step 0 are those of the lattice (as step 1's, the same particles), not of
  // the three particles the callback passed.
  EXPECT_EQ(pixels(d / "f.a.000000000.png"), pixels(d / "f.a.000000001.png"));
  EXPECT_EQ(pixels(d / "f.b.000000000.png"), pixels(d / "f.b.000000001.png"));
}

// After fork(), the child holds a copy of the context without its threads (the writer, the
// GL driver's): its execute, flush and finalize waited for a writer that is not there, for
// ever. Refused in the child, nothing touched; the parent goes on.
TEST(Api, AForkedChildIsRefusedAndTheParentGoesOn) {
  fs::path d = osao::test::fresh_dir("api_fork");
  osao_context* c = start(deck_for(d, "every 1 queue 2\n"));
  ASSERT_TRUE(c);
  Lattice atoms;
  osao_particles p = atoms.view();
  ASSERT_EQ(osao_execute(c, 0, 0, &p, &atoms.box), OSAO_OK) << osao_last_error(c);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    int code = 0;
    if (osao_execute(c, 1, 0, &p, &atoms.box) != OSAO_ERROR_ARGUMENT) code |= 1;
    if (std::string(osao_last_error(c)).find("child process") == std::string::npos) code |= 2;
    if (osao_flush(c) != OSAO_ERROR_ARGUMENT) code |= 4;
    if (osao_finalize(c) != OSAO_ERROR_ARGUMENT) code |= 8;
    _exit(code);
  }
  int status = 0;
  pid_t done = 0;
  for (int k = 0; k < 600 && done == 0; ++k) {  // at most a minute
    done = waitpid(child, &status, WNOHANG);
    if (done == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (done == 0) {
    kill(child, SIGKILL);
    waitpid(child, &status, 0);
    ADD_FAILURE() << "the child hung in osao";
  } else {
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0);
  }
  EXPECT_EQ(osao_execute(c, 2, 0, &p, &atoms.box), OSAO_OK) << osao_last_error(c);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  EXPECT_EQ(manifest_files(d), (std::vector<std::string>{"f.000000000.png", "f.000000002.png"}));
}

// What passes initialize draws every frame: a camera that cannot be made is a deck error.
TEST(Api, CamerasThatCannotBeMadeAreRefusedAtInitialize) {
  fs::path d = osao::test::fresh_dir("api_cameras");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"camera 1 1 1 look_at 1 1 1 up 0 0 1 fov 30", "move the camera or the point it looks at"},
      {"camera 0 0 4 look_at 0 0 0 up 0 0 1 ortho 8", "give an up across it, such as 1 0 0"},
      {"camera 0 0 4 look_at 0 0 0 up 0 0 0 ortho 8", "write a direction such as 0 0 1"},
      {"up 1e-300 0 0", "write a direction such as 0 0 1"}};
  for (const auto& [camera, what_to_do] : cases) {
    osao_context* c = nullptr;
    const std::string deck = deck_for(d, camera + "\n");
    EXPECT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_ERROR_DECK) << camera;
    EXPECT_EQ(c, nullptr);
    EXPECT_NE(std::string(osao_last_error(nullptr)).find(what_to_do), std::string::npos)
        << osao_last_error(nullptr);
  }
}

}  // namespace
