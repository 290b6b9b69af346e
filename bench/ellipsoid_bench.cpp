// What an ellipsoid costs against a sphere: the same N random centres in a box, drawn once as
// spheres and once as ellipsoids of the same volume (semi-axes 3:1:1, random orientations), at
// 1280x720 with the default vertex_cones AO and occlusion culling. Prints the median wall
// milliseconds per stage and the process CPU milliseconds per frame (user + sys, all threads:
// wall time is noise on a loaded machine). Usage: ellipsoid_bench [N] [--frames K]
#include <sys/resource.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "camera.h"
#include "density_volume.h"
#include "sphere_renderer.h"
#include "timing.h"

namespace {

double cpu_ms() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  auto ms = [](const timeval& t) { return t.tv_sec * 1e3 + t.tv_usec * 1e-3; };
  return ms(u.ru_utime) + ms(u.ru_stime);
}

}  // namespace

int main(int argc, char** argv) {
  size_t n = 100000;
  int frames = 5;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else
      n = std::strtoull(argv[i], nullptr, 10);
  }
  // Volume fraction ~0.3 of spheres of radius 0.5 (ellipsoids 1.04 x 0.35 x 0.35).
  const double edge = std::cbrt(n * 4.0 / 3.0 * M_PI * 0.125 / 0.3);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  std::vector<osao::Sphere> spheres;
  std::vector<osao::Ellipsoid> ellipsoids;
  const float a = float(0.5 * std::cbrt(9.0)), b = a / 3;  // a b b = 0.5^3
  for (size_t i = 0; i < n; ++i) {
    osao::Sphere s{float(u(rng) * edge), float(u(rng) * edge), float(u(rng) * edge), 0.5f,
                   osao::pack_rgba(0.8f, 0.3f, 0.2f)};
    spheres.push_back(s);
    double q[4] = {g(rng), g(rng), g(rng), g(rng)};
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    osao::Ellipsoid e{s, {a, b, b}, {}};
    for (int k = 0; k < 4; ++k) e.quat[k] = float(q[k] / norm);
    ellipsoids.push_back(e);
  }
  osao::Box box{{0, 0, 0}, {edge, edge, edge}, {false, false, false}};
  osao::Bounds bounds;
  bounds.add(0, 0, 0, a), bounds.add(edge, edge, edge, a);
  osao::ViewSettings view;
  view.zoom = 1.7;
  const osao::Camera camera = osao::make_camera(view, box, 1280, 720);
  osao::RenderStyle style;
  osao::SphereRenderer renderer;
  renderer.build_volume(
      spheres.data(), spheres.size(),
      osao::make_volume_grid(box, 0.5, {0, 0, 0}, osao::Splat::trilinear, style.cone_levels, 0.75));
  std::printf("renderer: %s, %zu particles, 1280x720, vertex_cones, median of %d frames\n",
              renderer.context().renderer().c_str(), n, frames);
  std::printf("%-10s %8s %7s %7s %7s %9s\n", "kind", "drawn", "cull", "upload", "draw", "CPU ms");
  for (int kind = 0; kind < 2; ++kind) {
    std::vector<double> cull, upload, draw, cpu;
    size_t drawn = 0;
    for (int f = 0; f < frames; ++f) {
      const double c0 = cpu_ms();
      if (kind == 0)
        renderer.render(spheres.data(), n, bounds, camera, style);
      else
        renderer.render(nullptr, 0, bounds, camera, style, nullptr, ellipsoids.data(), n);
      cpu.push_back(cpu_ms() - c0);
      const osao::StageTimes& t = renderer.times();
      cull.push_back(t.cull), upload.push_back(t.upload), draw.push_back(t.draw);
      drawn = t.drawn;
    }
    using osao::bench::median;
    std::printf("%-10s %8zu %7.1f %7.1f %7.1f %9.1f\n", kind ? "ellipsoid" : "sphere", drawn,
                median(cull), median(upload), median(draw), median(cpu));
  }
}
