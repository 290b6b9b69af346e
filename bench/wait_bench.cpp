// How long the simulation waits per frame (issue 17: at most 3 ms for 2M particles on a GPU),
// with and without the deferred read-back, side by side, on an fcc block at 1280x720 with the
// default AO, a frame every step and WORK ms of the simulation's own work between frames (a busy
// loop on the calling thread, standing in for the MD step).
//   pipeline: prepare + draw with the read-back at once, against prepare + draw_later, the work,
//             then fetch: what the read-back alone changes.
//   execute:  osao_execute through the C API with `queue 0` (everything inside the step) and
//             `queue 2` (the read-back deferred to the next step, the write on a worker).
// Medians of F frames after one warm-up; CPU time per frame of the whole process besides.
// Usage: wait_bench [N] [--frames F] [--work MS] [--out DIR]
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "frame/pipeline.h"
#include "osao/osao.h"
#include "scenes.h"
#include "timing.h"

using osao::bench::Clock;
using osao::bench::median;
using osao::bench::ms_since;

namespace {

double cpu_ms() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return (u.ru_utime.tv_sec + u.ru_stime.tv_sec) * 1e3 +
         (u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-3;
}

// The simulation's step: `ms` of busy work on this thread.
void simulate(double ms) {
  const auto t = Clock::now();
  volatile double x = 1;
  while (ms_since(t) < ms) x = x * 1.0000001 + 1e-9;
}

struct Waits {
  // Parts of the wait: the draw's submission, the read-back's issue, the fetch.
  std::vector<double> wait, cpu, raster, issue, fetch;
  void print(const char* what) const {
    if (!raster.empty())
      std::printf("%-36s of which raster %.2f, read_back %.2f, fetch %.2f ms\n", what,
                  median(raster), median(issue), median(fetch));
    std::printf("%-36s wait %8.2f ms   cpu %8.1f ms/frame (the work included)\n", what,
                median(wait), median(cpu));
  }
};

// One frame a step through the pipeline: the read-back at once, or fetched after the work.
void pipeline_waits(const osao::scenes::Scene& scene, int frames, double work) {
  osao::Settings settings;
  settings.width = 1280, settings.height = 720;
  osao::FramePipeline pipeline(settings);
  const osao::ParticleView particles = scene.view();
  std::printf("renderer: %s (%s)\n", pipeline.renderer().context().renderer().c_str(),
              pipeline.renderer().context().platform().c_str());
  Waits now, later;
  for (int f = 0; f <= frames; ++f) {
    for (bool defer : {false, true}) {  // side by side
      const double c0 = cpu_ms();
      auto t = Clock::now();
      pipeline.prepare(particles, &scene.box);
      double wait;
      if (!defer) {
        pipeline.draw(settings.view);
        wait = ms_since(t);
        if (f > 0) {
          now.raster.push_back(pipeline.times().gpu.draw);
          now.issue.push_back(pipeline.times().gpu.read_back);
          now.fetch.push_back(0);
        }
        simulate(work);
      } else {
        pipeline.draw_later(settings.view);
        wait = ms_since(t);
        simulate(work);
        t = Clock::now();
        pipeline.fetch();
        const double fetched = ms_since(t);
        wait += fetched;
        if (f > 0) {
          later.fetch.push_back(fetched);
          later.raster.push_back(pipeline.times().gpu.draw);
          later.issue.push_back(pipeline.times().gpu.read_back);
        }
      }
      if (f == 0) continue;  // warm-up: shader JIT, buffers
      Waits& w = defer ? later : now;
      w.wait.push_back(wait), w.cpu.push_back(cpu_ms() - c0);
    }
  }
  now.print("pipeline, read back at once");
  later.print("pipeline, read back deferred");
}

// osao_execute with `queue` K: the wait is the call's wall time.
Waits execute_waits(const osao::scenes::Scene& scene, int frames, double work, int queue,
                    const std::string& out) {
  const std::string deck = "size 1280 720 every 1 log none queue " + std::to_string(queue) +
                           "\noutput " + out + "/q" + std::to_string(queue) + ".*.png\n";
  osao_context* c = nullptr;
  Waits w;
  if (osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c) != OSAO_OK) {
    std::fprintf(stderr, "wait_bench: %s\n", osao_last_error(nullptr));
    std::exit(1);
  }
  osao_particles p{};
  p.count = scene.count(), p.real = OSAO_FLOAT64;
  p.x = &scene.position[0], p.y = &scene.position[1], p.z = &scene.position[2];
  p.position_stride = 24;
  p.type = scene.type.data(), p.type_stride = 4;
  osao_box box{};
  for (int a = 0; a < 3; ++a)
    box.lo[a] = scene.box.lo[a], box.hi[a] = scene.box.hi[a], box.periodic[a] = 1;
  for (int step = 0; step <= frames; ++step) {
    const double c0 = cpu_ms();
    const auto t = Clock::now();
    if (osao_execute(c, step, 0.0, &p, &box) != OSAO_OK)
      std::fprintf(stderr, "wait_bench: step %d: %s\n", step, osao_last_error(c));
    const double wait = ms_since(t);
    simulate(work);
    if (step > 0) w.wait.push_back(wait), w.cpu.push_back(cpu_ms() - c0);
  }
  osao_finalize(c);
  return w;
}

}  // namespace

int main(int argc, char** argv) {
  size_t n = 2000000;
  int frames = 10;
  double work = 50;
  std::string out = (std::filesystem::temp_directory_path() / "osao-wait-bench").string();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else if (a == "--work" && i + 1 < argc)
      work = std::atof(argv[++i]);
    else if (a == "--out" && i + 1 < argc)
      out = argv[++i];
    else if (!a.empty() && a[0] != '-')
      n = std::strtoull(a.c_str(), nullptr, 10);
    else {
      std::fprintf(stderr, "usage: wait_bench [N] [--frames F] [--work MS] [--out DIR]\n");
      return 2;
    }
  }
  std::filesystem::create_directories(out);
  const osao::scenes::Scene scene = osao::scenes::fcc_block(n);
  std::printf(
      "%zu fcc atoms, 1280x720, default AO, %.0f ms of work between frames, median of %d "
      "frames\n",
      scene.count(), work, frames);
  pipeline_waits(scene, frames, work);
  // Alternated, so that both see the same load.
  Waits q0, q2;
  for (int round = 0; round < 2; ++round) {
    Waits a = execute_waits(scene, frames / 2 + 1, work, 0, out);
    Waits b = execute_waits(scene, frames / 2 + 1, work, 2, out);
    q0.wait.insert(q0.wait.end(), a.wait.begin(), a.wait.end());
    q0.cpu.insert(q0.cpu.end(), a.cpu.begin(), a.cpu.end());
    q2.wait.insert(q2.wait.end(), b.wait.begin(), b.wait.end());
    q2.cpu.insert(q2.cpu.end(), b.cpu.begin(), b.cpu.end());
  }
  q0.print("osao_execute, queue 0 (all in step)");
  q2.print("osao_execute, queue 2 (deferred)");
  return 0;
}
