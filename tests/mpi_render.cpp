// Run under mpiexec: renders one frame of a fixed scene whose particles are split over the
// ranks, through the C API (rank 0 writes OUT/f.000000000.png), and checks on rank 0 that the
// reduced density volume equals the volume of all particles computed alone.
// Usage: mpi_render OUT MODE [per_node|per_gpu|every_rank]: the deck's `renderers` (left out:
// its default), so that every mode runs with one rendering rank and with a rank each
//   slabs: rank r holds the particles of the r-th slab in x (boundary particles included)
//   mixed: rank r holds every r-th particle: every rank covers the whole picture (compositing
//          then reduces the union rectangle in pieces instead of gathering rectangles)
//   empty: the same, but rank 1's slab goes to rank 0, so rank 1 holds none
//   one:   every particle on the last rank
//   bad:   slabs, and each rank adds a particle with a NaN coordinate and one far beyond the
//          non-periodic z side: the picture is that of slabs, and the manifest counts one of
//          each per rank (summed over the ranks)
//   subbox: slabs, but each rank passes its own slab as the box (a caller's mistake), then
//           one rank a tilted cell: every rank must get OSAO_ERROR_ARGUMENT, and none may hang
//   fail-context, fail-volume, fail-draw: slabs, with rank 2 failing at that stage (context:
//           rank 2 hides its EGL drivers itself; volume, draw: a test double of the ranks
//           fails there): under `on_error abort` every rank must get the error and rank 2's
//           message, under `warn` every rank must go on and switch rendering off together
//   fail-renderer: fail-context on rank 0, the rank that draws for all under `renderers
//           per_node`: every rank gets its error (abort) or goes on without images (warn)
//   noegl: slabs, every rank but 0 without EGL drivers: under `renderers per_node` they make no
//           GL context, so the picture is that of slabs
//   nulldeck: rank 1 passes a NULL deck: every rank gets OSAO_ERROR_ARGUMENT, none hangs
//   refused: the last rank's binding refuses its call (osao_execute_refused): every rank drops
//           the frame with its message (warn: OSAO_OK; abort: OSAO_ERROR_ARGUMENT), none hangs
//   vanish: rank 0's output directory vanishes after frame 0 and is back before frame 3:
//           every rank skips frames 1 and 2 and no rank waits; frame 3 is written
//   sizes: slabs with three sizes of sphere (radius per type): the mean radius, which sets the
//          volume's grid, is the same on any ranks (each rank's first 1024 particles, the sample
//          it was, gave 1 rank type 1's radius alone and 3 ranks a mean of all three)
//   fsaa: slabs, supersampled (`fsaa yes`): averaged after compositing, the same on any ranks
//   overlays: slabs with `zoom box`, labels and a scale bar: every rank that draws leaves them
//           the same room, so the framing is the same on any ranks
//   transparent, tmixed: slabs and mixed, with two types see-through (`opacity`): every rank's
//           transparent spheres tested against the composited depth, their sums added on rank 0
//           (the same picture on any ranks)
//   deferred: slabs, two views, three steps, with `queue 2` (each frame read back and
//           composited at the next step, flush or finalize; within its own step where the CPU
//           shaded it) and `queue 0`: the files are equal byte for byte, in the same order; then
//           the read-back fails on the last rank: every rank reports it with the frame's step
//           and goes on
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "egl_context.h"
#include "frame/parallel.h"
#include "frame/pipeline.h"
#include "osao/osao.h"
#include "osao/osao_query.h"
#include "particles.h"
#include "run.h"

namespace {

struct Scene {
  std::vector<double> xyz;
  std::vector<int32_t> type;
  osao_box box{{0, 0, 0}, {24, 16, 12}, {1, 1, 0}};
};

// A dense random liquid with a cavity, plus particles exactly on the slab boundaries of every
// rank count from 1 to 4, and particles straddling the periodic faces.
Scene make_scene() {
  Scene s;
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(0, 1);
  while (s.type.size() < 3000) {
    double x = 24 * u(rng), y = 16 * u(rng), z = 1 + 10 * u(rng);
    if ((x - 12) * (x - 12) + (y - 8) * (y - 8) + (z - 6) * (z - 6) < 16) continue;
    for (double v : {x, y, z}) s.xyz.push_back(v);
    s.type.push_back(1 + int(s.type.size() % 3));
  }
  for (double x : {0.0, 6.0, 8.0, 12.0, 16.0, 18.0, 23.999})
    for (int k = 0; k < 12; ++k) {
      for (double v : {x, 1.0 + k * 1.2, 11.5}) s.xyz.push_back(v);
      s.type.push_back(4);
    }
  return s;
}

int owner(double x, int size, const std::string& mode) {
  if (mode == "one") return size - 1;
  int r = std::min(size - 1, int(x / 24.0 * size));
  if (mode == "empty" && size > 1 && r == 1) r = 0;
  return r;
}

const char* const kInjected = "a failure injected by the test";
// The sizes of mode `sizes`, in the deck and in the volume check's settings.
const char* const kSizes = "radius 1 0.3 radius 2 0.7 radius 3 0.45\n";

// This process finds no EGL driver from now on (as a node without one would).
void hide_egl() {
  setenv("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent/no_egl_vendor.json", 1);
}

// The density-volume reduction on rank 2 fails as a GL error there would: it takes part in the
// reduction, saying it failed, then throws.
class FailingVolume : public osao::Collectives {
 public:
  explicit FailingVolume(osao::MpiCollectives& mpi) : mpi_(mpi) {}
  bool reduce_bounds(bool ok, osao::Bounds& b, osao::RadiusSum& r, osao::PackCounts& n,
                     const osao::Box* box) override {
    return mpi_.reduce_bounds(ok, b, r, n, box);
  }
  bool reduce_range(bool ok, double& lo, double& hi, std::vector<double>& counts) override {
    return mpi_.reduce_range(ok, lo, hi, counts);
  }
  bool reduce_volume(bool ok, osao::VolumeData& density) override {
    if (mpi_.rank != 2) return mpi_.reduce_volume(ok, density);
    mpi_.reduce_volume(false, density);
    throw std::runtime_error(std::string(kInjected) + " at the volume stage");
  }

 private:
  osao::MpiCollectives& mpi_;
};

// The ranks of MPI_COMM_WORLD, with rank 2 (or the last, if fewer) failing at `stage` (volume,
// draw, read back, transparency: the see-through spheres' pass, which under `renderers
// per_node` only rank 0 runs and every rank must hear of).
class FailingRanks : public osao::Ranks {
 public:
  // `every`: only every `every`-th time the stage is agreed on fails, from the `first`-th on
  // (counted from 0).
  explicit FailingRanks(const std::string& stage, int every = 1, int first = 0)
      : Ranks(MPI_COMM_WORLD), stage_(stage), every_(every), first_(first) {}
  bool agree(const char* stage, bool ok, osao_status& status, std::string& why) override {
    int size = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    if (rank() == std::min(2, size - 1) && stage_ == stage && seen_++ >= first_ &&
        (seen_ - 1 - first_) % every_ == 0)
      ok = false, status = OSAO_ERROR_GL,
      why = std::string(kInjected) + " at the " + stage_ + " stage";
    return Ranks::agree(stage, ok, status, why);
  }
  osao::Collectives* collectives() override {
    return stage_ == "volume" ? &volume_ : Ranks::collectives();
  }

 private:
  std::string stage_;
  int every_, first_, seen_ = 0;
  FailingVolume volume_{*mpi()};
};

}  // namespace

// The stage a `fail-STAGE` mode names: `fail-hand_over` is the stage "hand over".
std::string stage_of(const std::string& mode) {
  std::string stage = mode.substr(5);
  std::replace(stage.begin(), stage.end(), '_', ' ');
  return stage;
}

// Every other frame fails (steps 0, 2, 4 ...) under `max_failures 2`: never two in a row, so
// rendering stays on, on every rank alike. Rank 0 alone writes the frames between: the ranks
// must reset their count of failures in a row together, or some switch off while rank 0 waits
// for them in the next frame's collectives. Returns 1 if wrong.
int check_intermittent_failure(const std::string& out, const std::string& deck, osao_particles& p,
                               const osao_box& box, int rank) {
  osao_context* c = nullptr;
  const std::string with_policy = deck + "on_error warn max_failures 2 queue 0\n";
  if (osao::initialize_with(std::make_unique<FailingRanks>("draw", 2), nullptr, with_policy.c_str(),
                            &c) != OSAO_OK) {
    std::fprintf(stderr, "rank %d: %s\n", rank, osao_last_error(nullptr));
    return 1;
  }
  int failed = 0;
  for (int step = 0; step < 6; ++step)
    if (osao_execute(c, step, 0.0, &p, &box) != OSAO_OK) {
      std::fprintf(stderr, "rank %d, step %d: not rendered: %s\n", rank, step, osao_last_error(c));
      failed = 1;
    }
  osao_finalize(c);
  if (rank == 0 && !std::filesystem::exists(out + "/f.000000005.png")) {
    std::fprintf(stderr, "frame 5 was not written\n");
    failed = 1;
  }
  return failed;
}

// Two views a step under `queue 0`; step 0's second view fails to draw, after its first was
// written. The first stays on disk, but it must not be ended with step 1's views: step 1's log
// lists its own two views and nothing of step 0. Returns 1 if wrong.
int check_failure_between_views(const std::string& out, const std::string& deck, osao_particles& p,
                                const osao_box& box, int rank) {
  if (rank == 0) std::filesystem::remove_all(out);  // no frame of an earlier run
  MPI_Barrier(MPI_COMM_WORLD);
  osao_context* c = nullptr;
  const std::string two_views = deck + "views a 70 20 b 20 70 on_error warn queue 0\n";
  if (osao::initialize_with(std::make_unique<FailingRanks>("draw", 1 << 30, 1), nullptr,
                            two_views.c_str(), &c) != OSAO_OK) {
    std::fprintf(stderr, "rank %d: %s\n", rank, osao_last_error(nullptr));
    return 1;
  }
  std::vector<std::string> lines;
  osao_set_log_callback(
      c,
      [](const char* line, void* to) {
        static_cast<std::vector<std::string>*>(to)->push_back(line);
      },
      &lines);
  int failed = 0;
  if (osao_execute(c, 0, 0.0, &p, &box) != OSAO_OK ||
      std::string(osao_last_error(c)).find(kInjected) == std::string::npos) {
    std::fprintf(stderr, "rank %d, step 0: not the injected failure: %s\n", rank,
                 osao_last_error(c));
    failed = 1;
  }
  lines.clear();
  if (osao_execute(c, 1, 0.0, &p, &box) != OSAO_OK) {
    std::fprintf(stderr, "rank %d, step 1: %s\n", rank, osao_last_error(c));
    failed = 1;
  }
  osao_finalize(c);
  if (rank != 0) return failed;
  int own = 0;
  for (const std::string& line : lines) {
    if (line.find("step 0: ") != std::string::npos) {
      std::fprintf(stderr, "step 1 ended a view of step 0: %s\n", line.c_str());
      failed = 1;
    }
    own += line.rfind("step 1: ", 0) == 0 && line.find("particles") != std::string::npos;
  }
  if (own != 2) {
    std::fprintf(stderr, "step 1 logged %d views, not 2\n", own);
    failed = 1;
  }
  for (const char* file : {"f.a.000000000.png", "f.a.000000001.png", "f.b.000000001.png"})
    if (!std::filesystem::exists(out + "/" + file)) {
      std::fprintf(stderr, "%s was not written\n", file);
      failed = 1;
    }
  return failed;
}

// Rank `failing` (2, or 0 for `renderer`: its context) fails at `stage`; checks on every rank what
// each policy makes of it. Returns 1 if wrong.
int check_injected_failure(const std::string& stage, const std::string& deck, osao_particles& p,
                           const osao_box& box, int rank) {
  const bool context = stage == "context" || stage == "renderer";
  const int failing = stage == "renderer" ? 0 : 2;
  const std::string expected = context ? "no EGL display" : kInjected;
  const std::string prefix = "rank " + std::to_string(failing) + ": ";
  int failed = 0;
  auto expect = [&](bool ok, const std::string& what, const char* message) {
    if (ok) return;
    std::fprintf(stderr, "rank %d, fail-%s: %s; message: %s\n", rank, stage.c_str(), what.c_str(),
                 message);
    failed = 1;
  };
  auto names = [&](const char* message) {
    std::string m = message;
    return m.find(expected) != std::string::npos &&
           (rank != 0 || failing == 0 || m.find(prefix) != std::string::npos);
  };
  for (const char* policy : {"abort", "warn"}) {
    const std::string with_policy = deck + "on_error " + policy + " max_failures 2\n";
    osao_context* c = nullptr;
    // No EGL driver on the failing rank: its own environment, set here (osao reads none of it).
    if (context && rank == failing) hide_egl();
    osao_status s =
        context ? osao_initialize(nullptr, with_policy.c_str(), MPI_Comm_c2f(MPI_COMM_WORLD), &c)
                : osao::initialize_with(std::make_unique<FailingRanks>(stage), nullptr,
                                        with_policy.c_str(), &c);
    const bool abort = std::string(policy) == "abort";
    if (context) {
      if (abort) {
        expect(s == OSAO_ERROR_GL && !c, "initialize did not fail with OSAO_ERROR_GL",
               osao_last_error(nullptr));
        expect(names(osao_last_error(nullptr)), "not rank 2's message", osao_last_error(nullptr));
      } else {
        expect(s == OSAO_OK && c, "initialize failed under warn", osao_last_error(nullptr));
        expect(names(osao_last_error(c)), "not rank 2's message", osao_last_error(c));
        expect(osao_execute(c, 0, 0.0, &p, &box) == OSAO_SKIPPED, "rendering is not off",
               osao_last_error(c));
      }
    } else {
      expect(s == OSAO_OK, "initialize failed", osao_last_error(nullptr));
      if (abort) {
        expect(osao_execute(c, 0, 0.0, &p, &box) == OSAO_ERROR_GL, "execute did not fail",
               osao_last_error(c));
        expect(names(osao_last_error(c)), "not rank 2's message", osao_last_error(c));
      } else {
        // Two failed frames in a row (max_failures 2) switch rendering off on every rank.
        for (int step = 0; step < 2; ++step) {
          expect(osao_execute(c, step, 0.0, &p, &box) == OSAO_OK, "a failed frame was not skipped",
                 osao_last_error(c));
          if (step == 0)
            expect(names(osao_last_error(c)), "not rank 2's message", osao_last_error(c));
        }
        expect(osao_execute(c, 2, 0.0, &p, &box) == OSAO_SKIPPED, "rendering is not off",
               osao_last_error(c));
      }
    }
    osao_finalize(c);
  }
  return failed;
}

// The output directory `out` vanishes after frame 0 and is back before frame 3. Returns 1 if wrong.
int check_vanished_output(const std::string& out, const std::string& deck, osao_particles& p,
                          const osao_box& box, int rank) {
  osao_context* c = nullptr;
  if (osao_initialize(nullptr, deck.c_str(), MPI_Comm_c2f(MPI_COMM_WORLD), &c) != OSAO_OK) {
    std::fprintf(stderr, "rank %d: %s\n", rank, osao_last_error(nullptr));
    return 1;
  }
  int failed = 0;
  for (int step = 0; step < 4; ++step) {
    if (rank == 0 && step == 1) std::filesystem::remove_all(out);
    if (rank == 0 && step == 3) std::filesystem::create_directories(out);
    osao_status s = osao_execute(c, step, 0.0, &p, &box);
    const std::string m = osao_last_error(c);
    const char* expected = step == 1   ? "No such file or directory"
                           : step == 2 ? "frame skipped, not rendered"
                                       : nullptr;
    if (s != OSAO_OK || (expected && m.find(expected) == std::string::npos)) {
      std::fprintf(stderr, "rank %d, step %d: status %d, message: %s\n", rank, step, int(s),
                   m.c_str());
      failed = 1;
    }
  }
  osao_finalize(c);
  if (rank == 0 && !std::filesystem::exists(out + "/f.000000003.png")) {
    std::fprintf(stderr, "frame 3 was not written after the directory came back\n");
    failed = 1;
  }
  return failed;
}

namespace {

std::string text_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Steps 0..2 of `deck`, the particles moved a little along z each step, with osao_flush after
// step 1; with a queue, rank 0 checks that a step's files are not there when its execute
// returns and are after the flush. Returns 1 if wrong.
int run_three_steps(osao_context* c, const std::string& out, const osao_particles& p,
                    const osao_box& box, int rank, bool queued, bool handed_at_once = false) {
  int failed = 0;
  const double* xyz = static_cast<const double*>(p.x);
  std::vector<double> moved(xyz, xyz + 3 * p.count);
  for (int step = 0; step < 3; ++step) {
    for (size_t i = 0; i < p.count; ++i) moved[3 * i + 2] = xyz[3 * i + 2] + 0.1 * step;
    osao_particles q = p;
    q.x = moved.data(), q.y = moved.data() + 1, q.z = moved.data() + 2;
    if (osao_execute(c, step, 0.0, &q, &box) != OSAO_OK) failed = 1;
    const std::string file = out + "/f.b.00000000" + std::to_string(step) + ".png";
    if (rank == 0 && queued && std::filesystem::exists(file)) {
      std::fprintf(stderr, "%s is there when its step returns: not deferred\n", file.c_str());
      failed = 1;
    }
    // Handed to the writer within the step: written with no further call.
    for (int k = 0; rank == 0 && handed_at_once && k < 200 && !std::filesystem::exists(file); ++k)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (rank == 0 && handed_at_once && !std::filesystem::exists(file)) {
      std::fprintf(stderr, "%s: not handed over within its step\n", file.c_str());
      failed = 1;
    }
    if (step == 1 && osao_flush(c) != OSAO_OK) failed = 1;
    if (rank == 0 && step == 1 && !std::filesystem::exists(file)) {
      std::fprintf(stderr, "osao_flush did not deliver %s\n", file.c_str());
      failed = 1;
    }
  }
  if (osao_finalize(c) != OSAO_OK) failed = 1;
  return failed;
}

}  // namespace

// `queue 2` against `queue 0`, then a read-back failure on the last rank. Returns 1 if wrong.
// `ao fragment`: the GPU's passes on any renderer, so that the frames are left on the GPU (a
// software rasterizer's CPU shades only vertex_cones and no AO); vertex_cones without the box
// (its outline is drawn by the GPU): handed to
// the writer within their own step (rank 0 sees the file without another call), composited as
// collectively.
int check_deferred(const std::string& out, const std::string& deck, const osao_particles& p,
                   const osao_box& box, int rank) {
  int failed = 0;
  if (rank == 0) std::filesystem::remove_all(out);  // no frames of an earlier run
  MPI_Barrier(MPI_COMM_WORLD);
  const bool software = osao::EglContext().is_software();  // the CPU shades vertex_cones there
  for (const std::string ao : {"fragment", "vertex_cones"}) {
    for (int queue : {0, 2}) {
      const std::string dir = out + "/" + ao + "/queue" + std::to_string(queue);
      const std::string with = deck + "output " + dir + "/f.*.png\nviews a 70 20 b 0 0\nqueue " +
                               std::to_string(queue) + "\nao " + ao +
                               (ao == "fragment" ? "\n" : "\nbox no\n");
      osao_context* c = nullptr;
      if (osao_initialize(nullptr, with.c_str(), MPI_Comm_c2f(MPI_COMM_WORLD), &c) != OSAO_OK) {
        std::fprintf(stderr, "rank %d: %s\n", rank, osao_last_error(nullptr));
        return 1;
      }
      failed |= run_three_steps(c, dir, p, box, rank, queue > 0 && ao == "fragment",
                                queue > 0 && ao == "vertex_cones" && software);
    }
    if (rank != 0) continue;
    const std::string manifest = text_of(out + "/" + ao + "/queue0/f.jsonl");
    size_t lines = 0;
    for (size_t at = 0; (at = manifest.find("\"file\":\"", at)) != std::string::npos; ++at) {
      at += 8;
      const std::string file = manifest.substr(at, manifest.find('"', at) - at);
      const std::string a = text_of(out + "/" + ao + "/queue0/" + file),
                        b = text_of(out + "/" + ao + "/queue2/" + file);
      if (a.empty() || a != b) {
        std::fprintf(stderr, "%s, ao %s: queue 2 differs from queue 0 (%zu and %zu bytes)\n",
                     file.c_str(), ao.c_str(), a.size(), b.size());
        failed = 1;
      }
      ++lines;
    }
    // The same files in the same order (the lines differ in their timings).
    auto files = [](const std::string& m) {
      std::string f;
      for (size_t at = 0; (at = m.find("\"file\":\"", at)) != std::string::npos; ++at)
        f += m.substr(at + 8, m.find('"', at + 8) - at - 8) + " ";
      return f;
    };
    const std::string queued = text_of(out + "/" + ao + "/queue2/f.jsonl");
    if (lines != 6 || files(manifest) != files(queued)) {
      std::fprintf(stderr, "manifests, ao %s: %s| %s\n", ao.c_str(), files(manifest).c_str(),
                   files(queued).c_str());
      failed = 1;
    }
  }
  // Every read-back fails on the last rank: each frame's failure comes at the next call, with
  // its step, on every rank, and the run goes on.
  const std::string with =
      deck + "output " + out + "/failing/f.*.png\non_error warn\nqueue 2\nao fragment\n";
  osao_context* c = nullptr;
  if (osao::initialize_with(std::make_unique<FailingRanks>("read back"), nullptr, with.c_str(),
                            &c) != OSAO_OK)
    return 1;
  for (int step = 0; step < 2; ++step) {
    const osao_status s = osao_execute(c, step, 0.0, &p, &box);
    const std::string m = osao_last_error(c);
    if (s != OSAO_OK || (step == 1 && (m.find("step 0: ") == std::string::npos ||
                                       m.find(kInjected) == std::string::npos))) {
      std::fprintf(stderr, "rank %d, step %d: status %d, message: %s\n", rank, step, int(s),
                   m.c_str());
      failed = 1;
    }
  }
  if (osao_flush(c) != OSAO_OK ||
      std::string(osao_last_error(c)).find("step 1: ") == std::string::npos) {
    std::fprintf(stderr, "rank %d, flush: %s\n", rank, osao_last_error(c));
    failed = 1;
  }
  osao_finalize(c);
  return failed;
}

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (argc < 3) {
    if (rank == 0) std::fprintf(stderr, "usage: mpi_render OUT slabs|empty|one\n");
    MPI_Abort(MPI_COMM_WORLD, 2);
  }
  std::string out = argv[1], mode = argv[2];
  const std::string renderers = argc > 3 ? std::string("renderers ") + argv[3] + "\n" : "";
  if (mode == "noegl" && rank != 0) hide_egl();
  // gcontact, tgcontact: the GL passes without the CPU's (as a GPU draws), the contact term's
  // grid built and searched on the GPU.
  // finalized: the GL passes too, so that the frame stays on the GPU (queue 2) until MPI_Finalize.
  if (mode == "gcontact" || mode == "tgcontact" || mode == "finalized")
    setenv("OSAO_CPU_PASSES", "no", 1);
  Scene all = make_scene();
  Scene mine;
  mine.box = all.box;
  for (size_t i = 0; i < all.type.size(); ++i)
    if ((mode == "mixed" || mode == "tmixed" || mode == "cmixed" || mode == "tcmixed"
             ? int(i % size)
             : owner(all.xyz[3 * i], size, mode)) == rank) {
      for (int a = 0; a < 3; ++a) mine.xyz.push_back(all.xyz[3 * i + a]);
      mine.type.push_back(all.type[i]);
    }
  if (mode == "bad") {
    for (double v : {std::nan(""), 1.0, 1.0, 1.0, 1.0, 1000.0}) mine.xyz.push_back(v);
    mine.type.insert(mine.type.end(), {1, 1});
  }
  osao_particles p{};
  p.count = mine.type.size();
  p.real = OSAO_FLOAT64;
  p.x = mine.xyz.data(), p.y = mine.xyz.data() + 1, p.z = mine.xyz.data() + 2;
  p.position_stride = 24;
  p.type = mine.type.data(), p.type_stride = 4;

  // contact, cmixed, gcontact: the default AO (vertex_cones with its contact term, whose
  // neighbours cross the ranks' boundaries), drawn by the CPU (no box outline) but gcontact.
  // tcontact, tcmixed, tgcontact: the same with see-through types, which take the term and
  // occlude in it by their opacity (other ranks' too).
  const bool see_through_contact = mode == "tcontact" || mode == "tcmixed" || mode == "tgcontact";
  const bool contact =
      mode == "contact" || mode == "cmixed" || mode == "gcontact" || see_through_contact;
  const std::string deck =
      std::string("every 1 size 320 240 view 70 20 zoom 1.6 log none\n") +
      (contact ? "box no ao vertex_cones contact 2\n" : "box yes ao fragment\n") + renderers +
      "output " + out + "/f.*.png\n" + (mode == "fsaa" ? "fsaa yes\n" : "") +
      (mode == "transparent" || mode == "tmixed" || mode == "fail-transparency" ||
               see_through_contact
           ? "opacity 1 0.4 opacity 4 0.25\n"
           : "") +
      (mode == "sizes" ? kSizes : "") +
      (mode == "overlays"
           ? "zoom box label \"slabs {step}\" at top label osao at bottom_right scalebar 2 sigma\n"
           : "");
  osao_context* c = nullptr;
  int failed = 0;
  if (mode == "deferred") {
    failed = check_deferred(out, deck.substr(0, deck.find("output")), p, all.box, rank);
    MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (rank == 0 && !failed)
      std::printf("%d ranks (deferred): queue 2 equals queue 0; failures came with their step\n",
                  size);
    MPI_Finalize();
    return failed;
  }
  if (mode.rfind("fail-", 0) == 0 || mode == "vanish") {
    // `queue 0`: the write of frame 1 fails inside its own step.
    failed = mode == "vanish" ? check_vanished_output(out, deck + "queue 0\n", p, all.box, rank)
             : mode == "fail-intermittent" ? check_intermittent_failure(out, deck, p, all.box, rank)
             : mode == "fail-second_view"
                 ? check_failure_between_views(out, deck, p, all.box, rank)
                 : check_injected_failure(stage_of(mode), deck, p, all.box, rank);
    MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (rank == 0 && !failed)
      std::printf("%d ranks (%s): every rank saw the failure and went on\n", size, mode.c_str());
    MPI_Finalize();
    return failed;
  }
  if (mode == "finalized") {
    // MPI_Finalize before osao_finalize (a C++ Context destroyed after it, LAMMPS's error->all):
    // the frame left on the GPU is composited and written at MPI_Finalize, while MPI still
    // works, and osao_finalize after it makes no MPI call (MPI would abort the process). A
    // context made and finalized before takes its watch back with it.
    osao_context* before = nullptr;
    if (osao_initialize(nullptr, deck.c_str(), MPI_Comm_c2f(MPI_COMM_WORLD), &before) != OSAO_OK ||
        osao_finalize(before) != OSAO_OK)
      failed = 1;
    // A stream that holds no frame at MPI_Finalize is taken back there (LAMMPS's `quit` or an
    // ERROR exit without osao_finalize: its empty manifest, list, page and lock stayed).
    osao_context* empty = nullptr;
    const std::string other = deck.substr(0, deck.find("output")) + "output " + out + "/g.*.png\n";
    if (osao_initialize(nullptr, other.c_str(), MPI_Comm_c2f(MPI_COMM_WORLD), &empty) != OSAO_OK)
      failed = 1;
    if (osao_initialize(nullptr, (deck + "queue 2\n").c_str(), MPI_Comm_c2f(MPI_COMM_WORLD), &c) !=
            OSAO_OK ||
        osao_execute(c, 0, 0.0, &p, &all.box) != OSAO_OK) {
      std::fprintf(stderr, "rank %d: %s\n", rank, osao_last_error(c));
      failed = 1;
    }
    MPI_Finalize();
    for (const char* left : {"/.f.jsonl.lock", "/g.jsonl", "/.g.jsonl.lock"})
      if (rank == 0 && std::filesystem::exists(out + left)) {
        std::fprintf(stderr, "%s is left after MPI_Finalize\n", left + 1);
        failed = 1;
      }
    osao_finalize(empty);
    if (osao_finalize(c) != OSAO_OK) {
      std::fprintf(stderr, "rank %d: osao_finalize after MPI_Finalize failed\n", rank);
      failed = 1;
    }
    if (rank == 0 && !std::ifstream(out + "/f.000000000.png")) {
      std::fprintf(stderr, "the frame left on the GPU at MPI_Finalize was not written\n");
      failed = 1;
    }
    if (rank == 0 && !failed)
      std::printf("%d ranks (finalized): the frame written at MPI_Finalize\n", size);
    return failed;
  }
  if (mode == "refused") {
    // The last rank's binding refuses its caller's arguments (osao_execute_refused, as the
    // Fortran module does for an array of the wrong shape) while the others call osao_execute:
    // every rank drops the frame with the last rank's message and goes on (on_error warn),
    // none waits; under abort every rank returns OSAO_ERROR_ARGUMENT.
    for (const char* policy : {"warn", "abort"}) {
      const std::string with_policy = deck + "on_error " + policy + "\n";
      if (osao_initialize(nullptr, with_policy.c_str(), MPI_Comm_c2f(MPI_COMM_WORLD), &c) !=
          OSAO_OK) {
        std::fprintf(stderr, "rank %d: %s\n", rank, osao_last_error(nullptr));
        failed = 1;
        break;
      }
      const osao_status expected = std::string(policy) == "warn" ? OSAO_OK : OSAO_ERROR_ARGUMENT;
      const osao_status s = rank == size - 1
                                ? osao_execute_refused(c, 0, "osao_execute: opacity has 1 value")
                                : osao_execute(c, 0, 0.0, &p, &all.box);
      if (s != expected ||
          std::string(osao_last_error(c)).find("opacity has 1 value") == std::string::npos) {
        std::fprintf(stderr, "rank %d (%s): status %d, message: %s\n", rank, policy, int(s),
                     osao_last_error(c));
        failed = 1;
      }
      osao_frame_report r{};
      if (osao_last_report(c, &r) != OSAO_OK || !r.dropped) {
        std::fprintf(stderr, "rank %d (%s): the refused frame is not dropped\n", rank, policy);
        failed = 1;
      }
      osao_finalize(c);
    }
    MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (rank == 0 && !failed)
      std::printf("%d ranks (refused): the last rank's refusal dropped the frame everywhere\n",
                  size);
    MPI_Finalize();
    return failed;
  }
  if (mode == "nulldeck") {
    // Rank 1 passes no deck: every rank must get OSAO_ERROR_ARGUMENT (none waits in the
    // broadcast of the deck).
    osao_status s = osao_initialize(nullptr, rank == 1 ? nullptr : deck.c_str(),
                                    MPI_Comm_c2f(MPI_COMM_WORLD), &c);
    if (s != OSAO_ERROR_ARGUMENT || c) {
      std::fprintf(stderr, "rank %d: expected OSAO_ERROR_ARGUMENT, got %d: %s\n", rank, int(s),
                   osao_last_error(nullptr));
      failed = 1;
    }
    MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (rank == 0 && !failed) std::printf("%d ranks (nulldeck): refused on every rank\n", size);
    MPI_Finalize();
    return failed;
  }
  if (mode == "subbox") {
    osao_box own = all.box;
    own.lo[0] = 24.0 * rank / size, own.hi[0] = 24.0 * (rank + 1) / size;
    std::string abort_deck = deck + "on_error abort\n";
    if (osao_initialize(nullptr, abort_deck.c_str(), MPI_Comm_c2f(MPI_COMM_WORLD), &c) != OSAO_OK)
      failed = 1;
    osao_status s = osao_execute(c, 0, 0.0, &p, &own);
    if (size > 1 &&
        (s != OSAO_ERROR_ARGUMENT ||
         std::string(osao_last_error(c)).find("different boxes") == std::string::npos)) {
      std::fprintf(stderr, "rank %d: expected the different-boxes error, got %d: %s\n", rank,
                   int(s), osao_last_error(c));
      failed = 1;
    }
    // The same bounds, but one rank's cell tilted: as different.
    osao_box tilted = all.box;
    if (rank == size - 1) tilted.tilt[0] = 0.5;
    s = osao_execute(c, 0, 0.0, &p, &tilted);
    if (size > 1 &&
        (s != OSAO_ERROR_ARGUMENT ||
         std::string(osao_last_error(c)).find("different boxes") == std::string::npos)) {
      std::fprintf(stderr, "rank %d: expected the different-boxes error for a tilt, got %d: %s\n",
                   rank, int(s), osao_last_error(c));
      failed = 1;
    }
    osao_finalize(c);
    MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (rank == 0 && !failed) std::printf("%d ranks (subbox): refused on every rank\n", size);
    MPI_Finalize();
    return failed;
  }
  if (osao_initialize(nullptr, deck.c_str(), MPI_Comm_c2f(MPI_COMM_WORLD), &c) != OSAO_OK) {
    std::fprintf(stderr, "rank %d: %s\n", rank, osao_last_error(nullptr));
    failed = 1;
  } else if (osao_execute(c, 0, 0.0, &p, &all.box) != OSAO_OK) {
    failed = 1;
  }
  osao_finalize(c);
  if (mode == "bad" && rank == 0) {
    std::ifstream manifest(out + "/f.jsonl");
    std::string line, last;
    while (std::getline(manifest, line)) last = line;
    const std::string n = std::to_string(size);
    const std::string expected =
        "\"skipped\":{\"nonfinite\":" + n + ",\"radius\":0,\"outside\":" + n + "}";
    if (last.find(expected) == std::string::npos) {
      std::fprintf(stderr, "manifest line without %s: %s\n", expected.c_str(), last.c_str());
      failed = 1;
    }
  }

  if (mode == "noegl") {  // the ranks without EGL cannot make the pipelines below
    MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    MPI_Finalize();
    return failed;
  }
  // The reduced volume against the volume of all particles on one rank.
  osao::Settings settings;
  std::vector<std::string> words{"ao", "fragment"};
  if (mode == "sizes")
    words.insert(words.end(), {"radius", "1", "0.3", "radius", "2", "0.7", "radius", "3", "0.45"});
  osao::apply_settings(words, settings);
  osao::FramePipeline pipeline(settings);
  osao::MpiCollectives collectives(MPI_COMM_WORLD);
  osao::Box box;
  for (int a = 0; a < 3; ++a)
    box.lo[a] = all.box.lo[a], box.hi[a] = all.box.hi[a], box.periodic[a] = all.box.periodic[a];
  osao::ParticleView view;
  view.count = mine.type.size();
  view.x = mine.xyz.data(), view.y = mine.xyz.data() + 1, view.z = mine.xyz.data() + 2;
  view.position_stride = 24;
  view.type = mine.type.data();
  pipeline.render(view, &box, &collectives);
  const osao::PackCounts& n = pipeline.counts();
  if (mode == "bad" && (n.nonfinite != size_t(size) || n.outside != size_t(size))) {
    std::fprintf(stderr, "rank %d: counts %zu non-finite, %zu outside; expected %d each\n", rank,
                 n.nonfinite, n.outside, size);
    failed = 1;
  }
  if (rank == 0) {
    osao::FramePipeline alone(settings);
    osao::ParticleView every = view;
    every.count = all.type.size();
    every.x = all.xyz.data(), every.y = all.xyz.data() + 1, every.z = all.xyz.data() + 2;
    every.type = all.type.data();
    alone.render(every, &box);
    const auto& a = alone.volume().density;
    const auto& b = pipeline.volume().density;
    double worst = 0, total = 0;
    if (a.size() != b.size()) {
      std::fprintf(stderr, "volume sizes differ: %zu and %zu\n", a.size(), b.size());
      failed = 1;
    } else {
      for (size_t v = 0; v < a.size(); ++v) {
        worst = std::max(worst, double(std::abs(a[v] - b[v])));
        total += a[v];
      }
      // Float sums of the same terms in another order: a few ulps of the largest voxel.
      double largest = *std::max_element(a.begin(), a.end());
      std::printf("%d ranks (%s): volume %zu voxels, max |difference| %.3g (largest voxel %.3g)\n",
                  size, mode.c_str(), a.size(), worst, largest);
      if (worst > 1e-5 * largest) failed = 1;
    }
  }
  MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  MPI_Finalize();
  return failed;
}
