// Milliseconds per stage of a frame (pack, upload, draw, read back, write) for random and lattice
// particles at 1280x720. Usage: render_bench [N...] [--frames K] [--out DIR]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "camera.h"
#include "image_io.h"
#include "particles.h"
#include "scenes.h"
#include "sphere_renderer.h"

using Clock = std::chrono::steady_clock;
static double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}
static double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

int main(int argc, char** argv) {
  std::vector<size_t> sizes;
  int frames = 5;
  std::string out = "/tmp/osao-bench";
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else if (a == "--out" && i + 1 < argc)
      out = argv[++i];
    else
      sizes.push_back(std::strtoull(argv[i], nullptr, 10));
  }
  if (sizes.empty()) sizes = {10000, 100000, 1000000, 2000000};
  std::filesystem::create_directories(out);

  osao::SphereRenderer renderer;
  std::printf("renderer: %s (%s)\n", renderer.context().renderer().c_str(),
              renderer.context().platform().c_str());
  std::printf("%-8s %9s %8s %7s %7s %7s %7s %7s %7s %8s\n", "scene", "particles", "drawn", "pack",
              "cull", "upload", "draw", "read", "write", "total ms");
  osao::Appearance appearance;
  osao::RenderStyle style;
  for (size_t n : sizes) {
    for (const char* kind : {"random", "fcc"}) {
      osao::scenes::Scene scene =
          std::string(kind) == "fcc" ? osao::scenes::fcc_block(n) : osao::scenes::random_gas(n);
      osao::ParticleView view;
      view.count = scene.count();
      view.x = scene.position.data();
      view.y = scene.position.data() + 1;
      view.z = scene.position.data() + 2;
      view.position_stride = 24;
      view.type = scene.type.data();
      std::vector<osao::Sphere> spheres;
      // The box fills the view: zoom 1.8 frames a cube's projection to the image height.
      osao::ViewSettings vs;
      vs.zoom = 1.8;
      osao::Camera camera = osao::make_camera(vs, scene.box, 1280, 720);
      std::vector<double> pack, cull, upload, draw, read, write, total;
      for (int f = 0; f < frames + 1; ++f) {
        auto t0 = Clock::now();
        osao::Bounds bounds = osao::pack_spheres(view, appearance, spheres);
        double p = ms_since(t0);
        osao::FrameImage image =
            renderer.render(spheres.data(), spheres.size(), bounds, camera, style);
        auto t1 = Clock::now();
        std::string name = out + "/" + kind + "_" + std::to_string(n) + ".png";
        osao::write_image(name, image);
        double w = ms_since(t1);
        if (f == 0) continue;  // warm-up: shader compilation, buffer allocation
        const auto& t = renderer.times();
        pack.push_back(p), cull.push_back(t.cull), upload.push_back(t.upload);
        draw.push_back(t.draw);
        read.push_back(t.read_back), write.push_back(w), total.push_back(ms_since(t0));
      }
      std::printf("%-8s %9zu %8zu %7.1f %7.1f %7.1f %7.1f %7.1f %7.1f %8.1f\n", kind, scene.count(),
                  renderer.times().drawn, median(pack), median(cull), median(upload), median(draw),
                  median(read), median(write), median(total));
      std::fflush(stdout);
    }
  }
  return 0;
}
