// What the second and later views of a step cost next to the first (`views`): the first pays
// the pack pass and the density volume, every view pays its camera's cull, upload, draw, read
// back and image write. Orbit of K views about z from view 60 30, 1280x720, fragment AO,
// medians over frames measured side by side.
// Usage: views_bench [N...] [--views K] [--frames F] [--out DIR]
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "frame/pipeline.h"
#include "scenes.h"
#include "stream/image_stream.h"
#include "timing.h"

using osao::bench::Clock;
using osao::bench::median;
using osao::bench::ms_since;

int main(int argc, char** argv) {
  std::vector<size_t> sizes;
  int frames = 5, views = 8;
  std::string out = "/tmp/osao-bench";
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else if (a == "--views" && i + 1 < argc)
      views = std::atoi(argv[++i]);
    else if (a == "--out" && i + 1 < argc)
      out = argv[++i];
    else
      sizes.push_back(std::strtoull(argv[i], nullptr, 10));
  }
  if (sizes.empty()) sizes = {100000, 500000, 2000000};
  std::filesystem::create_directories(out);

  osao::Settings settings;
  settings.width = 1280, settings.height = 720;
  settings.view.zoom = 1.7;
  osao::apply_settings(std::vector<std::string>{"views", "orbit", std::to_string(views)}, settings);
  const std::vector<osao::NamedView> cameras = osao::frame_views(settings);
  osao::FramePipeline pipeline(settings);
  const auto& context = pipeline.renderer().context();
  std::printf("renderer: %s (%s), 1280x720, fragment AO, orbit of %d views, median of %d steps\n",
              context.renderer().c_str(), context.platform().c_str(), views, frames);
  std::printf("%-7s %9s %8s %8s %8s %8s %8s %10s %10s\n", "scene", "particles", "prepare",
              "draw 1st", "draw nth", "write", "step ms", "nth/1st", "nth/1st nw");
  for (size_t n : sizes) {
    for (const char* kind : {"random", "fcc"}) {
      osao::scenes::Scene scene =
          std::string(kind) == "fcc" ? osao::scenes::fcc_block(n) : osao::scenes::random_gas(n);
      osao::ParticleView particles = scene.view();
      std::vector<double> prepare, first, later, write, step;
      for (int f = 0; f < frames + 1; ++f) {  // the first step warms up (shader JIT, buffers)
        auto t0 = Clock::now();
        pipeline.prepare(particles, &scene.box);
        double p = ms_since(t0), w = 0, l = 0, d1 = 0;
        for (size_t v = 0; v < cameras.size(); ++v) {
          auto t1 = Clock::now();
          const osao::FrameImage& image = pipeline.draw(cameras[v].view);
          double d = ms_since(t1);
          auto t2 = Clock::now();
          osao::write_image(out + "/views_" + kind + "_" + cameras[v].name + ".png", image);
          w += ms_since(t2);
          if (v == 0)
            d1 = d;
          else
            l += d;
        }
        if (f == 0) continue;
        prepare.push_back(p), first.push_back(d1), later.push_back(l / (cameras.size() - 1));
        write.push_back(w / cameras.size()), step.push_back(ms_since(t0));
      }
      double pr = median(prepare), d1 = median(first), dn = median(later), wr = median(write);
      // nth/1st: a later view (draw + write) against the first (prepare + draw + write), which
      // is what one more run with that camera would pay; "nw": the same without the write.
      std::printf("%-7s %9zu %8.1f %8.1f %8.1f %8.1f %8.1f %10.2f %10.2f\n", kind, scene.count(),
                  pr, d1, dn, wr, median(step), (dn + wr) / (pr + d1 + wr), dn / (pr + d1));
      std::fflush(stdout);
    }
  }
  return 0;
}
