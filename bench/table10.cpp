// The evaluation table of the OSAO method (Grottel et al. 2012), reproduced on generated
// stand-ins of its six data sets: frames per second at 1280x720, the data maximally zoomed yet
// entirely visible, for no AO, vertex and fragment AO and "volume only" (the density volume
// built and uploaded, nothing drawn), each with the volume built on the CPU and on the GPU, at
// the paper's volume resolutions; and the peak resident memory of each data set's process.
//
// Each data set runs in a fresh process (this program started again with --run NAME), so that
// its peak memory is its own. Frames go through FramePipeline, as in osao-render and the
// adaptor (pack, volume, cull, upload, draw, read back); no file is written.
//
// Usage: table10 [--frames K] [--warmup K] [--size W H] [--only NAME,...] [--device I]
//                [--out DIR] [--tiny] [--renderer]
//   --tiny: the small data sets and the laser plumes at 20,000 atoms, one frame, 320x180
//   (CI's run). --renderer: print GL_RENDERER of EGL device I and exit. --out: write each data
//   set's last fragment-AO frame (CPU volume) there as NAME.png, to see what was measured.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "ao_scenes.h"
#include "frame/pipeline.h"
#include "huge_pages.h"
#include "scenes.h"
#include "stream/image_stream.h"

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

struct DataSet {
  const char* name;   // for --only and --run
  const char* label;  // as the paper names it
  size_t count;       // the paper's particle count (the generators come close)
  std::array<int, 3> volume;
  double theta, phi;  // a view that shows the structure; the zoom is fitted
  std::function<osao::scenes::Scene(size_t)> make;
};

const std::vector<DataSet>& data_sets() {
  using namespace osao::scenes;
  // clang-format off
  static const std::vector<DataSet> sets = {
      {"protein", "protein (1AF6-like)", 10000, {8, 8, 8}, 60, 30,
       [](size_t) { return protein_globule(); }},
      {"nial", "NiAl", 36500, {32, 32, 32}, 60, 30,
       [](size_t) { return nial_slab_with_void(); }},
      {"capsid", "virus capsid (CCMV-like)", 220000, {18, 18, 18}, 60, 30,
       [](size_t) { return capsid_shell(); }},
      {"laser_cross", "laser cross", 560000, {16, 16, 16}, 80, 70,
       [](size_t n) { return laser_plume(n, 1); }},
      {"argon", "argon slab (Exp2mill)", 2000000, {16, 128, 16}, 75, 15,
       [](size_t) { return droplet_slab(); }},
      {"laser_big", "laser big", 11800000, {128, 32, 32}, 80, 70,
       [](size_t n) { return laser_plume(n, 4); }},
  };
  // clang-format on
  return sets;
}

// The largest zoom at which every particle (radius 0.5) falls inside the picture, the view
// centred on the box as `dump image` centres it.
double fit_zoom(const osao::ViewSettings& view, const osao::scenes::Scene& scene, int width,
                int height) {
  osao::ViewSettings unit = view;
  unit.zoom = 1;
  osao::Camera c = osao::make_camera(unit, scene.box, width, height);
  const glm::dvec3 middle = c.to_view(c.center);
  double x = 0, y = 0;
  for (size_t i = 0; i < scene.count(); ++i) {
    const double* p = &scene.position[3 * i];
    glm::dvec3 v = c.to_view(glm::dvec3(p[0], p[1], p[2])) - middle;
    x = std::max(x, std::abs(v.x) + 0.5), y = std::max(y, std::abs(v.y) + 0.5);
  }
  // At zoom 1 the picture spans pixel_size * (width, height); zoom z shrinks that by z.
  return std::min(0.5 * width * c.pixel_size / x, 0.5 * height * c.pixel_size / y);
}

// Peak resident memory of this process so far, in bytes (VmHWM).
double peak_rss() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) * 1024;
  return 0;
}

struct Options {
  int frames = 5, warmup = 3, width = 1280, height = 720, device = 0;
  bool tiny = false;
  std::vector<std::string> only;
  std::string out;
};

enum class Mode { off, vertex, fragment, volume_only };
const char* mode_name(Mode m) {
  const char* names[] = {"no AO", "vertex", "fragment", "volume only"};
  return names[int(m)];
}

// One data set: every mode and generator, one table row on stdout, stage times on stderr.
int run_data_set(const DataSet& set, const Options& o) {
  // The memory of a process with a GL context and nothing drawn, to tell what the particles
  // cost from what the driver costs. Measured in a process of its own: on llvmpipe a context
  // made and destroyed here first made the next one's draws 2.4x slower (capsid, no AO: 130
  // against 53 ms a frame).
  double base = 0;
  const std::string gl_only = "'" + std::filesystem::read_symlink("/proc/self/exe").string() + "'" +
                              " --run gl-only --device " + std::to_string(o.device);
  if (FILE* p = popen(gl_only.c_str(), "r")) {
    if (std::fscanf(p, "%lf", &base) != 1) base = 0;
    pclose(p);
  }
  const size_t n = o.tiny && set.count > 100000 ? 20000 : set.count;
  auto t0 = Clock::now();
  osao::scenes::Scene scene = set.make(n);
  std::fprintf(stderr, "%s: %zu particles generated in %.1f s\n", set.name, scene.count(),
               ms_since(t0) / 1000);
  const osao::ParticleView view = scene.view();

  osao::Settings settings;
  settings.width = o.width, settings.height = o.height;
  settings.view.theta = set.theta, settings.view.phi = set.phi;
  settings.view.zoom = fit_zoom(settings.view, scene, o.width, o.height);
  settings.volume_cells = set.volume;
  std::string renderer;

  struct Column {
    Mode mode;
    osao::VolumeGenerator gen;
  };
  const Column columns[] = {{Mode::off, osao::VolumeGenerator::cpu},
                            {Mode::vertex, osao::VolumeGenerator::cpu},
                            {Mode::vertex, osao::VolumeGenerator::gpu},
                            {Mode::fragment, osao::VolumeGenerator::cpu},
                            {Mode::fragment, osao::VolumeGenerator::gpu},
                            {Mode::volume_only, osao::VolumeGenerator::cpu},
                            {Mode::volume_only, osao::VolumeGenerator::gpu}};
  std::string row = std::string("| ") + set.label + " | " + std::to_string(scene.count()) + " | " +
                    std::to_string(set.volume[0]) + "x" + std::to_string(set.volume[1]) + "x" +
                    std::to_string(set.volume[2]) + " |";
  for (const Column& col : columns) {
    osao::Settings s = settings;
    s.style.ao = col.mode == Mode::off      ? osao::AoMode::off
                 : col.mode == Mode::vertex ? osao::AoMode::vertex
                                            : osao::AoMode::fragment;
    s.volume_gen = col.gen;
    osao::FramePipeline pipeline(s, o.device);
    renderer = pipeline.renderer().context().renderer();
    std::vector<double> total, st[6];
    for (int f = 0; f < o.warmup + o.frames; ++f) {
      auto t = Clock::now();
      if (col.mode == Mode::volume_only)
        pipeline.prepare(view, &scene.box);
      else
        pipeline.render(view, &scene.box);
      double ms = ms_since(t);
      if (f < o.warmup) continue;
      const auto& pt = pipeline.times();
      double v[6] = {pt.pack + pt.mips,
                     pt.gpu.volume,
                     pt.gpu.cull,
                     pt.gpu.upload,
                     pt.gpu.ambient + pt.gpu.draw,
                     pt.gpu.read_back};
      total.push_back(ms);
      for (int k = 0; k < 6; ++k) st[k].push_back(v[k]);
    }
    if (!o.out.empty() && col.mode == Mode::fragment && col.gen == osao::VolumeGenerator::cpu) {
      std::filesystem::create_directories(o.out);
      osao::write_image(o.out + "/" + set.name + ".png", pipeline.render(view, &scene.box));
    }
    double ms = median(total);
    char cell[64];
    const double fps = 1000 / ms;
    std::snprintf(cell, sizeof cell,
                  fps >= 100  ? " %.0f |"
                  : fps >= 10 ? " %.1f |"
                              : " %.2f |",
                  fps);
    row += cell;
    std::fprintf(stderr,
                 "%s %s %s: %.1f ms = %.3g fps (pack %.1f volume %.1f cull %.1f upload %.1f "
                 "draw %.1f read %.1f)\n",
                 set.name, mode_name(col.mode),
                 col.mode == Mode::off                   ? ""
                 : col.gen == osao::VolumeGenerator::cpu ? "cpu"
                                                         : "gpu",
                 ms, 1000 / ms, median(st[0]), median(st[1]), median(st[2]), median(st[3]),
                 median(st[4]), median(st[5]));
  }
  double peak = peak_rss();
  char cell[96];
  std::snprintf(cell, sizeof cell, " %.0f | %.0f |", peak / (1 << 20),
                (peak - base) / scene.count());
  std::printf("%s%s\n", row.c_str(), cell);
  std::fprintf(stderr, "%s: renderer %s\n", set.name, renderer.c_str());
  return 0;
}

int print_renderer(int device) {
  osao::SphereRenderer r(device);
  std::printf("%s (%s)\n", r.context().renderer().c_str(), r.context().platform().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // As osao-render and osao-lammps run (render/huge_pages.h): llvmpipe's speed depends on it.
  osao::restart_with_huge_pages(argv);
  Options o;
  std::string run;
  bool renderer_only = false;
  std::vector<std::string> pass;  // options handed on to the per-data-set processes
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto value = [&](const char* what) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "table10: %s needs %s\n", a.c_str(), what);
        std::exit(2);
      }
      pass.push_back(argv[i + 1]);
      return std::string(argv[++i]);
    };
    if (a != "--run" && a != "--only") pass.push_back(a);
    if (a == "--frames")
      o.frames = std::max(1, std::atoi(value("a frame count").c_str()));
    else if (a == "--warmup")
      o.warmup = std::max(0, std::atoi(value("a frame count").c_str()));
    else if (a == "--size")
      o.width = std::atoi(value("a width").c_str()),
      o.height = std::atoi(value("a height").c_str());
    else if (a == "--out")
      o.out = value("a directory");
    else if (a == "--device")
      o.device = std::atoi(value("an EGL device index").c_str());
    else if (a == "--tiny")
      o.tiny = true, o.frames = 1, o.warmup = 1, o.width = 320, o.height = 180;
    else if (a == "--renderer")
      renderer_only = true;
    else if (a == "--run" && i + 1 < argc)
      run = argv[++i];
    else if (a == "--only" && i + 1 < argc) {
      std::string list = argv[++i];
      for (size_t p = 0, q; p <= list.size(); p = q + 1) {
        q = list.find(',', p);
        if (q == std::string::npos) q = list.size();
        o.only.push_back(list.substr(p, q - p));
      }
    } else {
      std::fprintf(
          stderr,
          "table10: unknown argument '%s'\nusage: table10 [--frames K] [--warmup K] "
          "[--size W H] [--only NAME,...] [--device I] [--out DIR] [--tiny] [--renderer]\n",
          a.c_str());
      return 2;
    }
  }
  if (o.width < 1 || o.height < 1) {
    std::fprintf(stderr, "table10: --size needs a positive width and height\n");
    return 2;
  }
  try {
    if (renderer_only) return print_renderer(o.device);
    if (run == "gl-only") {  // see run_data_set
      { osao::SphereRenderer r(o.device); }
      std::printf("%.0f\n", peak_rss());
      return 0;
    }
    for (const auto& set : data_sets())
      if (run == set.name) return run_data_set(set, o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "table10: %s\n", e.what());
    return 1;
  }
  if (!run.empty()) {
    std::fprintf(stderr, "table10: unknown data set '%s'\n", run.c_str());
    return 2;
  }
  for (const auto& name : o.only) {
    bool known = false;
    for (const auto& set : data_sets()) known = known || name == set.name;
    if (!known) {
      std::fprintf(stderr,
                   "table10: unknown data set '%s' (protein, nial, capsid, laser_cross, argon, "
                   "laser_big)\n",
                   name.c_str());
      return 2;
    }
  }

  std::printf("%dx%d, median of %d frames after %d warm-up frame(s); frames per second\n\n",
              o.width, o.height, o.frames, o.warmup);
  std::printf(
      "| data set | particles | volume | no AO | vertex cpu | vertex gpu | fragment cpu | "
      "fragment gpu | volume only cpu | volume only gpu | peak RSS MiB | bytes/particle above GL "
      "|\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  int failed = 0;
  for (const auto& set : data_sets()) {
    if (!o.only.empty() && std::find(o.only.begin(), o.only.end(), set.name) == o.only.end())
      continue;
    if (o.tiny && (std::string(set.name) == "capsid" || std::string(set.name) == "argon"))
      continue;  // fixed sizes of 220,000 and 2,000,000 particles: not tiny
    // A fresh process per data set: its peak memory is its own.
    std::vector<std::string> args = {argv[0], "--run", set.name};
    args.insert(args.end(), pass.begin(), pass.end());
    std::vector<char*> cargs;
    for (auto& s : args) cargs.push_back(s.data());
    cargs.push_back(nullptr);
    pid_t pid = fork();
    if (pid == 0) {
      execv("/proc/self/exe", cargs.data());
      std::perror("table10: execv");
      _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      std::fprintf(stderr, "table10: data set %s failed\n", set.name);
      ++failed;
    }
  }
  return failed ? 1 : 0;
}
