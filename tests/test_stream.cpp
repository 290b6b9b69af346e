// The image stream seen from several cameras per step (`views`), the movie piped to ffmpeg
// (`movie`) and what happens when ffmpeg is missing, fails or dies mid-run.
#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>
#include <mutex>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "api_util.h"
#include "osao/osao.h"
#include "stream/frame_writer.h"
#include "stream/movie.h"
#include "test_util.h"

namespace {

namespace fs = std::filesystem;

using osao::test::on_error;
using osao::test::pixels;
using osao::test::Reported;

// Three arms of particles: a long one along x, one up z from its start and one along y from its
// end, so that every side view of them, and the view from behind, is a different picture.
struct Ell : osao::test::Atoms {
  Ell() {
    box = {{-1, -1, -1}, {11, 5, 7}, {0, 0, 0}};
    for (int i = 0; i < 10; ++i) xyz.insert(xyz.end(), {double(i), 0, 0}), type.push_back(1);
    for (int k = 1; k < 6; ++k) xyz.insert(xyz.end(), {0, 0, double(k)}), type.push_back(2);
    for (int j = 1; j < 4; ++j) xyz.insert(xyz.end(), {9, double(j), 0}), type.push_back(3);
  }
};

// Renders steps 0..steps-1 with `deck`; returns osao_finalize's status.
osao_status run(const std::string& deck, int steps, Reported* reported = nullptr) {
  osao_context* c = nullptr;
  EXPECT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK)
      << osao_last_error(nullptr);
  if (!c) return OSAO_ERROR_ARGUMENT;
  if (reported) osao_set_error_callback(c, on_error, reported);
  Ell ell;
  osao_particles p = ell.view();
  for (int step = 0; step < steps; ++step)
    EXPECT_EQ(osao_execute(c, step, 0.1 * step, &p, &ell.box), OSAO_OK) << osao_last_error(c);
  return osao_finalize(c);
}

// Runs `steps` frames of `deck` in a forked process (after `prepare`, e.g. a resource limit),
// then finalizes, or with `crash` ends itself with SIGKILL as a crash would; its wait status.
int in_a_child(const std::string& deck, int steps, const std::function<void()>& prepare,
               bool crash = false) {
  const pid_t child = fork();
  if (child == 0) {
    if (prepare) prepare();
    osao_context* c = nullptr;
    if (osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c) != OSAO_OK) _exit(2);
    Ell ell;
    osao_particles p = ell.view();
    for (int step = 0; step < steps; ++step) osao_execute(c, step, 0, &p, &ell.box);
    if (crash) raise(SIGKILL);
    osao_finalize(c);
    _exit(0);
  }
  int status = 0;
  if (child > 0) waitpid(child, &status, 0);
  return status;
}

std::string deck_in(const fs::path& dir, const std::string& extra) {
  return "size 96 64 log none every 1 box yes zoom 2\noutput " + (dir / "f.*.png").string() + "\n" +
         extra + "\n";
}

// A deck osao_initialize refuses, with a message that contains `why`.
void expect_refused(const std::string& deck, const std::string& why) {
  osao_context* c = nullptr;
  EXPECT_NE(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK) << deck;
  EXPECT_NE(std::string(osao_last_error(nullptr)).find(why), std::string::npos)
      << osao_last_error(nullptr);
  osao_finalize(c);
}

// Pixels whose channels differ by more than `tolerance`.
size_t differing(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, int tolerance) {
  size_t n = 0;
  for (size_t p = 0; p + 2 < a.size() && p + 2 < b.size(); p += 3)
    for (int ch = 0; ch < 3; ++ch)
      if (std::abs(int(a[p + ch]) - int(b[p + ch])) > tolerance) {
        ++n;
        break;
      }
  return n;
}

std::vector<std::string> lines_of(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string output_of(const std::string& command) {
  std::string out;
  FILE* p = popen(command.c_str(), "r");
  if (!p) return out;
  char buf[256];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  pclose(p);
  return out;
}

TEST(Views, EachViewIsItsOwnFileAndManifestLineAndEqualsThatSingleView) {
  fs::path d = osao::test::fresh_dir("views_named");
  ASSERT_EQ(run(deck_in(d, "views front 90 0 top 0 0 side 90 90"), 2), OSAO_OK);
  std::vector<std::string> lines = lines_of(d / "f.jsonl");
  ASSERT_EQ(lines.size(), 6u);
  const char* names[] = {"front", "top", "side"};
  for (int step = 0; step < 2; ++step)
    for (int v = 0; v < 3; ++v) {
      const std::string& line = lines[3 * step + v];
      std::string file = "f." + std::string(names[v]) + ".00000000" + std::to_string(step) + ".png";
      EXPECT_NE(line.find("\"view\":\"" + std::string(names[v]) + "\""), std::string::npos) << line;
      EXPECT_NE(line.find("\"file\":\"" + file + "\""), std::string::npos) << line;
      EXPECT_TRUE(fs::exists(d / file)) << file;
      // The volume is built once per step: later views do not pay for it.
      if (v > 0) EXPECT_NE(line.find("\"volume\":0,"), std::string::npos) << line;
    }
  EXPECT_EQ(lines[0].find("\"volume\":0,"), std::string::npos) << lines[0];
  // The page that plays the stream lies next to it.
  EXPECT_TRUE(fs::exists(d / "viewer.html"));

  // Each view is the picture a run with only that `view` makes.
  const char* directions[] = {"90 0", "0 0", "90 90"};
  std::vector<uint8_t> first;
  for (int v = 0; v < 3; ++v) {
    fs::path single = osao::test::fresh_dir(std::string("views_single_") + names[v]);
    ASSERT_EQ(run(deck_in(single, std::string("view ") + directions[v]), 1), OSAO_OK);
    const fs::path many_file = d / ("f." + std::string(names[v]) + ".000000000.png");
    const auto r = osao::test::compare_images(single / "f.000000000.png", many_file,
                                              osao::test::Tolerance{0, 0});
    EXPECT_TRUE(r.passed) << r.message;
    std::vector<uint8_t> many = pixels(many_file);
    if (v == 0)
      first = many;
    else
      EXPECT_GT(differing(first, many, 8), 100u) << "view " << names[v] << " looks like front";
  }
}

TEST(Views, AnOrbitTurnsAboutUp) {
  fs::path d = osao::test::fresh_dir("views_orbit");
  ASSERT_EQ(run(deck_in(d, "view 90 0 views orbit 4"), 1), OSAO_OK);
  ASSERT_EQ(lines_of(d / "f.jsonl").size(), 4u);
  // orbit01 is the view a quarter turn on (phi 90); orbit02 looks from the other side.
  fs::path quarter = osao::test::fresh_dir("views_orbit_quarter");
  ASSERT_EQ(run(deck_in(quarter, "view 90 90"), 1), OSAO_OK);
  // The orbit's angles come from a rotation, so they may differ in the last bits: a channel
  // may move by 2, no pixel by more.
  const auto r = osao::test::compare_images(
      quarter / "f.000000000.png", d / "f.orbit01.000000000.png", osao::test::Tolerance{2, 0});
  EXPECT_TRUE(r.passed) << r.message;
  EXPECT_GT(
      differing(pixels(d / "f.orbit00.000000000.png"), pixels(d / "f.orbit02.000000000.png"), 8),
      100u);
}

bool have_ffmpeg() {
  return std::system("ffmpeg -version >/dev/null 2>&1") == 0;
}

TEST(Movie, EveryFrameGoesIntoTheMovie) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  fs::path d = osao::test::fresh_dir("movie_frames");
  fs::path movie = d / "run.mp4";
  ASSERT_EQ(run(deck_in(d, "movie " + movie.string() + " fps 10"), 5), OSAO_OK);
  // ffprobe counts the frames by decoding them.
  std::string probe = output_of(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=width,height,nb_read_frames -of csv=p=0 " +
      movie.string());
  EXPECT_EQ(probe, "96,64,5\n");
  EXPECT_FALSE(fs::exists(d / "run.mp4.ffmpeg.log"));  // kept only when ffmpeg fails
  // The movie's first frame is the first image, up to the loss of H.264 at 4:2:0 (which blurs
  // the colour of edges a pixel or two wide: a tenth of this small picture).
  fs::path first = d / "first.png";
  output_of("ffmpeg -v error -y -i " + movie.string() + " -frames:v 1 " + first.string());
  std::vector<uint8_t> decoded = pixels(first), image = pixels(d / "f.000000000.png");
  ASSERT_EQ(decoded.size(), image.size());
  double sum = 0;
  for (size_t i = 0; i < image.size(); ++i) sum += std::abs(int(decoded[i]) - int(image[i]));
  EXPECT_LT(sum / image.size(), 4.0);
  EXPECT_LT(differing(decoded, image, 60), image.size() / 3 / 10);
}

// An H.264 movie is made with BT.709's matrix in limited range and tagged so (players take
// untagged HD as BT.709): flat patches of saturated and mixed colours, decoded as BT.709, come
// back within the codec's rounding. ffmpeg's default had been BT.601's matrix, untagged: green
// came back 215, not 255.
TEST(Movie, ColoursComeBackWhenDecodedAsTheBt709TheyAreTaggedWith) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  fs::path d = osao::test::fresh_dir("movie_colours");
  const uint8_t colours[8][3] = {{255, 0, 0},   {0, 255, 0},   {0, 0, 255},    {255, 255, 0},
                                 {0, 255, 255}, {255, 0, 255}, {200, 120, 40}, {40, 90, 200}};
  const int w = 255, h = 63;  // odd: padded to even before the matrix
  osao::FrameImage frame;
  frame.width = w, frame.height = h;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 4; ++c) frame.rgba.push_back(c < 3 ? colours[x / 32][c] : 255);
  for (const char* name : {"m.mp4", "m.mkv"}) {
    const fs::path file = d / name;
    {
      osao::Movie movie(file.string(), 10, w, h);
      for (int k = 0; k < 3; ++k) ASSERT_TRUE(movie.add(frame)) << movie.error();
      ASSERT_TRUE(movie.finish()) << movie.error();
    }
    EXPECT_EQ(output_of("ffprobe -v error -select_streams v:0 -show_entries "
                        "stream=pix_fmt,color_space,color_transfer,color_primaries,color_range "
                        "-of csv=p=0 " +
                        file.string()),
              "yuv420p,tv,bt709,bt709,bt709\n")
        << name;
    // The first frame, decoded with BT.709's matrix whatever the tags say.
    const fs::path raw = d / (std::string(name) + ".rgb");
    output_of("ffmpeg -v error -y -i " + file.string() +
              " -vf scale=in_color_matrix=bt709:in_range=tv,format=rgb24 -frames:v 1 -f rawvideo " +
              raw.string());
    std::ifstream in(raw, std::ios::binary);
    const std::string rgb((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const int padded = w + 1;
    ASSERT_EQ(rgb.size(), size_t(padded) * (h + 1) * 3) << name;
    for (int patch = 0; patch < 8; ++patch) {
      const size_t at = 3 * (size_t(h / 2) * padded + 32 * patch + 16);
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(uint8_t(rgb[at + c]), colours[patch][c], 3)
            << name << " patch " << patch << " channel " << c;
    }
  }
}

// The same frames make the same movie, byte for byte, whatever CPUs the process may use (under
// mpirun a 1-rank run is bound to one core and a 4-rank run on 2 cores to none: ffmpeg took as
// many encoder threads as it found CPUs, and x264's bytes follow its threads) and in every run
// (Matroska and WebM wrote random ids).
TEST(Movie, TheSameFramesMakeTheSameMovieOnAnyCpusAndInEveryRun) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  cpu_set_t all;
  ASSERT_EQ(sched_getaffinity(0, sizeof all, &all), 0);
  if (CPU_COUNT(&all) < 2) GTEST_SKIP() << "needs two CPUs to run ffmpeg on one and on all";
  fs::path d = osao::test::fresh_dir("movie_same_bytes");
  auto movie_of = [&](const std::string& name, bool one_cpu) {
    cpu_set_t one;
    CPU_ZERO(&one);
    for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
      if (CPU_ISSET(cpu, &all)) {
        CPU_SET(cpu, &one);
        break;
      }
    if (one_cpu) EXPECT_EQ(sched_setaffinity(0, sizeof one, &one), 0);  // ffmpeg inherits it
    const fs::path dir = d / (name + (one_cpu ? ".one" : ".all"));
    EXPECT_EQ(run(deck_in(dir, "movie " + (dir / name).string() + " fps 10"), 6), OSAO_OK);
    EXPECT_EQ(sched_setaffinity(0, sizeof all, &all), 0);
    std::ifstream in(dir / name, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  for (const char* name : {"run.mp4", "run.mkv"}) {
    const std::string one = movie_of(name, true), every = movie_of(name, false),
                      again = movie_of(name, false);
    ASSERT_FALSE(one.empty()) << name;
    EXPECT_TRUE(one == every) << name << ": one CPU and all CPUs gave other bytes";
    EXPECT_TRUE(every == again) << name << ": two runs gave other bytes";
  }
}

// The movie and ffmpeg's log are opened by osao, as its other outputs: a link is refused (ffmpeg
// once overwrote the link's target), and a FIFO is refused without waiting on it (a FIFO as the
// log once blocked osao_initialize until SIGKILL).
TEST(Movie, NeverWritesThroughALinkOrWaitsOnAFifo) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  fs::path d = osao::test::fresh_dir("movie_refused");
  std::ofstream(d / "precious") << "keep me";
  fs::create_symlink(d / "precious", d / "link.mp4");
  ASSERT_EQ(mkfifo((d / "fifo.mp4").c_str(), 0644), 0);
  ASSERT_EQ(mkfifo((d / "ok.mp4.ffmpeg.log").c_str(), 0644), 0);
  const std::pair<const char*, const char*> cases[] = {
      {"link.mp4", "is a symbolic link, which osao does not follow"},
      {"fifo.mp4", "is a FIFO (named pipe), not a regular file"},
      {"ok.mp4", "ffmpeg's log"},
  };
  for (const auto& [name, why] : cases) {
    expect_refused(deck_in(d, "movie " + (d / name).string() + " fps 10"), why);
  }
  std::ifstream kept(d / "precious");
  std::string text((std::istreambuf_iterator<char>(kept)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "keep me");
}

TEST(Movie, OutputNoneWritesTheMovieOnly) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  fs::path d = osao::test::fresh_dir("movie_only");
  fs::path movie = d / "sub" / "only.mp4";
  ASSERT_EQ(run("size 96 64 log none every 1\noutput none\nviews a 90 0 b 0 0\nmovie " +
                    movie.string() + " fps 24 view b\n",
                3),
            OSAO_OK);
  EXPECT_TRUE(fs::exists(movie));
  for (const auto& e : fs::recursive_directory_iterator(d))
    EXPECT_TRUE(e.is_directory() || e.path() == movie) << e.path();
  EXPECT_EQ(output_of("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                      "stream=nb_read_frames -of csv=p=0 " +
                      movie.string()),
            "3\n");
}

TEST(Movie, MissingFfmpegIsAnErrorAtInitializeNamingThePackage) {
  fs::path d = osao::test::fresh_dir("movie_missing");
  const std::string path = std::getenv("PATH");
  setenv("PATH", (d / "empty").c_str(), 1);
  osao_context* c = nullptr;
  std::string deck = deck_in(d, "movie " + (d / "m.mp4").string() + " fps 24");
  osao_status s = osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c);
  setenv("PATH", path.c_str(), 1);
  EXPECT_EQ(s, OSAO_ERROR_IO);
  EXPECT_EQ(c, nullptr);
  EXPECT_NE(std::string(osao_last_error(nullptr)).find("install the Debian package ffmpeg"),
            std::string::npos)
      << osao_last_error(nullptr);
}

TEST(Movie, FfmpegsOwnErrorIsReported) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  fs::path d = osao::test::fresh_dir("movie_ffmpeg_error");
  // No container has this extension: ffmpeg refuses it and says so on stderr.
  Reported reported;
  osao_status s =
      run(deck_in(d, "movie " + (d / "m.nosuchformat").string() + " fps 24"), 3, &reported);
  EXPECT_EQ(reported.calls, 1) << reported.all;
  EXPECT_NE(reported.all.find("ffmpeg exited with status"), std::string::npos) << reported.all;
  EXPECT_NE(reported.all.find("output format"), std::string::npos) << reported.all;
  // The file ffmpeg names is the movie, not the descriptor osao handed it.
  EXPECT_EQ(reported.all.find("/proc/self/fd"), std::string::npos) << reported.all;
  // Found at a frame or, if ffmpeg was still starting then, at osao_finalize.
  EXPECT_TRUE(s == OSAO_OK || s == OSAO_ERROR_IO);
  // Its messages are kept at the log's name, which the error gives.
  EXPECT_NE(reported.all.find("(ffmpeg's messages: " + (d / "m.nosuchformat.ffmpeg.log").string()),
            std::string::npos)
      << reported.all;
  EXPECT_GT(fs::file_size(d / "m.nosuchformat.ffmpeg.log"), 0u);
  // The image files are all there.
  for (int step = 0; step < 3; ++step)
    EXPECT_TRUE(fs::exists(d / ("f.00000000" + std::to_string(step) + ".png")));
}

// An ffmpeg that takes the frames but never finishes the movie (a stuck network file system)
// once held osao_finalize for ever: now it is ended after its limit, and said.
TEST(Movie, AnFfmpegThatNeverFinishesIsEndedAndSaid) {
  fs::path d = osao::test::fresh_dir("movie_never_finishes");
  fs::create_directories(d / "bin");
  {
    std::ofstream fake(d / "bin" / "ffmpeg");
    fake << "#!/bin/sh\ncat > /dev/null\nexec sleep 1000\n";  // all the frames, then no end
  }
  fs::permissions(d / "bin" / "ffmpeg", fs::perms::owner_all);
  const std::string path = std::getenv("PATH");
  setenv("PATH", ((d / "bin").string() + ":" + path).c_str(), 1);
  Reported reported;
  const auto start = std::chrono::steady_clock::now();
  const osao_status s =
      run(deck_in(d, "movie " + (d / "m.mp4").string() + " fps 10"), 2, &reported);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // The fake ffmpeg never ends: left on PATH, it would hang the next test of this process.
  setenv("PATH", path.c_str(), 1);
  EXPECT_EQ(s, OSAO_ERROR_IO);
  EXPECT_NE(reported.all.find("did not finish within 20 s and was ended by osao"),
            std::string::npos)
      << reported.all;
  EXPECT_LT(seconds, 40);
}

// The ffmpeg processes this process started: /proc/PID/stat is "PID (COMM) STATE PPID ...".
std::vector<pid_t> ffmpeg_children() {
  std::vector<pid_t> out;
  for (const auto& entry : fs::directory_iterator("/proc")) {
    std::ifstream stat(entry.path() / "stat");
    std::string pid, comm, state;
    pid_t parent = 0;
    if (stat >> pid >> comm >> state >> parent && comm == "(ffmpeg)" && parent == getpid())
      out.push_back(std::stoi(pid));
  }
  return out;
}

TEST(Movie, AnFfmpegKilledMidRunIsReportedOnceAndTheImagesGoOn) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  // A write to a dead ffmpeg must not raise SIGPIPE, whose default ends the process.
  signal(SIGPIPE, SIG_DFL);
  fs::path d = osao::test::fresh_dir("movie_killed");
  osao_context* c = nullptr;
  std::string deck = deck_in(d, "movie " + (d / "m.mp4").string() + " fps 24");
  ASSERT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK);
  Reported reported;
  osao_set_error_callback(c, on_error, &reported);
  Ell ell;
  osao_particles p = ell.view();
  ASSERT_EQ(osao_execute(c, 0, 0, &p, &ell.box), OSAO_OK);
  std::vector<pid_t> ffmpeg = ffmpeg_children();
  ASSERT_EQ(ffmpeg.size(), 1u);
  kill(ffmpeg[0], SIGKILL);
  // Until the kernel has closed its end of the pipe: the process is a zombie (osao reaps it)
  // with no thread left. Its main thread turns "Z" before x264's threads have gone, and they
  // hold the files, so the threads are waited for too.
  const std::string proc = "/proc/" + std::to_string(ffmpeg[0]);
  for (int i = 0; i < 1000; ++i) {
    std::ifstream stat(proc + "/stat");
    std::string pid, comm, state;
    stat >> pid >> comm >> state;
    std::error_code ec;
    size_t threads = 0;
    for (auto t = fs::directory_iterator(proc + "/task", ec); !ec && t != fs::directory_iterator();
         t.increment(ec))
      ++threads;
    if (state == "Z" && threads <= 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (int step = 1; step < 6; ++step)
    EXPECT_EQ(osao_execute(c, step, 0, &p, &ell.box), OSAO_OK) << osao_last_error(c);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  EXPECT_EQ(reported.calls, 1) << reported.all;
  EXPECT_NE(reported.all.find("ffmpeg was killed by signal 9"), std::string::npos) << reported.all;
  EXPECT_NE(reported.all.find("the image files go on"), std::string::npos) << reported.all;
  EXPECT_EQ(lines_of(d / "f.jsonl").size(), 6u);
  for (int step = 0; step < 6; ++step)
    EXPECT_TRUE(fs::exists(d / ("f.00000000" + std::to_string(step) + ".png"))) << step;
  EXPECT_TRUE(ffmpeg_children().empty());  // reaped, not left a zombie
}

TEST(Movie, AStoppedFfmpegIsDroppedAfterABoundedWaitAndTheImagesGoOn) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  fs::path d = osao::test::fresh_dir("movie_stopped");
  // 768 KB a frame: more than the socket holds, so the first frame after the stop must wait.
  const std::string deck = "size 512 512 log none every 1\noutput " + (d / "f.*.png").string() +
                           "\nmovie " + (d / "m.mp4").string() + " fps 24\n";
  osao_context* c = nullptr;
  ASSERT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK);
  Reported reported;
  osao_set_error_callback(c, on_error, &reported);
  Ell ell;
  osao_particles p = ell.view();
  ASSERT_EQ(osao_execute(c, 0, 0, &p, &ell.box), OSAO_OK);
  std::vector<pid_t> ffmpeg = ffmpeg_children();
  ASSERT_EQ(ffmpeg.size(), 1u);
  ASSERT_EQ(kill(ffmpeg[0], SIGSTOP), 0);
  // Should osao wait without end, ffmpeg is let go on after 60 s: the time then shows the wait.
  std::atomic<bool> done{false};
  std::thread watchdog([&] {
    for (int i = 0; i < 6000 && !done; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (!done) kill(ffmpeg[0], SIGCONT);
  });
  const auto t0 = std::chrono::steady_clock::now();
  for (int step = 1; step < 6; ++step)
    EXPECT_EQ(osao_execute(c, step, 0, &p, &ell.box), OSAO_OK) << osao_last_error(c);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  done = true;
  watchdog.join();
  EXPECT_LT(seconds, 30) << "the simulation waited on a stopped ffmpeg";
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  EXPECT_EQ(reported.calls, 1) << reported.all;
  EXPECT_NE(reported.all.find("ffmpeg took no data for 5 s (stopped or hung), and osao ended it"),
            std::string::npos)
      << reported.all;
  EXPECT_NE(reported.all.find("the image files go on"), std::string::npos) << reported.all;
  EXPECT_EQ(lines_of(d / "f.jsonl").size(), 6u);
  EXPECT_TRUE(ffmpeg_children().empty());  // ended and reaped
}

TEST(Movie, TheExtensionIsReadWithoutRegardToCaseAndTheNameIsAlwaysAFile) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  fs::path d = osao::test::fresh_dir("movie_case");
  // .MP4 is H.264 at 4:2:0 like .mp4, an odd size padded to even.
  fs::path movie = d / "run.MP4";
  ASSERT_EQ(run("size 97 63 log none every 1\noutput " + (d / "f.*.png").string() + "\nmovie " +
                    movie.string() + " fps 10\n",
                2),
            OSAO_OK);
  EXPECT_EQ(output_of("ffprobe -v error -select_streams v:0 -show_entries "
                      "stream=codec_name,width,height,pix_fmt -of csv=p=0 " +
                      movie.string()),
            "h264,98,64,yuv420p\n");
  // A relative name that looks like an ffmpeg protocol (pipe:1 is its standard output) is a
  // file like any other.
  const fs::path cwd = fs::current_path();
  fs::current_path(d);
  const osao_status s =
      run("size 32 32 log none every 1\noutput f.*.png\nmovie pipe:1.mp4 fps 10\n", 2);
  fs::current_path(cwd);
  EXPECT_EQ(s, OSAO_OK);
  EXPECT_TRUE(fs::exists(d / "pipe:1.mp4"));
}

// ---- streams: a step rendered again, several streams, the queue (issues 14, 15, 17) ----------

// The manifest's line of `step` ("" if none) and the number of lines that name it.
std::pair<std::string, int> line_of_step(const fs::path& manifest, int step) {
  std::pair<std::string, int> found{"", 0};
  for (const std::string& line : lines_of(manifest))
    if (line.rfind("{\"step\":" + std::to_string(step) + ",", 0) == 0)
      found = {line, found.second + 1};
  return found;
}

// Steps given in `steps`, with `mask` (or all particles) drawn.
void render_steps(osao_context* c, const std::vector<int>& steps, const uint8_t* mask = nullptr) {
  Ell ell;
  osao_particles p = ell.view();
  p.mask = mask, p.mask_stride = 1;
  for (int step : steps)
    EXPECT_EQ(osao_execute(c, step, 0.1 * step, &p, &ell.box), OSAO_OK) << osao_last_error(c);
}

TEST(Stream, AStepRenderedAgainReplacesItsFrameAndItsManifestLine) {
  fs::path d = osao::test::fresh_dir("stream_again");
  const std::string deck = deck_in(d, "");
  osao_context* c = osao::test::start(deck + "queue 0\n");  // each frame in place at once
  ASSERT_TRUE(c);
  render_steps(c, {0, 1, 2});
  const std::vector<uint8_t> first = pixels(d / "f.000000001.png");
  // reset_timestep (or `run 0` twice): step 1 again, with half the arm masked off.
  std::vector<uint8_t> half(Ell().type.size(), 1);
  for (size_t i = 0; i < 9; ++i) half[i] = 0;
  render_steps(c, {1}, half.data());
  ASSERT_EQ(osao_finalize(c), OSAO_OK);
  EXPECT_EQ(lines_of(d / "f.jsonl").size(), 3u);
  auto [line, count] = line_of_step(d / "f.jsonl", 1);
  EXPECT_EQ(count, 1);
  EXPECT_NE(line.find("\"particles\":9,"), std::string::npos) << line;  // 18 - 9 masked
  EXPECT_GT(differing(first, pixels(d / "f.000000001.png"), 8), 50u) << "the file was not replaced";
  // A new run of the same stream (a restart) replaces the steps it renders again, too.
  c = osao::test::start(deck);
  ASSERT_TRUE(c);
  render_steps(c, {2, 3});
  ASSERT_EQ(osao_finalize(c), OSAO_OK);
  const std::vector<std::string> lines = lines_of(d / "f.jsonl");
  ASSERT_EQ(lines.size(), 4u);
  for (int step = 0; step < 4; ++step) EXPECT_EQ(line_of_step(d / "f.jsonl", step).second, 1);
  EXPECT_NE(line_of_step(d / "f.jsonl", 1).first.find("\"particles\":9,"), std::string::npos);
  // Every line is JSON still.
  EXPECT_EQ(
      std::system(("python3 -c 'import json,sys; [json.loads(l) for l in open(sys.argv[1])]' " +
                   (d / "f.jsonl").string())
                      .c_str()),
      0);
}

TEST(Stream, TwoStreamsInOneDirectoryHaveAManifestEachAndAreListedForThePage) {
  fs::path d = osao::test::fresh_dir("stream_two");
  const std::string common = "size 48 32 log none every 1\n";
  osao_context* melt = osao::test::start(common + "output " + (d / "melt.*.png").string() + "\n");
  osao_context* pe = osao::test::start(common + "output " + (d / "pe_*.png").string() + "\n");
  ASSERT_TRUE(melt && pe);
  render_steps(melt, {0, 1});
  render_steps(pe, {0});
  ASSERT_EQ(osao_finalize(melt), OSAO_OK);
  ASSERT_EQ(osao_finalize(pe), OSAO_OK);
  EXPECT_EQ(lines_of(d / "melt.jsonl").size(), 2u);
  ASSERT_EQ(lines_of(d / "pe.jsonl").size(), 1u);
  EXPECT_NE(lines_of(d / "pe.jsonl")[0].find("\"file\":\"pe_000000000.png\""), std::string::npos);
  // Listed once each, however often a stream starts again.
  osao_finalize(osao::test::start(common + "output " + (d / "melt.*.png").string() + "\n"));
  EXPECT_EQ(lines_of(d / "streams.txt"), (std::vector<std::string>{"melt.jsonl", "pe.jsonl"}));
  EXPECT_FALSE(fs::exists(d / ".melt.jsonl.lock"));  // a finished stream leaves no lock file
}

// Two streams of one directory that draw nothing (two fix lines of a run LAMMPS stops first)
// leave nothing, in either order of their ends: the last left an empty list and the page.
TEST(Stream, TwoStreamsThatDrawNothingLeaveNothing) {
  for (const bool first_ends_first : {true, false}) {
    fs::path d = osao::test::fresh_dir("stream_two_none");
    const std::string common = "size 48 32 log none every 1\n";
    osao_context* a = osao::test::start(common + "output " + (d / "a.*.png").string() + "\n");
    osao_context* b = osao::test::start(common + "output " + (d / "b.*.png").string() + "\n");
    ASSERT_TRUE(a && b);
    EXPECT_TRUE(fs::exists(d / "streams.txt") && fs::exists(d / "viewer.html"));
    ASSERT_EQ(osao_finalize(first_ends_first ? a : b), OSAO_OK);
    ASSERT_EQ(osao_finalize(first_ends_first ? b : a), OSAO_OK);
    EXPECT_TRUE(fs::is_empty(d)) << first_ends_first << ": " << fs::directory_iterator(d)->path();
  }
}

TEST(Stream, TheSamePatternAsALiveStreamIsRefusedNamingThatStream) {
  fs::path d = osao::test::fresh_dir("stream_same");
  const std::string deck = "size 48 32 log none every 1\noutput " + (d / "f.*.png").string() + "\n";
  osao_context* first = osao::test::start(deck);
  ASSERT_TRUE(first);
  osao_context* second = nullptr;
  // The same pattern, and another pattern with the same manifest, are refused while it runs.
  for (const std::string& again : {deck, deck + "format exr\n"}) {
    EXPECT_EQ(osao_initialize(nullptr, again.c_str(), OSAO_NO_MPI, &second), OSAO_ERROR_IO);
    EXPECT_EQ(second, nullptr);
    const std::string why = osao_last_error(nullptr);
    EXPECT_NE(why.find("the manifest " + (d / "f.jsonl").string() + " of the stream "),
              std::string::npos)
        << why;
    EXPECT_NE(why.find("is written by the stream " + (d / "f.*.png").string() + " of process " +
                       std::to_string(getpid())),
              std::string::npos)
        << why;
    // This process's own stream: not "still running", as another process would be.
    EXPECT_NE(why.find("this process: another stream of it, still open"), std::string::npos) << why;
  }
  render_steps(first, {0});
  ASSERT_EQ(osao_finalize(first), OSAO_OK);
  second = osao::test::start(deck);  // free again
  EXPECT_TRUE(second);
  osao_finalize(second);
  // Another process holding the stream (here flock(1) on its lock file, with its description).
  std::ofstream(d / ".f.jsonl.lock") << "the stream f.*.png of process 1 (lmp)";
  const std::string holder = "flock " + (d / ".f.jsonl.lock").string() + " sh -c 'touch " +
                             (d / "held").string() + "; sleep 3' &";
  ASSERT_EQ(std::system(holder.c_str()), 0);
  for (int i = 0; i < 500 && !fs::exists(d / "held"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &second), OSAO_ERROR_IO);
  EXPECT_NE(
      std::string(osao_last_error(nullptr))
          .find("is written by the stream f.*.png of process 1 (lmp), which is still running"),
      std::string::npos)
      << osao_last_error(nullptr);
}

// osao-render gives each file FILE.*.png: two files of one name would write the same frames.
TEST(Stream, OsaoRenderRefusesTwoInputsThatWouldShareAStream) {
  fs::path d = osao::test::fresh_dir("stream_tool");
  const std::string dump =
      "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 4\n0 4\n0 4\n"
      "ITEM: ATOMS id type x y z\n1 1 1 1 1\n2 1 2 2 2\n";
  for (const char* sub : {"a", "b"}) {
    fs::create_directories(d / sub);
    std::ofstream(d / sub / "run.dump") << dump;
  }
  const std::string tool = std::string("cd ") + d.string() + " && " + OSAO_RENDER_TOOL;
  const std::string refused = output_of(tool + " a/run.dump b/run.dump size 32 32 2>&1; echo $?");
  EXPECT_NE(refused.find("'a/run.dump' and 'b/run.dump' would both write run.*.png and its "
                         "manifest; give `output PATTERN`"),
            std::string::npos)
      << refused;
  EXPECT_EQ(refused.substr(refused.size() - 2), "2\n") << refused;
  EXPECT_FALSE(fs::exists(d / "run.000000000.png"));
  // With `output`, the files are one stream: the step both hold is one frame and one line.
  const std::string one = output_of(tool + " a/run.dump b/run.dump size 32 32 output " +
                                    (d / "o.*.png").string() + " 2>&1; echo $?");
  EXPECT_EQ(one.substr(one.size() - 2), "0\n") << one;
  EXPECT_EQ(lines_of(d / "o.jsonl").size(), 1u);
}

// Issue 17: frames go to a worker thread; with `queue 2` two frames may be in flight on a writer
// that cannot go on (ffmpeg stopped before the first), and the third step waits until the writer
// takes one. Nothing is dropped, and every frame and line is there after finalize.
TEST(Stream, AtMostQueueFramesAreInFlightAndFinalizeWritesThemAll) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  fs::path d = osao::test::fresh_dir("stream_queue");
  // 768 KB a frame: more than the socket holds, so the writer waits on a stopped ffmpeg.
  osao_context* c = osao::test::start("size 512 512 log none every 1 queue 2\noutput " +
                                      (d / "f.*.png").string() + "\nmovie " +
                                      (d / "m.mp4").string() + " fps 24\n");
  ASSERT_TRUE(c);
  Reported reported;
  osao_set_error_callback(c, on_error, &reported);
  std::vector<pid_t> ffmpeg = ffmpeg_children();
  ASSERT_EQ(ffmpeg.size(), 1u);
  ASSERT_EQ(kill(ffmpeg[0], SIGSTOP), 0);
  render_steps(c, {0, 1});  // both in flight: these return
  // The GL context stays in this thread: the watch is kept by another.
  std::atomic<bool> returned{false}, waited{false};
  std::thread watch([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    waited = !returned;
    kill(ffmpeg[0], SIGCONT);  // well within the 5 s that ffmpeg is given
  });
  render_steps(c, {2});
  returned = true;
  watch.join();
  EXPECT_TRUE(waited) << "a third frame went in while two were in flight";
  render_steps(c, {3, 4});
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  EXPECT_EQ(reported.calls, 0) << reported.all;
  EXPECT_EQ(lines_of(d / "f.jsonl").size(), 5u);
  for (int step = 0; step < 5; ++step) {
    const fs::path f = d / ("f.00000000" + std::to_string(step) + ".png");
    EXPECT_EQ(pixels(f).size(), 512u * 512 * 3) << f;
  }
  EXPECT_EQ(output_of("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                      "stream=nb_read_frames -of csv=p=0 " +
                      (d / "m.mp4").string()),
            "5\n");
}

}  // namespace

// Every path the stream opens is opened without waiting (a FIFO there is refused, never read or
// written), and the log goes where the deck says once the output directory exists, never into
// the stream's own files. Each FIFO case once hung osao_initialize or the next osao_execute.
TEST(Stream, FifosAreRefusedAndTheLogTakesNoneOfTheStreamsFiles) {
  namespace fs = std::filesystem;
  const fs::path d = osao::test::fresh_dir("stream_fifos");
  auto init_error = [&](const std::string& deck) {
    osao_context* c = nullptr;
    const osao_status s = osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c);
    const std::string why = s == OSAO_OK ? "" : osao_last_error(nullptr);
    osao_finalize(c);
    return why;
  };
  const std::string base = "size 32 32 every 1\noutput " + (d / "a" / "f.*.png").string() + "\n";
  fs::create_directories(d / "a");
  ASSERT_EQ(mkfifo((d / "a" / ".f.jsonl.lock").c_str(), 0644), 0);
  EXPECT_NE(init_error(base).find("is a FIFO (named pipe), not a regular file"), std::string::npos)
      << init_error(base);
  fs::remove(d / "a" / ".f.jsonl.lock");
  ASSERT_EQ(mkfifo((d / "a" / "f.jsonl").c_str(), 0644), 0);
  EXPECT_NE(init_error(base).find("FIFO"), std::string::npos) << init_error(base);
  fs::remove(d / "a" / "f.jsonl");
  ASSERT_EQ(mkfifo((d / "log.fifo").c_str(), 0644), 0);
  const std::string fifo_log = base + "log " + (d / "log.fifo").string() + "\n";
  EXPECT_NE(init_error(fifo_log).find("FIFO"), std::string::npos) << init_error(fifo_log);
  const std::string own = base + "log " + (d / "a" / "f.jsonl").string() + "\n";
  EXPECT_NE(init_error(own).find("is the stream's own f.jsonl"), std::string::npos)
      << init_error(own);
  // A log in the output directory of a fresh run, and /dev/stdout as the user's choice.
  const std::string fresh = "size 32 32 every 1\noutput " + (d / "b" / "f.*.png").string() +
                            "\nlog " + (d / "b" / "osao.log").string() + "\n";
  EXPECT_EQ(init_error(fresh), "");
  EXPECT_EQ(init_error(base + "log /dev/stdout\n"), "");
  // The manifest replaced by a FIFO mid-run: the frame is reported, the call returns.
  osao_context* c = nullptr;
  ASSERT_EQ(osao_initialize(nullptr, (base + "queue 0\n").c_str(), OSAO_NO_MPI, &c), OSAO_OK);
  Ell ell;
  osao_particles p = ell.view();
  EXPECT_EQ(osao_execute(c, 0, 0, &p, &ell.box), OSAO_OK);
  fs::remove(d / "a" / "f.jsonl");
  ASSERT_EQ(mkfifo((d / "a" / "f.jsonl").c_str(), 0644), 0);
  EXPECT_EQ(osao_execute(c, 1, 0, &p, &ell.box), OSAO_OK);  // `on_error warn`: reported
  EXPECT_NE(std::string(osao_last_error(c)).find("FIFO"), std::string::npos) << osao_last_error(c);
  osao_finalize(c);
}

// A Unix socket planted at each file the stream opens: the open fails with ENXIO, which was
// said as "No such device or address" (or, for the log, as a FIFO). Now each is refused at
// set-up naming it a socket, and the socket is left as it was.
TEST(Stream, SocketsAtTheStreamsFilesAreRefusedNamingThem) {
  namespace fs = std::filesystem;
  const fs::path d = osao::test::fresh_dir("stream_sockets");
  const std::string deck = "size 32 32 every 1\noutput " + (d / "f.*.png").string() + "\nmovie " +
                           (d / "m.mp4").string() + " fps 10\nlog " + (d / "osao.log").string() +
                           "\n";
  for (const char* name : {"f.jsonl", ".f.jsonl.lock", "streams.txt", "viewer.html", "osao.log",
                           "m.mp4", "m.mp4.ffmpeg.log"}) {
    const fs::path at = d / name;
    {
      const osao::test::PlantedSocket socket(at);
      ASSERT_TRUE(socket.bound) << name;
      expect_refused(deck, "is a socket, not a regular file");
      EXPECT_TRUE(fs::is_socket(at)) << name;
    }
    fs::remove(at);
    for (const auto& left : fs::directory_iterator(d)) ADD_FAILURE() << name << ": " << left.path();
  }
  // And the output directory itself a socket (once: "Not a directory").
  const osao::test::PlantedSocket socket(d / "out");
  ASSERT_TRUE(socket.bound);
  expect_refused("size 32 32\noutput " + (d / "out" / "f.*.png").string() + "\n",
                 "'" + (d / "out").string() + "': it is a socket, not a directory");
}

// Threads: contexts made at once in one directory by several threads (their page and probe
// temporaries are per thread; they once clashed 4 times in 40), and a context called from
// another thread than its own, which says why it cannot draw there.
TEST(Stream, ContextsInThreadsShareADirectoryAndSayTheirThreadRule) {
  namespace fs = std::filesystem;
  const fs::path d = osao::test::fresh_dir("stream_threads");
  std::atomic<int> failed{0};
  std::string why;
  std::mutex said;
  for (int round = 0; round < 5; ++round) {
    std::vector<std::thread> threads;
    for (int k = 0; k < 4; ++k)
      threads.emplace_back([&, k] {
        const std::string deck = "size 16 16 log none every 1\noutput " +
                                 (d / ("t" + std::to_string(k) + ".*.png")).string() + "\n";
        osao_context* c = nullptr;
        if (osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c) != OSAO_OK) {
          ++failed;
          std::lock_guard<std::mutex> lock(said);
          why = osao_last_error(nullptr);
        }
        osao_finalize(c);
      });
    for (auto& t : threads) t.join();
  }
  EXPECT_EQ(failed.load(), 0) << why;
  osao_context* c = nullptr;
  const std::string deck = "size 16 16 every 1 queue 0\noutput " + (d / "m.*.png").string() + "\n";
  ASSERT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK);
  Ell ell;
  osao_particles p = ell.view();
  std::string elsewhere;
  std::thread([&] {
    osao_execute(c, 0, 0, &p, &ell.box);  // `on_error warn`: reported
    elsewhere = osao_last_error(c);
  }).join();
  EXPECT_NE(elsewhere.find("current in the thread that called osao_initialize"), std::string::npos)
      << elsewhere;
  EXPECT_EQ(osao_execute(c, 1, 0, &p, &ell.box), OSAO_OK) << osao_last_error(c);  // its own
  // Finalized from another thread: refused, the context left whole (once an abort).
  osao_status foreign = OSAO_OK;
  std::thread([&] { foreign = osao_finalize(c); }).join();
  EXPECT_EQ(foreign, OSAO_ERROR_ARGUMENT);
  EXPECT_NE(std::string(osao_last_error(c)).find("call it from that thread"), std::string::npos);
  EXPECT_EQ(osao_execute(c, 2, 0, &p, &ell.box), OSAO_OK) << osao_last_error(c);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
}

// A picture budget past what the machine and its limits leave is refused at set-up, naming the
// keywords to change (`size 16384 16384 views orbit 64 queue 64`, some 4 TiB a step, was
// accepted; under a memory limit the first frame failed with std::bad_alloc as a GL error).
TEST(Stream, PicturesThatCannotFitAreRefusedAtSetUp) {
  namespace fs = std::filesystem;
  const fs::path d = osao::test::fresh_dir("stream_memory");
  const std::string deck = "log none size 16384 16384 views orbit 64 queue 64\noutput " +
                           (d / "f.*.png").string() + "\n";
  osao_context* c = nullptr;
  EXPECT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_ERROR_ARGUMENT);
  const std::string why = osao_last_error(nullptr);
  EXPECT_NE(why.find("size 16384 16384 with 64 views and queue 64 holds about"), std::string::npos)
      << why;
  EXPECT_NE(why.find("lower size, samples, views or queue"), std::string::npos) << why;
  EXPECT_FALSE(fs::exists(d / "f.jsonl"));  // refused before any output
  osao_finalize(c);
}

// A run whose movie is already there (a restart, unfix then fix) replaces it, and says so once.
TEST(Movie, AMovieThatWasThereIsReplacedAndSaid) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  fs::path d = osao::test::fresh_dir("movie_replaced");
  const std::string deck = deck_in(d, "movie " + (d / "m.mp4").string() + " fps 10");
  Reported first;
  EXPECT_EQ(run(deck, 2, &first), OSAO_OK);
  EXPECT_EQ(first.all.find("was there"), std::string::npos) << first.all;
  // The second run's note comes at osao_initialize, a note of the set-up: in the log (here the
  // screen; with `log none` in osao_setting_notes, which fix osao prints).
  std::string screen = deck;
  screen.replace(screen.find("log none"), 8, "log screen");
  testing::internal::CaptureStderr();
  testing::internal::CaptureStdout();
  EXPECT_EQ(run(screen, 1), OSAO_OK);
  const std::string out =
      testing::internal::GetCapturedStdout() + testing::internal::GetCapturedStderr();
  EXPECT_NE(out.find("m.mp4 was there and is replaced by this run's"), std::string::npos) << out;
}

// A run whose manifest lists an earlier run's frames says so once, with their steps, and names
// those of files its own pattern does not (`f.*.png` then `f.*.jpg`: one manifest, f.jsonl).
TEST(Stream, AnEarlierRunsFramesInTheManifestAreSaid) {
  fs::path d = osao::test::fresh_dir("stream_earlier");
  std::string deck = deck_in(d, "");
  deck.replace(deck.find("log none"), 8, "log screen");  // a note of the set-up, in the log
  EXPECT_EQ(run(deck, 3), OSAO_OK);
  auto said_at_set_up = [](const std::string& deck) {
    testing::internal::CaptureStderr();
    testing::internal::CaptureStdout();
    EXPECT_EQ(run(deck, 1), OSAO_OK);
    return testing::internal::GetCapturedStdout() + testing::internal::GetCapturedStderr();
  };
  std::string out = said_at_set_up(deck);
  EXPECT_NE(out.find("f.jsonl lists 3 frames of an earlier run (steps 0 to 2): a step drawn "
                     "again replaces its frame, the others stay listed"),
            std::string::npos)
      << out;
  EXPECT_EQ(out.find("does not name"), std::string::npos) << out;
  std::string jpg = deck;
  jpg.replace(jpg.find("f.*.png"), 7, "f.*.jpg");
  out = said_at_set_up(jpg);
  EXPECT_NE(out.find("3 of them are files this run's pattern f.*.jpg does not name (such as "
                     "f.000000000.png)"),
            std::string::npos)
      << out;
}

// The log too is written with SIGXFSZ held: past RLIMIT_FSIZE its lines are lost, said once,
// and the process lives (a log near the limit once ended it with SIGXFSZ); and it may not be
// the movie.
TEST(Stream, TheLogPastAFileSizeLimitDoesNotEndTheProcess) {
  namespace fs = std::filesystem;
  const fs::path d = osao::test::fresh_dir("stream_log_fsize");
  const fs::path log = d / "osao.log";
  std::ofstream(log) << std::string(63000, 'x');
  const std::string deck = "size 16 16 every 1 queue 0\noutput " + (d / "f.*.png").string() +
                           "\nlog " + log.string() + "\n";
  const int status = in_a_child(deck, 100, [] {
    rlimit limit{64 * 1024, RLIM_INFINITY};
    setrlimit(RLIMIT_FSIZE, &limit);
  });
  EXPECT_TRUE(WIFEXITED(status)) << "ended by signal " << WTERMSIG(status);
  EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 0);
  const std::string with_movie = "size 16 16\noutput " + (d / "g.*.png").string() + "\nmovie " +
                                 (d / "m.mp4").string() + " fps 10\nlog " + (d / "m.mp4").string() +
                                 "\n";
  expect_refused(with_movie, "is the stream's own m.mp4");
}

// A manifest at the file-size limit while the frames still fit: each frame rendered, failed to be
// listed and counted, and max_failures switched rendering off (the message said the next frames
// are skipped without rendering). They are now, as for a full disk.
TEST(Stream, AManifestAtTheFileSizeLimitBlocksTheOutputWithoutCountingFailures) {
  namespace fs = std::filesystem;
  const fs::path d = osao::test::fresh_dir("stream_manifest_fsize");
  const fs::path logs = osao::test::fresh_dir("stream_manifest_fsize_log");
  std::ofstream(d / "f.jsonl") << "{\"step\":-1,\"padding\":\"" << std::string(60000, 'x')
                               << "\"}\n";
  const std::string deck = "size 16 16 every 1 queue 0 max_failures 2\noutput " +
                           (d / "f.*.png").string() + "\nlog " + (logs / "osao.log").string() +
                           "\n";
  const int status = in_a_child(deck, 30, [] {
    rlimit limit{64 * 1024, RLIM_INFINITY};
    setrlimit(RLIMIT_FSIZE, &limit);
  });
  EXPECT_TRUE(WIFEXITED(status)) << "ended by signal " << WTERMSIG(status);
  std::ifstream in(logs / "osao.log");
  const std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(log.find("File too large"), std::string::npos) << log;
  EXPECT_NE(log.find("frame skipped, not rendered: the manifest"), std::string::npos) << log;
  EXPECT_EQ(log.find("rendering switched off"), std::string::npos) << log;
}

// ffmpeg writes a temporary that becomes the movie only when it finished one of at least a
// frame: a set-up that fails after the stream opened, or a name ffmpeg has no format for (an
// input file given as the movie), leaves the file there as it was (both once cut it to 0).
TEST(Movie, TheFileThereIsKeptUnlessAMovieIsFinished) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  fs::path d = osao::test::fresh_dir("movie_kept");
  auto text_of = [](const fs::path& p) {
    std::ifstream in(p);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  std::ofstream(d / "m.mp4") << "an earlier movie";
  std::ofstream(d / "in.xyz") << "1\ninput\nC 0 0 0\n";
  osao_context* c = nullptr;
  const std::string fails =
      deck_in(d, "movie " + (d / "m.mp4").string() + " fps 10\nvolume 1024 1024 1024");
  EXPECT_NE(osao_initialize(nullptr, fails.c_str(), OSAO_NO_MPI, &c), OSAO_OK);
  osao_finalize(c);
  EXPECT_EQ(text_of(d / "m.mp4"), "an earlier movie");
  Reported reported;
  run(deck_in(d, "movie " + (d / "in.xyz").string() + " fps 10"), 2, &reported);
  EXPECT_EQ(text_of(d / "in.xyz"), "1\ninput\nC 0 0 0\n") << reported.all;
  for (const auto& f : fs::directory_iterator(d))
    EXPECT_EQ(f.path().filename().string().find("osao-tmp"), std::string::npos) << f.path();
}

// The movie's temporary after the process that fed it died: ffmpeg finished it, and the next
// run keeps it instead of sweeping it (once the whole movie was lost), beside the movie's name
// when that run writes the same movie (it was put in the movie's place, and the new run's movie
// replaced it: a batch job resumed after SIGTERM lost the killed run's whole movie). A
// second stream of this process writing the same movie, a movie named as one of the stream's
// files, and a log named as its lock are refused at set-up.
TEST(Movie, AMovieOfADeadRunIsRecoveredAndNamesAreNotShared) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  fs::path d = osao::test::fresh_dir("movie_recovered");
  const std::string movie_deck = "size 32 32 log none every 1 queue 0\noutput none\nmovie " +
                                 (d / "m.mp4").string() + " fps 10\n";
  const int status = in_a_child(movie_deck, 20, {}, /*crash=*/true);
  ASSERT_TRUE(WIFSIGNALED(status));
  std::this_thread::sleep_for(std::chrono::seconds(3));  // the orphaned ffmpeg finishes
  // ffmpeg's messages went to a file without a name: the crash left no empty log (it did).
  EXPECT_FALSE(fs::exists(d / "m.mp4.ffmpeg.log"));
  osao_context* c = nullptr;
  ASSERT_EQ(osao_initialize(nullptr, movie_deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK)
      << osao_last_error(nullptr);
  // The same movie from a second stream of this thread.
  expect_refused(movie_deck, "writes the same movie");
  osao_finalize(c);
  size_t recovered = 0;
  for (const auto& f : fs::directory_iterator(d))
    if (f.path().filename().string().rfind("m.recovered-", 0) == 0 &&
        f.path().extension() == ".mp4")
      recovered = fs::file_size(f.path());
  EXPECT_GT(recovered, 0u) << "the dead run's movie was not kept beside m.mp4";
  for (const auto& f : fs::directory_iterator(d))
    EXPECT_EQ(f.path().filename().string().find("osao-tmp"), std::string::npos) << f.path();
  const std::string frame_movie = "size 32 32 log none\noutput " + (d / "a_*.gif").string() +
                                  "\nmovie " + (d / "a_000000000.gif").string() + " fps 10\n";
  expect_refused(frame_movie, "a name of the stream's own files");
  const std::string lock_log = "size 32 32\noutput " + (d / "b_*.png").string() + "\nlog " +
                               (d / ".b.jsonl.lock").string() + "\n";
  expect_refused(lock_log, "a name of the stream's own files");
}

// A host that changes its working directory between osao_initialize and osao_finalize (LAMMPS
// `shell cd`, Python os.chdir): the movie was renamed into place by its relative name from the
// new one, which failed, and stayed hidden as a temporary in the old. Relative names are where
// they were at set-up.
TEST(Movie, RelativeNamesStayWhereTheyWereWhenTheHostChangesDirectory) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  const fs::path d = osao::test::fresh_dir("movie_chdir");
  fs::create_directories(d / "elsewhere");
  osao_context* c = nullptr;
  {
    osao::test::WorkingDirectory cwd(d);
    ASSERT_EQ(osao_initialize(nullptr,
                              "size 32 32 log none every 1\noutput frames/f.*.png\n"
                              "movie m.mp4 fps 10\n",
                              OSAO_NO_MPI, &c),
              OSAO_OK)
        << osao_last_error(nullptr);
    cwd.change(d / "elsewhere");
    Ell ell;
    osao_particles p = ell.view();
    for (int step = 0; step < 2; ++step)
      EXPECT_EQ(osao_execute(c, step, 0, &p, &ell.box), OSAO_OK) << osao_last_error(c);
    EXPECT_EQ(osao_finalize(c), OSAO_OK) << osao_last_error(nullptr);
  }
  EXPECT_EQ(output_of("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                      "stream=nb_read_frames -of csv=p=0 " +
                      (d / "m.mp4").string()),
            "2\n");
  EXPECT_TRUE(fs::exists(d / "frames" / "f.000000001.png"));
  EXPECT_TRUE(fs::is_empty(d / "elsewhere"));
  for (const auto& f : fs::recursive_directory_iterator(d))
    EXPECT_EQ(f.path().filename().string().find("osao-tmp"), std::string::npos) << f.path();
}

// A movie name too long for its temporary is refused at set-up with what to do (it once said
// only "File name too long" about a file the user never named).
TEST(Movie, ANameTooLongForItsTemporaryIsRefusedWithWhatToDo) {
  fs::path d = osao::test::fresh_dir("movie_name_max");
  const std::string deck =
      deck_in(d, "movie " + (d / (std::string(240, 'm') + ".mp4")).string() + " fps 10");
  osao_context* c = nullptr;
  EXPECT_NE(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_OK);
  EXPECT_NE(std::string(osao_last_error(nullptr)).find("longer than a directory takes"),
            std::string::npos)
      << osao_last_error(nullptr);
  EXPECT_NE(std::string(osao_last_error(nullptr)).find("shorten it"), std::string::npos);
  osao_finalize(c);
}

// The writer holds the step left on the GPU on every rank, and one without a stream (the ranks
// other than 0) writes nothing: what it is given, and the steps it ends, come back as nothing.
TEST(Stream, AWriterHoldsTheStepLeftOnTheGpuAndWithoutAStreamWritesNothing) {
  osao::FrameWriter writer(nullptr, 2);
  EXPECT_FALSE(writer.holds());
  writer.hold(40);
  EXPECT_FALSE(writer.holds());  // begun, no view drawn yet
  osao::FrameFacts front, top;
  front.view = "front", top.view = "top";
  writer.hold_view(front);
  writer.hold_view(top);
  ASSERT_TRUE(writer.holds());
  const osao::FrameWriter::Held held = writer.take_held();
  EXPECT_FALSE(writer.holds());
  EXPECT_EQ(held.step, 40);
  ASSERT_EQ(held.views.size(), 2u);
  EXPECT_EQ(held.views[1].view, "top");
  writer.hold(50);
  writer.hold_view(front);
  writer.drop_held();
  EXPECT_FALSE(writer.holds());
  osao::FrameImage image;
  image.width = image.height = 1;
  image.rgba.assign(4, 0);
  writer.add(image, front, true);
  writer.end_step(50);
  EXPECT_TRUE(writer.collect(0).empty());
}

// Whether a stream of `pattern` opens, taking up the manifest there, in a forked process allowed
// 64 MB of data more than it uses (RLIMIT_DATA); its message on stderr when not.
bool opens_within_64_mb_more(const fs::path& pattern) {
  const pid_t child = fork();
  if (child < 0) return false;
  if (child == 0) {
    // VmData (kB) of this process now, and 64 MB more at most from here.
    std::ifstream status("/proc/self/status");
    long long data_kb = 0;
    for (std::string line; std::getline(status, line);)
      if (line.compare(0, 7, "VmData:") == 0) data_kb = std::atoll(line.c_str() + 7);
    const rlim_t limit = rlim_t(data_kb + 64 * 1024) * 1024;
    const rlimit r{limit, limit};
    setrlimit(RLIMIT_DATA, &r);
    try {
      osao::ImageStream stream(osao::StreamSettings{}, pattern.string());
      _exit(0);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      _exit(1);
    }
  }
  int status = 0;
  return waitpid(child, &status, 0) == child && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

size_t line_count(const fs::path& file) {
  std::ifstream in(file);
  size_t lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  return lines;
}

// An earlier run's manifest is read line by line, not whole (issue 33, item 6): a 200 MB one
// is taken up by a process allowed 64 MB more than it uses (its frames' 20,000 lines are long,
// so that the set of their steps is small: the limit is on the text).
TEST(Stream, ALargeEarlierManifestIsReadWithinBoundedMemory) {
  fs::path d = osao::test::fresh_dir("stream_big_manifest");
  {
    std::ofstream m(d / "f.jsonl");
    const std::string pad(10000, 'x');
    for (int step = 0; step < 20000; ++step)
      m << "{\"step\":" << step << ",\"file\":\"f." << step << ".png\",\"pad\":\"" << pad
        << "\"}\n";
    m << "{\"step\":20000,\"fi";  // cut short by a crash: taken out
  }
  ASSERT_GT(fs::file_size(d / "f.jsonl"), 200000000u);
  EXPECT_TRUE(opens_within_64_mb_more(d / "f.*.png"));
  // The cut line is gone, the 20,000 frames' lines kept.
  std::ifstream in(d / "f.jsonl");
  size_t lines = 0;
  std::string last;
  for (std::string line; std::getline(in, line); ++lines) last = line;
  EXPECT_EQ(lines, 20000u);
  EXPECT_EQ(last.compare(0, 14, "{\"step\":19999,"), 0);
}

// The listed frames' set: keys read from a manifest, then frames added past several merges of
// its unsorted tail, are all found, and no other.
TEST(Stream, ListedFramesFindEveryKeyAcrossMerges) {
  osao::ListedFrames listed;
  listed.start(1000);
  for (long long step = 0; step < 1000; ++step) listed.read(osao::ListedFrames::key(step, ""));
  listed.sort();
  for (long long step = 20000; step > 1000; --step) listed.add(osao::ListedFrames::key(step, "a"));
  for (long long step = 0; step < 1000; ++step) {
    EXPECT_TRUE(listed.has(osao::ListedFrames::key(step, ""))) << step;
    EXPECT_FALSE(listed.has(osao::ListedFrames::key(step, "a"))) << step;
  }
  for (long long step = 1001; step <= 20000; ++step) {
    EXPECT_TRUE(listed.has(osao::ListedFrames::key(step, "a"))) << step;
    EXPECT_FALSE(listed.has(osao::ListedFrames::key(step, ""))) << step;
  }
}

// The set of steps and views an earlier manifest lists is 8 bytes a line (a std::set of pairs
// took about 80: a 644 MB manifest of short lines, 1.7 GB at a restart): 3 million short lines
// (240 MB as that set) are taken up within 64 MB more, and a step among them drawn again still
// has its line replaced, a new one appended.
TEST(Stream, TheStepsOfAManifestOfManyShortLinesAreHeldCompactly) {
  fs::path d = osao::test::fresh_dir("stream_many_lines");
  const int steps = 3000000;
  {
    std::ofstream m(d / "f.jsonl");
    for (int step = 0; step < steps; ++step)
      m << "{\"step\":" << step << ",\"file\":\"f." << step << ".png\"}\n";
  }
  EXPECT_TRUE(opens_within_64_mb_more(d / "f.*.png"));
  osao::ImageStream stream(osao::StreamSettings{}, (d / "f.*.png").string());
  osao::FrameImage image;
  image.width = image.height = 512;
  image.rgba.assign(size_t(512) * 512 * 4, 255);
  osao::FrameFacts again;
  again.step = 1234567;
  stream.add(image, again, false);
  EXPECT_EQ(line_count(d / "f.jsonl"), size_t(steps));
  osao::FrameFacts fresh;
  fresh.step = steps;
  stream.add(image, fresh, false);
  EXPECT_EQ(line_count(d / "f.jsonl"), size_t(steps) + 1);
}
