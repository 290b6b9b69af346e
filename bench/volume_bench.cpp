// The volume pass: pack the sphere buffer and splat the density volume in one OpenMP pass, for
// 2,000,000 particles with double positions at stride 24 bytes, against the machine's measured
// memory read bandwidth. Usage: volume_bench [N] [--repeat K] [--only PASS] [--scene fcc|random]
//
// The rows: the pack alone; pack + voxel and pack + trilinear splats into the 1.5-diameter grid
// over the box (the paper's modes); and "default", the frame's own case, the grid and splat that
// FramePipeline picks with default Settings (the default AO, vertex_cones: trilinear, 0.75
// diameters over the box grown by a voxel, a mip pyramid, the box passed to the pack), followed
// by "mips", that grid's pyramid (a separate stage of the frame; run with --only default).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "config/settings.h"
#include "density_volume.h"
#include "frame/pipeline.h"
#include "particles.h"
#include "scenes.h"

using Clock = std::chrono::steady_clock;

static double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

static double cpu_ms() {  // of the whole process: every thread's share
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

// The median wall time of `repeat` runs after a warm-up; `cpu`, if given, gets the median and
// the least process CPU time (on a loaded machine the fairer measures of the work).
template <typename F>
static double time_ms(int repeat, F&& f, double* cpu = nullptr, double* least_cpu = nullptr) {
  std::vector<double> t, c;
  for (int i = 0; i < repeat + 1; ++i) {
    auto t0 = Clock::now();
    const double c0 = cpu_ms();
    f();
    if (i) t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    if (i) c.push_back(cpu_ms() - c0);
  }
  if (cpu) *cpu = median(c);
  if (least_cpu) *least_cpu = *std::min_element(c.begin(), c.end());
  return median(t);
}

// The grid FramePipeline::volume_grid makes for `box` with these settings (no MPI).
static osao::VolumeGrid default_grid(const osao::Settings& s, const osao::Box& box) {
  const double mean_radius = s.appearance.default_radius;
  const int levels = osao::uses_cones(s.style.ao) ? s.style.cone_levels : 1;
  return osao::make_volume_grid(
      osao::volume_domain(&box, osao::Bounds(), mean_radius, s.ao_periodic, osao::auto_voxel(s)),
      mean_radius, s.volume_cells, s.splat, levels, osao::auto_voxel(s));
}

static void report(const char* kind, const char* pass, const osao::VolumeGrid* grid, double ms,
                   double cpu, double least, size_t count, double bytes, double bandwidth) {
  std::string dims = "-";
  if (grid) {
    auto d = grid->dims();
    dims = std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
  }
  const double rate = bytes / (ms * 1e-3);
  std::printf("%-8s %-11s %-11s %8.2f %8.2f %8.2f %8.0f %10.1f %6.0f%%\n", kind, pass, dims.c_str(),
              ms, cpu, least, count / (ms * 1e3), rate / 1e9, 100 * rate / bandwidth);
}

int main(int argc, char** argv) {
  size_t n = 2000000;
  int repeat = 15;
  std::string only, only_scene;  // empty: every pass, every scene
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--repeat" && i + 1 < argc)
      repeat = std::atoi(argv[++i]);
    else if (a == "--only" && i + 1 < argc)
      only = argv[++i];
    else if (a == "--scene" && i + 1 < argc)
      only_scene = argv[++i];
    else
      n = std::strtoull(argv[i], nullptr, 10);
  }
  std::printf("threads: %d\n", omp_get_max_threads());

  // Read bandwidth: an OpenMP sum over as many bytes as the positions take.
  std::vector<double> big(3 * n, 1.0);
  double sink = 0;
  double read_ms = time_ms(repeat, [&] {
    double s = 0;
#pragma omp parallel for reduction(+ : s)
    for (size_t i = 0; i < big.size(); ++i) s += big[i];
    sink += s;
  });
  const double bytes = 24.0 * n;
  const double bandwidth = bytes / (read_ms * 1e-3);
  std::printf("memory read: %.0f MB in %.2f ms = %.1f GB/s\n", bytes / 1e6, read_ms,
              bandwidth / 1e9);

  std::printf("%-8s %-11s %-11s %8s %8s %8s %8s %10s %7s\n", "scene", "pass", "volume", "ms",
              "CPU ms", "least", "Mpart/s", "read GB/s", "of bw");
  for (const char* kind : {"fcc", "random"}) {
    if (!only_scene.empty() && only_scene != kind) continue;
    osao::scenes::Scene scene =
        std::string(kind) == "fcc" ? osao::scenes::fcc_block(n) : osao::scenes::random_gas(n);
    osao::ParticleView view = scene.view();
    osao::Appearance look;
    std::vector<osao::Sphere> spheres;
    osao::SplatScratch scratch;
    osao::DensityVolume volume;
    struct Pass {
      const char* name;
      bool splat;
      osao::Splat mode;
      bool frame;  // the default frame's grid and box
    };
    const osao::Settings defaults;
    for (const Pass& pass : {Pass{"pack", false, osao::Splat::voxel, false},
                             Pass{"pack+voxel", true, osao::Splat::voxel, false},
                             Pass{"pack+trilin", true, osao::Splat::trilinear, false},
                             Pass{"default", true, defaults.splat, true}}) {
      if (!only.empty() && only != pass.name) continue;
      volume.grid = pass.frame ? default_grid(defaults, scene.box)
                               : osao::make_volume_grid(scene.box, 0.5, {0, 0, 0}, pass.mode);
      const osao::Box* box = pass.frame ? &scene.box : nullptr;
      double cpu = 0, least = 0;
      double ms = time_ms(
          repeat,
          [&] {
            osao::pack_spheres(view, look, spheres, pass.splat ? &volume : nullptr, 1, &scratch,
                               box);
          },
          &cpu, &least);
      report(kind, pass.name, pass.splat ? &volume.grid : nullptr, ms, cpu, least, scene.count(),
             bytes, bandwidth);
      if (pass.frame) {  // how the splat went: the z layers each thread owned
        std::printf("         z layers by thread:");
        for (size_t t = 0; t < scratch.first.size(); ++t)
          std::printf(" [%zu, %zu)", scratch.first[t], scratch.end[t]);
        std::printf(", in order: %s\n", scratch.in_order ? "yes" : "no");
      }
    }
    double cpu = 0, least = 0;
    const double ms = time_ms(
        repeat, [&] { osao::build_mip_pyramid(volume); }, &cpu, &least);
    report(kind, "mips", &volume.grid, ms, cpu, least, scene.count(), bytes, bandwidth);
  }
  return sink == 0 ? 1 : 0;
}
