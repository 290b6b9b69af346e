// Ambient-occlusion quality: osao's per-pixel ambient factor (fragment and vertex modes) against
// a brute-force Monte Carlo reference for the same spheres, camera and pixels.
// Usage: ao_quality [--size W H] [--samples N] [--max-distance D] [--strength S] [--offset O]
//                   [--zoom Z] [--splat-voxel] [--out DIR] [scene...]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "ao_reference.h"
#include "ao_scenes.h"
#include "frame/pipeline.h"
#include "stream/image_stream.h"

namespace {

using Clock = std::chrono::steady_clock;

struct NamedScene {
  const char* name;
  osao::scenes::Scene (*make)();
  double zoom;  // the 2M slab is 8x longer than wide: look at its middle
};

osao::FrameImage grey(const std::vector<float>& ambient, int w, int h) {
  osao::FrameImage im;
  im.width = w, im.height = h;
  im.rgba.resize(size_t(w) * h * 4);
  for (size_t i = 0; i < ambient.size(); ++i) {
    float a = ambient[i];
    uint8_t v = std::isfinite(a) ? uint8_t(std::lround(255 * std::clamp(a, 0.0f, 1.0f))) : 0;
    im.rgba[4 * i] = im.rgba[4 * i + 1] = im.rgba[4 * i + 2] = v;
    im.rgba[4 * i + 3] = 255;
  }
  return im;
}

// Pictures side by side, left to right.
osao::FrameImage beside(const std::vector<osao::FrameImage>& parts) {
  osao::FrameImage out;
  out.height = parts[0].height;
  for (const auto& p : parts) out.width += p.width;
  out.rgba.resize(size_t(out.width) * out.height * 4);
  int x0 = 0;
  for (const auto& p : parts) {
    for (int y = 0; y < p.height; ++y)
      std::copy_n(&p.rgba[size_t(y) * p.width * 4], p.width * 4,
                  &out.rgba[(size_t(y) * out.width + x0) * 4]);
    x0 += p.width;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  int width = 640, height = 360, samples = 128;
  double max_distance = 4;
  float strength = 1, offset = 0.5f;
  double zoom = 0;  // 0: each scene's own
  osao::Splat splat = osao::Splat::trilinear;
  std::string out = "/tmp/osao-ao-quality";
  std::vector<std::string> only;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--size" && i + 2 < argc)
      width = std::atoi(argv[++i]), height = std::atoi(argv[++i]);
    else if (a == "--samples" && i + 1 < argc)
      samples = std::atoi(argv[++i]);
    else if (a == "--max-distance" && i + 1 < argc)
      max_distance = std::atof(argv[++i]);
    else if (a == "--out" && i + 1 < argc)
      out = argv[++i];
    else if (a == "--strength" && i + 1 < argc)
      strength = float(std::atof(argv[++i]));
    else if (a == "--offset" && i + 1 < argc)
      offset = float(std::atof(argv[++i]));
    else if (a == "--zoom" && i + 1 < argc)
      zoom = std::atof(argv[++i]);
    else if (a == "--splat-voxel")
      splat = osao::Splat::voxel;
    else
      only.push_back(a);
  }
  std::filesystem::create_directories(out);
  const NamedScene scenes[] = {
      {"protein", osao::scenes::protein_globule, 1.3},
      {"nial", osao::scenes::nial_slab_with_void, 1.3},
      {"capsid", osao::scenes::capsid_shell, 1.3},
      {"droplets", osao::scenes::droplet_slab, 6.0},
  };
  std::printf("reference: %d cosine-weighted rays per pixel, occluders within %.2f; %dx%d\n",
              samples, max_distance, width, height);
  std::printf("%-9s %9s %12s %8s %8s %8s %8s %9s %9s %8s\n", "scene", "particles", "volume",
              "r frag", "mae frag", "r vert", "mae vert", "frag ms", "vert ms", "ref s");
  for (const auto& sc : scenes) {
    if (!only.empty() && std::find(only.begin(), only.end(), sc.name) == only.end()) continue;
    osao::scenes::Scene scene = sc.make();
    osao::ParticleView view = scene.view();

    osao::Settings settings;
    settings.width = width, settings.height = height;
    settings.view.zoom = zoom > 0 ? zoom : sc.zoom;
    settings.style.shade = osao::ShadeMode::ao;
    settings.ambient_channel = true;
    settings.style.ao_strength = strength;
    settings.style.ao_offset = offset;
    settings.splat = splat;
    std::vector<osao::FrameImage> pictures;
    std::vector<float> ambient[2];
    double ms[2] = {0, 0};
    std::string volume;
    for (int m = 0; m < 2; ++m) {
      settings.style.ao = m == 0 ? osao::AoMode::fragment : osao::AoMode::vertex;
      osao::FramePipeline pipeline(settings);
      pipeline.render(view, &scene.box);  // warm-up: shader compilation
      auto t = Clock::now();
      const osao::FrameImage& im = pipeline.render(view, &scene.box);
      ms[m] = std::chrono::duration<double, std::milli>(Clock::now() - t).count();
      ambient[m] = im.ambient;
      pictures.push_back(grey(im.ambient, width, height));
      auto d = pipeline.volume().grid.dims();
      volume = std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
    }
    std::vector<osao::Sphere> spheres;
    osao::pack_spheres(view, settings.appearance, spheres);
    osao::Camera camera = osao::make_camera(settings.view, scene.box, width, height);
    // Periodic axes: the neighbours across the face occlude, as they do in the volume.
    std::vector<osao::Sphere> occluders =
        osao::with_periodic_images(spheres, scene.box, max_distance + 1);
    osao::ReferenceAO ref =
        osao::reference_ambient(spheres, camera, samples, max_distance, 1, &occluders);
    pictures.insert(pictures.begin(), grey(ref.ambient, width, height));
    osao::write_image(out + "/" + sc.name + "_reference_fragment_vertex.png", beside(pictures));
    std::printf("%-9s %9zu %12s %8.3f %8.3f %8.3f %8.3f %9.1f %9.1f %8.2f\n", sc.name,
                scene.count(), volume.c_str(), osao::pearson(ambient[0], ref.ambient),
                osao::mean_abs_error(ambient[0], ref.ambient),
                osao::pearson(ambient[1], ref.ambient),
                osao::mean_abs_error(ambient[1], ref.ambient), ms[0], ms[1], ref.seconds);
    std::fflush(stdout);
  }
  std::printf("pictures (reference | fragment | vertex) in %s\n", out.c_str());
  return 0;
}
