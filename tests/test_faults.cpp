// Faults a long run meets: the disk fills up, the output directory turns read-only or vanishes,
// there is no EGL driver or no OpenGL 4.5. A frame that cannot be written is reported and
// skipped, nothing half-written stays, the simulation goes on, and frames resume when the output
// takes them again. The file-system faults are real: a small tmpfs that the test mounts.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "api_util.h"
#include "osao/osao.h"
#include "osao/osao_query.h"
#include "test_util.h"

namespace osao::test {
namespace {

// A tmpfs of `bytes` mounted for the test's lifetime at OSAO_TEST_OUTPUT/name.
struct SmallDisk {
  fs::path dir;
  std::string refused;  // why mounting failed, if it did
  std::string size;
  SmallDisk(const std::string& name, size_t bytes)
      : dir(output_path(name)), size("size=" + std::to_string(bytes)) {
    umount2(dir.c_str(), MNT_DETACH);  // left mounted by a run that crashed
    fresh_dir(name);
    if (mount("tmpfs", dir.c_str(), "tmpfs", 0, size.c_str()) != 0) refused = std::strerror(errno);
  }
  ~SmallDisk() {
    if (refused.empty()) umount2(dir.c_str(), MNT_DETACH);
  }
  void remount(unsigned long flags) {
    ASSERT_EQ(mount(nullptr, dir.c_str(), nullptr, MS_REMOUNT | flags, size.c_str()), 0)
        << std::strerror(errno);
  }
};

// Fills the file system of `file` with `file`, leaving `leave` bytes (whole pages) free.
void fill(const fs::path& file, size_t leave = 0) {
  struct statvfs v {};
  ASSERT_EQ(statvfs(file.parent_path().c_str(), &v), 0);
  size_t free = size_t(v.f_bavail) * v.f_frsize;
  ASSERT_GE(free, leave);
  std::ofstream out(file, std::ios::binary);
  std::vector<char> zeros(4096);
  for (size_t left = free - leave; left > 0 && out;) {
    size_t n = std::min(left, zeros.size());
    out.write(zeros.data(), std::streamsize(n));
    left -= n;
  }
  if (leave == 0)
    while (out.write(zeros.data(), 1)) out.flush();  // to the last byte
}

std::vector<std::string> listing(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// The report of the last rendered step names `step` and its file, written.
void frame_report(osao_context* c, int64_t step) {
  osao_frame_report r{};
  ASSERT_EQ(osao_last_report(c, &r), OSAO_OK);
  EXPECT_EQ(r.step, step);
  EXPECT_FALSE(r.dropped);
  EXPECT_TRUE(fs::exists(r.file)) << r.file;
}

std::string text_of(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A simulation loop in miniature: one context, the lattice, every message osao reports.
struct Simulation {
  Lattice atoms;
  osao_particles particles = atoms.view();
  osao_context* context = nullptr;
  std::vector<std::string> messages;
  fs::path log;

  // `queue` 0: each frame is written inside its execute, and so its errors come there.
  Simulation(const fs::path& out, const std::string& name, int queue = 0)
      : log(output_path(name + ".log")) {
    fs::remove(log);
    context = start("size 96 64 every 1 max_failures 2 queue " + std::to_string(queue) + " log " +
                    log.string() + "\noutput " + (out / "f.*.png").string() + "\n");
    osao_set_error_callback(
        context,
        [](osao_status, const char* m, void* self) {
          static_cast<Simulation*>(self)->messages.push_back(m);
        },
        this);
  }
  ~Simulation() { osao_finalize(context); }
  // One step the deck renders; under `on_error warn` it must always return OSAO_OK.
  void step(int64_t s) {
    EXPECT_EQ(osao_execute(context, s, 0.0, &particles, &atoms.box), OSAO_OK);
  }
  std::string last() const { return messages.empty() ? "" : messages.back(); }
};

std::string frame(int step) {
  char name[32];
  std::snprintf(name, sizeof name, "f.%09d.png", step);
  return name;
}

// A 512 KiB tmpfs named after the test, and a run writing to it whose frame 0 is written.
class FaultsOnSmallDisk : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string name =
        std::string("faults_") + ::testing::UnitTest::GetInstance()->current_test_info()->name();
    disk = std::make_unique<SmallDisk>(name, 512 * 1024);
    if (!disk->refused.empty())
      GTEST_SKIP() << "cannot mount a tmpfs (" << disk->refused
                   << "): the full-disk and read-only tests need root or CAP_SYS_ADMIN, as CI has";
    run = std::make_unique<Simulation>(disk->dir, name);
    ASSERT_TRUE(run->context);
    run->step(0);
  }
  std::unique_ptr<SmallDisk> disk;  // first: unmounted after the run has ended
  std::unique_ptr<Simulation> run;
};

TEST_F(FaultsOnSmallDisk, FullDiskSkipsFramesUnrenderedUntilSpaceReturns) {
  fill(disk->dir / "filler");
  run->step(1);
  EXPECT_NE(run->last().find("step 1: cannot write '" + (disk->dir / frame(1)).string() +
                             "': No space left on device"),
            std::string::npos)
      << run->last();
  // More full-disk frames than max_failures: each is reported and skipped without rendering,
  // and rendering stays on.
  for (int s = 2; s <= 4; ++s) {
    run->step(s);
    EXPECT_NE(run->last().find("step " + std::to_string(s) + ": frame skipped, not rendered"),
              std::string::npos)
        << run->last();
    EXPECT_NE(run->last().find("No space left on device"), std::string::npos) << run->last();
  }
  EXPECT_EQ(run->messages.size(), 4u);
  // No temporary, probe or partial file; the manifest lists the frame that was written.
  EXPECT_EQ(listing(disk->dir), (std::vector<std::string>{".f.jsonl.lock", frame(0), "f.jsonl",
                                                          "filler", "streams.txt", "viewer.html"}));
  EXPECT_EQ(manifest_files(disk->dir), std::vector<std::string>{frame(0)});

  fs::remove(disk->dir / "filler");  // space returns
  run->step(5);
  EXPECT_EQ(run->messages.size(), 4u) << run->last();
  EXPECT_EQ(std::string(osao_last_frame(run->context)), (disk->dir / frame(5)).string());
  EXPECT_EQ(manifest_files(disk->dir), (std::vector<std::string>{frame(0), frame(5)}));
  EXPECT_EQ(listing(disk->dir),
            (std::vector<std::string>{".f.jsonl.lock", frame(0), frame(5), "f.jsonl", "streams.txt",
                                      "viewer.html"}));
  // The same atoms: the frame after the fault is whole and equals the one before.
  const auto r = compare_images(disk->dir / frame(0), disk->dir / frame(5), Tolerance{0, 0});
  EXPECT_TRUE(r.passed) << r.message;
  const fs::path log_file = run->log;
  run.reset();  // osao_finalize: the summary line
  std::string log = text_of(log_file);
  EXPECT_NE(log.find("step 5: the output directory takes frames again"), std::string::npos) << log;
  EXPECT_NE(log.find("2 frames written, 4 failed"), std::string::npos) << log;
}

TEST_F(FaultsOnSmallDisk, ManifestLineCutByAFullDiskIsTakenBackWithItsFrame) {
  // The manifest ends 20 bytes before a page boundary, and the disk has room for the frame
  // only: its manifest line (over 100 bytes) is cut short by the full disk->
  const fs::path manifest = disk->dir / "f.jsonl";
  size_t size = fs::file_size(manifest), pad = 4096 - 20 - size % 4096;
  ASSERT_GT(pad, 12u);
  std::ofstream(manifest, std::ios::app) << "{\"pad\":\"" << std::string(pad - 11, 'x') << "\"}\n";
  ASSERT_EQ(fs::file_size(manifest) % 4096, 4096u - 20);
  const std::string before = text_of(manifest);
  const size_t frame_pages = (fs::file_size(disk->dir / frame(0)) + 4095) / 4096;
  fill(disk->dir / "filler", frame_pages * 4096);
  run->step(1);
  EXPECT_NE(run->last().find("step 1: cannot append to '" + manifest.string() +
                             "': No space left on device"),
            std::string::npos)
      << run->last();
  EXPECT_EQ(text_of(manifest), before);  // not a byte of the cut line stays
  EXPECT_EQ(listing(disk->dir), (std::vector<std::string>{".f.jsonl.lock", frame(0), "f.jsonl",
                                                          "filler", "streams.txt", "viewer.html"}));
  fs::remove(disk->dir / "filler");
  run->step(2);
  EXPECT_EQ(manifest_files(disk->dir), (std::vector<std::string>{frame(0), frame(2)}));
  EXPECT_EQ(text_of(manifest).substr(0, before.size()), before);
}

// Found by a hostile review: a step rendered again on a full disk replaced its old frame's file,
// and then the manifest's rewrite failed: "the frame is dropped", yet the file was the new
// picture and the manifest described the old one. The old file now stays until the manifest's
// line for the new one is in.
TEST_F(FaultsOnSmallDisk, AStepRenderedAgainOnAFullDiskKeepsItsOldFrameAndLine) {
  // A manifest of three pages, and room for a frame (and a page) but not for its rewrite.
  const fs::path manifest = disk->dir / "f.jsonl";
  std::ofstream(manifest, std::ios::app) << "{\"pad\":\"" << std::string(3 * 4096, 'x') << "\"}\n";
  const std::string lines = text_of(manifest), picture = text_of(disk->dir / frame(0));
  const size_t frame_pages = (picture.size() + 4095) / 4096;
  fill(disk->dir / "filler", (frame_pages + 1) * 4096);
  for (size_t k = 0; k < run->atoms.xyz.size(); k += 3) run->atoms.xyz[k] += 0.3;  // moved
  run->step(0);
  EXPECT_NE(
      run->last().find("step 0: cannot write '" + manifest.string() + "': No space left on device"),
      std::string::npos)
      << run->last();
  EXPECT_TRUE(text_of(disk->dir / frame(0)) == picture);  // the old frame, as the manifest says
  EXPECT_EQ(text_of(manifest), lines);
  EXPECT_EQ(listing(disk->dir), (std::vector<std::string>{".f.jsonl.lock", frame(0), "f.jsonl",
                                                          "filler", "streams.txt", "viewer.html"}));
  fs::remove(disk->dir / "filler");  // space returns: the step rendered again replaces both
  run->step(0);
  EXPECT_FALSE(text_of(disk->dir / frame(0)) == picture);
  EXPECT_EQ(manifest_files(disk->dir), std::vector<std::string>{frame(0)});
}

// Found by a hostile review: a movie on a full disk ended with "ffmpeg exited with status 1"
// and the name of a log of ffmpeg's messages that was empty (written on the same full disk),
// never saying the disk was full, and the run's summary said nothing of it. ffmpeg's messages
// are held in memory now, the cause is said with what to do, and the summary names the movie.
TEST(Faults, AMovieOnAFullDiskSaysSoAndTheSummaryNamesIt) {
  SmallDisk disk("faults_movie_full_disk", 512 * 1024);
  if (!disk.refused.empty()) GTEST_SKIP() << "cannot mount a tmpfs (" << disk.refused << ")";
  const fs::path frames = fresh_dir("faults_movie_full_disk_frames");
  const fs::path movie = disk.dir / "m.mp4", log = output_path("faults_movie_full_disk.log");
  fs::remove(log);
  osao_context* c =
      start("size 160 120 every 1 log " + log.string() + "\noutput " +
            (frames / "f.*.png").string() + "\nmovie " + movie.string() + " fps 10\n");
  ASSERT_TRUE(c);
  Reported said;
  osao_set_error_callback(c, on_error, &said);
  fill(disk.dir / "filler");
  Lattice atoms;
  const osao_particles p = atoms.view();
  for (int s = 0; s < 60; ++s) osao_execute(c, s, 0.0, &p, &atoms.box);
  osao_finalize(c);
  const std::string& all = said.all;
  EXPECT_NE(all.find("movie " + movie.string() + ": ffmpeg "), std::string::npos) << all;
  EXPECT_NE(all.find("(No space left on device: 0 KiB free in " + disk.dir.string() +
                     "; make room there or put the movie on another disk)"),
            std::string::npos)
      << all;
  EXPECT_FALSE(fs::exists(disk.dir / "m.mp4.ffmpeg.log"));  // not an empty log named
  EXPECT_EQ(all.find("ffmpeg's messages: "), std::string::npos) << all;
  const std::string summary = text_of(log);
  EXPECT_NE(summary.find("60 frames written, 0 failed; "), std::string::npos) << summary;
  EXPECT_TRUE(
      summary.find("; the movie " + movie.string() + " stopped at step ") != std::string::npos ||
      summary.find("; the movie " + movie.string() + " failed at the end") != std::string::npos)
      << summary;
}

TEST_F(FaultsOnSmallDisk, ReadOnlyOutputSkipsFramesUntilWritableAgain) {
  disk->remount(MS_RDONLY);  // root ignores permissions: only a read-only mount stops it
  run->step(1);
  EXPECT_NE(run->last().find("step 1: cannot write '" + (disk->dir / frame(1)).string() +
                             "': Read-only file system"),
            std::string::npos)
      << run->last();
  run->step(2);
  EXPECT_NE(run->last().find("frame skipped, not rendered"), std::string::npos) << run->last();
  EXPECT_NE(run->last().find("Read-only file system"), std::string::npos) << run->last();
  disk->remount(0);
  run->step(3);
  EXPECT_EQ(run->messages.size(), 2u) << run->last();
  EXPECT_EQ(manifest_files(disk->dir), (std::vector<std::string>{frame(0), frame(3)}));
  EXPECT_EQ(listing(disk->dir),
            (std::vector<std::string>{".f.jsonl.lock", frame(0), frame(3), "f.jsonl", "streams.txt",
                                      "viewer.html"}));
}

// Issue 15: a manifest replaced by a directory made every other frame render and then fail.
TEST(Faults, AManifestReplacedByADirectoryBlocksTheOutputAsAFullDiskDoes) {
  const fs::path out = fresh_dir("faults_manifest_dir");
  Simulation run(out, "faults_manifest_dir");  // max_failures 2
  ASSERT_TRUE(run.context);
  run.step(0);
  fs::remove(out / "f.jsonl");
  fs::create_directory(out / "f.jsonl");
  run.step(1);  // rendered, and then it cannot be listed: a failure
  EXPECT_NE(run.last().find("step 1: cannot append to '" + (out / "f.jsonl").string() +
                            "': Is a directory"),
            std::string::npos)
      << run.last();
  for (int s = 2; s <= 4; ++s) {  // more than max_failures: skipped unrendered, not counted
    run.step(s);
    EXPECT_NE(run.last().find("step " + std::to_string(s) +
                              ": frame skipped, not rendered: the "
                              "manifest " +
                              (out / "f.jsonl").string() + " is a directory"),
              std::string::npos)
        << run.last();
  }
  EXPECT_FALSE(fs::exists(out / frame(1)));  // a frame the manifest cannot list is not kept
  fs::remove(out / "f.jsonl");
  run.step(5);
  EXPECT_EQ(run.messages.size(), 4u) << run.last();
  EXPECT_EQ(manifest_files(out), std::vector<std::string>{frame(5)});  // a new manifest
  frame_report(run.context, 5);
}

// Directories planted at frame names (five in a row): each frame failed to be renamed into
// place, was taken as a blocked output ("the next ones are skipped, without rendering", which
// they were not: the probe passed), counted toward max_failures, and rendering switched off for
// the rest of the run. Now each is its own frame's error, not counted, and the next frames go
// on; with a queue too.
TEST(Faults, DirectoriesPlantedAtFrameNamesFailTheirFramesOnlyAndRenderingStaysOn) {
  for (const int queue : {0, 2}) {
    const fs::path out = fresh_dir("faults_frame_dirs_" + std::to_string(queue));
    Simulation run(out, "faults_frame_dirs_" + std::to_string(queue), queue);  // max_failures 2
    ASSERT_TRUE(run.context);
    for (int s = 1; s <= 5; ++s) fs::create_directory(out / frame(s));
    for (int s = 0; s <= 8; ++s) run.step(s);
    osao_flush(run.context);
    for (int s = 1; s <= 5; ++s) {
      const std::string said = "step " + std::to_string(s) + ": cannot write '" +
                               (out / frame(s)).string() + "': a directory is in its place";
      bool found = false;
      for (const std::string& m : run.messages) found |= m.find(said) != std::string::npos;
      EXPECT_TRUE(found) << queue << ": " << said;
    }
    for (const std::string& m : run.messages) {
      EXPECT_EQ(m.find("rendering switched off"), std::string::npos) << queue << ": " << m;
      EXPECT_EQ(m.find("without rendering"), std::string::npos) << queue << ": " << m;
    }
    EXPECT_EQ(manifest_files(out),
              (std::vector<std::string>{frame(0), frame(6), frame(7), frame(8)}))
        << queue;
    for (int s = 1; s <= 5; ++s) EXPECT_TRUE(fs::is_directory(out / frame(s)));
  }
}

// A manifest that cannot be written while its directory can (a chmod a-w mid-run; root, which
// the tests are, ignores permissions: a read-only bind mount of the file): each frame rendered
// and failed to be listed, counted toward max_failures, and rendering switched off for the rest
// of the run, also after the manifest was writable again.
TEST(Faults, AManifestThatCannotBeWrittenBlocksTheOutputUntilItCan) {
  const fs::path out = fresh_dir("faults_manifest_ro");
  Simulation run(out, "faults_manifest_ro");  // max_failures 2
  ASSERT_TRUE(run.context);
  run.step(0);
  const std::string manifest = (out / "f.jsonl").string();
  if (mount(manifest.c_str(), manifest.c_str(), nullptr, MS_BIND, nullptr) != 0)
    GTEST_SKIP() << "cannot bind-mount the manifest (" << std::strerror(errno) << ")";
  ASSERT_EQ(mount(nullptr, manifest.c_str(), nullptr, MS_REMOUNT | MS_BIND | MS_RDONLY, nullptr), 0)
      << std::strerror(errno);
  run.step(1);  // rendered, and then it cannot be listed: a failure
  EXPECT_NE(run.last().find("step 1: cannot append to '" + manifest + "': Read-only file system"),
            std::string::npos)
      << run.last();
  for (int s = 2; s <= 4; ++s) {  // more than max_failures: skipped unrendered, not counted
    run.step(s);
    EXPECT_NE(run.last().find("step " + std::to_string(s) +
                              ": frame skipped, not rendered: the manifest " + manifest +
                              " cannot be written (Read-only file system)"),
              std::string::npos)
        << run.last();
  }
  umount2(manifest.c_str(), MNT_DETACH);
  run.step(5);
  EXPECT_EQ(run.messages.size(), 4u) << run.last();
  EXPECT_EQ(manifest_files(out), (std::vector<std::string>{frame(0), frame(5)}));
}

// Issue 17: with a queue, a frame's write error reaches the caller at a later step, with the
// frame's own step: `queue 1` at the very next one.
TEST_F(FaultsOnSmallDisk, AQueuedFramesWriteErrorComesAtTheNextStepWithItsStep) {
  run.reset();  // frame 0 is written and listed
  run = std::make_unique<Simulation>(disk->dir, "faults_queued", 1);
  fill(disk->dir / "filler");
  run->step(1);  // rendered and queued: nothing known yet
  EXPECT_TRUE(run->messages.empty()) << run->last();
  run->step(2);
  ASSERT_EQ(run->messages.size(), 2u) << run->last();
  EXPECT_NE(run->messages[0].find("step 1: cannot write '" + (disk->dir / frame(1)).string() +
                                  "': No space left on device"),
            std::string::npos)
      << run->messages[0];
  EXPECT_NE(run->last().find("step 2: frame skipped, not rendered"), std::string::npos)
      << run->last();
  fs::remove(disk->dir / "filler");
  run->step(3);
  // The last frame cannot be written either (a directory stands at its name): its error comes
  // at finalize, with its step.
  fs::create_directory(disk->dir / frame(4));
  run->step(4);
  EXPECT_EQ(run->messages.size(), 2u) << run->last();
  osao_finalize(run->context);
  run->context = nullptr;
  ASSERT_EQ(run->messages.size(), 3u);
  EXPECT_NE(run->last().find("step 4: cannot write '" + (disk->dir / frame(4)).string() +
                             "': a directory is in its place"),
            std::string::npos)
      << run->last();
  EXPECT_EQ(manifest_files(disk->dir), (std::vector<std::string>{frame(0), frame(3)}));
}

// Under `abort` the status of a queued frame's failure is the return of the next step's execute.
TEST(Faults, UnderAbortAQueuedFramesFailureIsTheNextExecutesStatus) {
  const fs::path out = fresh_dir("faults_queued_abort");
  osao_context* c = start("size 96 64 every 1 queue 1 log none on_error abort\noutput " +
                          (out / "f.*.png").string() + "\n");
  ASSERT_TRUE(c);
  Lattice atoms;
  osao_particles p = atoms.view();
  fs::create_directory(out / frame(1));
  EXPECT_EQ(osao_execute(c, 0, 0.0, &p, &atoms.box), OSAO_OK);
  EXPECT_EQ(osao_execute(c, 1, 0.0, &p, &atoms.box), OSAO_OK);
  EXPECT_EQ(osao_execute(c, 2, 0.0, &p, &atoms.box), OSAO_ERROR_IO);
  EXPECT_NE(std::string(osao_last_error(c)).find("step 1: cannot write"), std::string::npos)
      << osao_last_error(c);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  EXPECT_EQ(manifest_files(out), std::vector<std::string>{frame(0)});
}

// Every I/O failure names the system's reason (docs/reliability.md, "I/O failure messages").
TEST_F(FaultsOnSmallDisk, AFullDiskAtInitializeIsAnErrorWithTheSystemsReason) {
  fill(disk->dir / "filler");
  osao_context* c = nullptr;
  const std::string deck = "size 32 32 log none\noutput " + (disk->dir / "other.*.png").string();
  EXPECT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_ERROR_IO);
  EXPECT_NE(std::string(osao_last_error(nullptr))
                .find("the output directory '" + disk->dir.string() +
                      "' is not writable (No space left on device)"),
            std::string::npos)
      << osao_last_error(nullptr);
}

TEST(Faults, ALogThatCannotBeWrittenIsSaidOnceWithTheReasonAndTheFramesGoOn) {
  const fs::path out = fresh_dir("faults_log_full");
  ::testing::internal::CaptureStderr();
  osao_context* c =
      start("size 32 32 every 1 queue 0 log /dev/full\noutput " + (out / "f.*.png").string());
  ASSERT_TRUE(c);
  Lattice atoms;
  osao_particles p = atoms.view();
  for (int step = 0; step < 3; ++step)
    EXPECT_EQ(osao_execute(c, step, 0.0, &p, &atoms.box), OSAO_OK);
  EXPECT_EQ(osao_finalize(c), OSAO_OK);
  const std::string said = ::testing::internal::GetCapturedStderr();
  // Said at the first line that could not be written (the start), and not again.
  EXPECT_EQ(said,
            "osao: cannot write the log '/dev/full': No space left on device; the progress lines "
            "are lost, the frames go on\n");
  EXPECT_EQ(manifest_files(out).size(), 3u);
}

TEST(Faults, VanishedOutputDirectoryIsNotRecreatedAndFramesResumeWhenItIsBack) {
  const fs::path out = fresh_dir("faults_vanish") / "frames";
  Simulation run(out, "faults_vanish");
  ASSERT_TRUE(run.context);
  run.step(0);
  fs::remove_all(out);
  run.step(1);
  EXPECT_NE(run.last().find("step 1: cannot write '" + (out / frame(1)).string() +
                            "': No such file or directory"),
            std::string::npos)
      << run.last();
  run.step(2);
  EXPECT_NE(run.last().find("frame skipped, not rendered"), std::string::npos) << run.last();
  // A vanished mount point must not be filled on the file system below it: osao waits.
  EXPECT_FALSE(fs::exists(out));
  fs::create_directories(out);
  run.step(3);
  EXPECT_EQ(run.messages.size(), 2u) << run.last();
  EXPECT_EQ(manifest_files(out), std::vector<std::string>{frame(3)});
  EXPECT_EQ(listing(out), (std::vector<std::string>{".f.jsonl.lock", frame(3), "f.jsonl",
                                                    "streams.txt", "viewer.html"}));
}

// The output directory replaced by a symbolic link mid-run: reopened by its path when the
// probe found it back, the link was followed and the frames went where it pointed. Now it is
// refused as every other link, and frames resume when a directory is there again.
TEST(Faults, AnOutputDirectoryReplacedByALinkIsNotFollowed) {
  const fs::path base = fresh_dir("faults_dir_link");
  const fs::path out = base / "frames", elsewhere = base / "elsewhere";
  fs::create_directories(elsewhere);
  Simulation run(out, "faults_dir_link");
  ASSERT_TRUE(run.context);
  run.step(0);
  fs::remove_all(out);
  fs::create_directory_symlink(elsewhere, out);
  for (int s = 1; s <= 3; ++s) run.step(s);
  EXPECT_NE(run.last().find("it is a symbolic link now, which osao does not follow"),
            std::string::npos)
      << run.last();
  EXPECT_TRUE(fs::is_empty(elsewhere)) << listing(elsewhere).size();
  fs::remove(out);
  fs::create_directories(out);
  run.step(4);
  EXPECT_EQ(manifest_files(out), std::vector<std::string>{frame(4)});
  // A link that is the output directory from the start is the user's choice: followed.
  const fs::path chosen = base / "chosen";
  fs::create_directory_symlink(elsewhere, chosen);
  Simulation linked(chosen, "faults_dir_link_chosen");
  ASSERT_TRUE(linked.context);
  linked.step(0);
  EXPECT_EQ(manifest_files(elsewhere), std::vector<std::string>{frame(0)});
}

// A host that changes its working directory mid-run (LAMMPS `shell cd`, Python os.chdir): the
// probe of a blocked output reopened a relative output directory from the new one, and found
// none there (frames never resumed) or another of its name (frames went on there). It is
// reopened where it was at set-up.
TEST(Faults, ABlockedRelativeOutputIsProbedWhereItWasWhenTheHostChangesDirectory) {
  const fs::path base = fresh_dir("faults_chdir");
  fs::create_directories(base / "elsewhere" / "frames");
  WorkingDirectory cwd(base);
  Simulation run("frames", "faults_chdir");
  ASSERT_TRUE(run.context);
  cwd.change(base / "elsewhere");
  run.step(0);
  fs::remove(base / "frames" / "f.jsonl");
  fs::create_directory(base / "frames" / "f.jsonl");
  run.step(1);  // rendered, and then it cannot be listed: the output is blocked
  run.step(2);  // skipped unrendered
  EXPECT_NE(run.last().find("step 2: frame skipped, not rendered"), std::string::npos)
      << run.last();
  fs::remove(base / "frames" / "f.jsonl");
  run.step(3);
  EXPECT_EQ(run.messages.size(), 2u) << run.last();
  EXPECT_EQ(manifest_files(base / "frames"), std::vector<std::string>{frame(3)});
  EXPECT_TRUE(fs::is_empty(base / "elsewhere" / "frames"));
}

// A process the test ran (the MD example, a C host): its exit status and its output.
struct MdRun {
  int status;
  std::string output;
};

size_t count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

#ifdef OSAO_MD_ARGON
// The MD example run with `env`.
MdRun run_md(const std::string& env, const fs::path& out, const std::string& deck = "") {
  // A log of its own per output directory: ctest runs the tests that call this side by side.
  std::string log = output_path(out.filename().string() + "_md.log");
  std::string command = env + " " OSAO_MD_ARGON " --atoms 4000 --steps 20 --every 5 --output '" +
                        (out / "a.*.png").string() + "'" +
                        (deck.empty() ? "" : " --deck '" + deck + "'") + " > " + log +
                        " 2>&1 </dev/null";
  int rc = std::system(command.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, text_of(log)};
}

size_t images(const fs::path& dir) {
  size_t n = 0;
  if (fs::exists(dir))
    for (const auto& e : fs::directory_iterator(dir)) n += e.path().extension() == ".png";
  return n;
}

TEST(Faults, WithoutEglOrOpenGl45TheSimulationRunsOnWithoutImagesSayingSoOnce) {
  struct Case {
    const char* env;
    const char* missing;
  };
  for (Case c : {Case{"__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent/vendor.json",
                      "no EGL display could be opened"},
                 Case{"MESA_GL_VERSION_OVERRIDE=3.3", "the driver offers OpenGL 3.3"}}) {
    fs::path d = fresh_dir("faults_no_gl");
    MdRun r = run_md(c.env, d);
    EXPECT_EQ(r.status, 0) << c.env << "\n" << r.output;
    EXPECT_EQ(count(r.output, c.missing), 1u) << r.output;
    EXPECT_EQ(count(r.output, "the simulation goes on without images"), 1u) << r.output;
    EXPECT_NE(r.output.find("md_argon: 20 steps of"), std::string::npos) << r.output;
    EXPECT_EQ(images(d), 0u);
    // Under `on_error abort` the run stops at initialize, with the same message.
    fs::path deck = d / "abort.deck";
    std::ofstream(deck) << "on_error abort\n";
    r = run_md(c.env, d, deck.string());
    EXPECT_EQ(r.status, 1) << r.output;
    EXPECT_NE(r.output.find("osao_initialize failed (status 4): "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.missing), std::string::npos) << r.output;
  }
}

TEST(Faults, EglPlatformOfTheEnvironmentDoesNotMatter) {
  // osao names its EGL platform (device, else surfaceless): one that is not there in
  // EGL_PLATFORM changes nothing.
  fs::path d = fresh_dir("faults_egl_platform");
  MdRun r = run_md("EGL_PLATFORM=wayland", d);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(images(d), 5u) << r.output;  // steps 0, 5, 10, 15, 20
}
#endif

#ifdef OSAO_PLAIN_HOST
// tests/plain_host.c run by bash as `command` (PLAIN_HOST in it is its path), with a deck of
// `deck` writing into `out`; its exit status and what it said on stdout and stderr (the
// command may redirect them itself).
MdRun run_host(const std::string& command, const fs::path& out, const std::string& deck) {
  const fs::path deck_file = out / "host.deck", log = output_path(out.filename().string() + ".log");
  std::ofstream(deck_file) << "size 64 48 every 1\noutput " << (out / "f.*.png").string() << "\n"
                           << deck << "\n";
  std::string line = command;
  for (size_t at; (at = line.find("PLAIN_HOST")) != std::string::npos;)
    line.replace(at, 10, std::string(OSAO_PLAIN_HOST " '") + deck_file.string() + "'");
  const std::string script = output_path(out.filename().string() + ".sh");
  std::ofstream(script) << line << "\n";
  const int rc =
      std::system(("bash '" + script + "' > '" + log.string() + "' 2>&1 </dev/null").c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, text_of(log)};
}

// Found by a hostile review: under a limit on tasks (a cgroup's pids.max, as Slurm and
// Kubernetes set) or stacks too large for the address space, GNU OpenMP could not start a thread
// at the first frame and ended the host (exit 1, "Thread creation failed"), which osao could not
// catch. The threads are started at set-up now, osao's teams held to those that started.
TEST(Faults, AThreadThatCannotBeStartedDoesNotEndTheHost) {
  if (kAddressSanitizer) GTEST_SKIP() << "an address-space limit under AddressSanitizer";
  // 1 GB stacks (ulimit -s; OMP_STACKSIZE) under a 3 GB address space: the process and one more
  // thread's stack fit, not four.
  for (const char* limit : {"ulimit -s 1000000", "export OMP_STACKSIZE=1G"}) {
    const fs::path out = fresh_dir("faults_thread_limit");
    const MdRun r = run_host(std::string("export OMP_NUM_THREADS=4 LP_NUM_THREADS=1; ") + limit +
                                 " && ulimit -v 3000000 && exec PLAIN_HOST 3",
                             out, "log screen");
    EXPECT_EQ(r.status, 0) << limit << "\n" << r.output;
    EXPECT_EQ(count(r.output, "finalize 0"), 1u) << limit << "\n" << r.output;
    EXPECT_EQ(count(r.output, "osao draws on "), 1u) << limit << "\n" << r.output;
    EXPECT_NE(r.output.find(", not 4: the system refused to start another"), std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("MiB: ulimit -s, OMP_STACKSIZE"), std::string::npos) << r.output;
    EXPECT_EQ(manifest_files(out), (std::vector<std::string>{frame(0), frame(1), frame(2)}))
        << r.output;
  }
  // Without a limit nothing is said.
  const fs::path out = fresh_dir("faults_thread_limit");
  const MdRun r = run_host("OMP_NUM_THREADS=4 exec PLAIN_HOST 1", out, "log screen");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(count(r.output, "osao draws on "), 0u) << r.output;
}

// Found by a hostile review: `./md | head` ended the host by SIGPIPE (exit 141) at the first
// progress line after head had gone. The log is given up, said once on stderr; the frames go on.
TEST(Faults, AClosedPipeOnTheScreenLogDoesNotEndTheHost) {
  const fs::path out = fresh_dir("faults_closed_pipe");
  const std::string err = output_path("faults_closed_pipe.err");
  const MdRun r = run_host(
      "PLAIN_HOST 20 20 2>'" + err + "' | head -c 10 >/dev/null; echo \"status ${PIPESTATUS[0]}\"",
      out, "log screen");
  const std::string said = text_of(err);
  EXPECT_NE(r.output.find("status 0"), std::string::npos) << r.output << said;
  // Once on stderr, once to the host's callback.
  EXPECT_EQ(count(said,
                  "osao: cannot write the log 'screen': Broken pipe (its reader has gone); "
                  "no more progress lines are written"),
            1u)
      << said;
  EXPECT_EQ(count(said, "osao status 0: cannot write the log"), 1u) << said;
  EXPECT_NE(said.find("cannot write the log 'screen': Broken pipe"), std::string::npos) << said;
  EXPECT_NE(said.find("finalize 0"), std::string::npos) << said;
  EXPECT_EQ(manifest_files(out).size(), 20u) << said;
}

// Found by a hostile review: a movie past the file-size limit (ulimit -f, which batch systems
// set) ended with "ffmpeg was killed by signal 25" and a log's name, not the limit.
TEST(Faults, AMovieAtTheFileSizeLimitSaysSo) {
  const fs::path out = fresh_dir("faults_movie_size_limit");
  // 100 KiB: each frame (JPEG), the manifest and the page fit; the movie of 120 frames does not.
  const MdRun r = run_host("ulimit -f 100 && exec PLAIN_HOST 120", out,
                           "size 320 240 output " + (out / "f.*.jpg").string() + " movie " +
                               (out / "m.mp4").string() + " fps 10");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("ffmpeg was killed by signal 25"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(SIGXFSZ: the movie reached the file size limit of 100 KiB, ulimit -f; "
                          "raise it or write a shorter movie)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("120 frames written, 0 failed; "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("; the movie " + (out / "m.mp4").string()), std::string::npos)
      << r.output;
}

// Found by a hostile review: a C host that returned from main (or called exit()) without
// osao_finalize left its finished movie hidden as `.NAME.osao-tmp.*-movie.mp4` and the stream's
// lock. At the process's exit the stream is closed as osao_finalize would.
TEST(Faults, AHostThatExitsWithoutFinalizeLeavesItsMovieAndNoLock) {
  const fs::path out = fresh_dir("faults_exit_without_finalize");
  const fs::path movie = out / "run.mp4";
  const MdRun r = run_host("exec PLAIN_HOST 5 0 exit", out, "movie " + movie.string() + " fps 10");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(count(r.output, "the process exited without osao_finalize"), 1u) << r.output;
  EXPECT_EQ(count(r.output, "5 frames written, 0 failed"), 1u) << r.output;
  EXPECT_EQ(manifest_files(out).size(), 5u);
  EXPECT_GT(fs::exists(movie) ? fs::file_size(movie) : 0, 1000u) << r.output;
  for (const std::string& name : listing(out))
    EXPECT_TRUE(name.find("osao-tmp") == std::string::npos && name != ".f.jsonl.lock") << name;
}
#endif

}  // namespace
}  // namespace osao::test
