// Milliseconds per stage of a whole frame (pack with the volume splat and its mip pyramid, volume
// upload, cull, upload, the per-sphere cones of vertex_cones, draw, read back, write) for random
// and lattice particles at 1280x720, with ambient occlusion off and on, measured side by side.
// Usage: render_bench [N...] [--frames K] [--out DIR] [--ao
// off|fragment|vertex|fragment_cones|vertex_cones|all] [--scene random|fcc|polymer|all] [--least]
// [--zoom Z] (default 1.7: the box fills the view; smaller: smaller spheres, more background)
// [--samples N] (supersampled, averaged down within the frame's time) [--bonds D] (the polymer
// scene's bonds drawn at diameter D, `bond atom D`) [--bond-ao] (`bond_ao yes`: the bonds
// splatted into the density volume too) [--labels] (two labels, the legend of
// color_by and a scale bar drawn into each frame, their time printed beside the frame's)
// [--opacity A] (type 2 of each scene see-through at opacity A: the transparent pass and its
// blend, printed as "transp", within the frame's total)
// [--words "W"] (one more pipeline after the others: vertex_cones with the deck words W, as
// "vc+words", e.g. --words "contact 2")
// --least prints each stage's least time over the frames instead of the median: on a shared
// machine the least disturbed frame is the nearest to a quiet run's.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "config/deck.h"
#include "frame/annotations.h"
#include "frame/pipeline.h"
#include "scenes.h"
#include "stream/image_stream.h"
#include "supersample.h"
#include "timing.h"

using osao::bench::Clock;
using osao::bench::median;
using osao::bench::ms_since;

int main(int argc, char** argv) {
  std::vector<size_t> sizes;
  int frames = 5;
  std::string out = "/tmp/osao-bench", ao = "all", only = "all";
  bool least = false;
  double zoom = 1.7, bond_diameter = 0, opacity = 1;
  int samples = 1;
  bool labels = false, bond_ao = false;
  std::string words;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else if (a == "--out" && i + 1 < argc)
      out = argv[++i];
    else if (a == "--ao" && i + 1 < argc)
      ao = argv[++i];
    else if (a == "--scene" && i + 1 < argc)
      only = argv[++i];
    else if (a == "--least")
      least = true;
    else if (a == "--zoom" && i + 1 < argc)
      zoom = std::atof(argv[++i]);
    else if (a == "--samples" && i + 1 < argc)
      samples = std::atoi(argv[++i]);
    else if (a == "--bonds" && i + 1 < argc)
      bond_diameter = std::atof(argv[++i]);
    else if (a == "--opacity" && i + 1 < argc)
      opacity = std::atof(argv[++i]);
    else if (a == "--words" && i + 1 < argc)
      words = argv[++i];
    else if (a == "--bond-ao")
      bond_ao = true;
    else if (a == "--labels")
      labels = true;
    else
      sizes.push_back(std::strtoull(argv[i], nullptr, 10));
  }
  if (sizes.empty()) sizes = {10000, 100000, 1000000, 2000000};
  std::filesystem::create_directories(out);
  std::vector<osao::AoMode> modes;
  if (ao == "off" || ao == "all") modes.push_back(osao::AoMode::off);
  if (ao == "fragment" || ao == "all") modes.push_back(osao::AoMode::fragment);
  if (ao == "vertex" || ao == "all") modes.push_back(osao::AoMode::vertex);
  if (ao == "fragment_cones" || ao == "all") modes.push_back(osao::AoMode::fragment_cones);
  if (ao == "vertex_cones" || ao == "all") modes.push_back(osao::AoMode::vertex_cones);
  const char* mode_name[] = {"off", "fragment", "vertex", "fragment_cones", "vertex_cones"};
  std::vector<std::string> names;
  for (auto m : modes) names.push_back(mode_name[int(m)]);

  osao::Settings settings;
  settings.width = 1280, settings.height = 720;
  settings.view.zoom = zoom;
  settings.samples = samples;
  settings.appearance.bonds.draw = bond_diameter > 0;
  settings.appearance.bonds.diameter = bond_diameter;
  if (opacity < 1) settings.appearance.type_opacity = {-1, -1, float(opacity)};
  osao::TransparentSums sums;
  settings.bond_ao = bond_ao;
  if (labels) {
    // The legend's map: the scenes have no scalar, so their type colours stay.
    osao::apply_settings(
        std::vector<std::string>{"label", "step {step}", "label", "t = {time:%.2f} ps", "at",
                                 "bottom_right", "color_by", "scalar", "viridis", "0", "1",
                                 "legend", "yes", "scalebar", "5", "sigma"},
        settings);
  }
  osao::Annotations annotations(settings);
  std::vector<double> label_ms;
  std::vector<osao::FramePipeline*> pipelines;
  for (auto m : modes) {
    settings.style.ao = m;
    pipelines.push_back(new osao::FramePipeline(settings));
  }
  if (!words.empty()) {
    osao::Settings with = settings;
    with.style.ao = osao::AoMode::vertex_cones;
    osao::apply_settings(osao::tokenize_deck(words, "--words"), with);
    pipelines.push_back(new osao::FramePipeline(with));
    names.push_back("vc+words");
  }
  const auto& context = pipelines[0]->renderer().context();
  std::printf("renderer: %s (%s), 1280x720, %d samples, bonds %g, bond_ao %s, %s of %d frames\n",
              context.renderer().c_str(), context.platform().c_str(), samples, bond_diameter,
              bond_ao ? "yes" : "no", least ? "least" : "median", frames);
  std::printf("%-7s %9s %-8s %8s %6s %6s %6s %6s %6s %6s %6s %6s %6s %8s\n", "scene", "particles",
              "ao", "drawn", "pack", "volume", "cull", "upload", "cones", "draw", "read", "transp",
              "write", "total ms");
  for (size_t n : sizes) {
    for (const char* kind : {"random", "fcc", "polymer"}) {
      if (only != kind && (only != "all" || std::string(kind) == "polymer")) continue;
      const std::string k = kind;
      osao::scenes::Scene scene = k == "fcc"       ? osao::scenes::fcc_block(n)
                                  : k == "polymer" ? osao::scenes::polymer_melt(n)
                                                   : osao::scenes::random_gas(n);
      osao::ParticleView view = scene.view();
      for (size_t m = 0; m < pipelines.size(); ++m) {
        osao::FramePipeline& pipeline = *pipelines[m];
        std::vector<double> st[10];
        size_t drawn = 0;
        // Frames of the AO modes interleave with the others only across scenes; each mode's
        // frames run back to back after one warm-up frame (shader JIT, buffer growth).
        for (int f = 0; f < frames + 1; ++f) {
          auto t0 = Clock::now();
          osao::FrameImage& image =
              const_cast<osao::FrameImage&>(pipeline.render(view, &scene.box));
          auto tt = Clock::now();
          if (pipeline.transparent()) {
            pipeline.transparent_sums(settings.view, image.depth, sums);
            osao::blend_transparent(sums, image);
          }
          const double transparent_ms = ms_since(tt);
          osao::resolve_samples(image, osao::sample_factor(settings));
          auto tl = Clock::now();
          annotations.draw(image, f, 0.5 * f, pipeline.appearance(), pipeline.pixel_size());
          if (f > 0 && labels) label_ms.push_back(ms_since(tl));
          auto t1 = Clock::now();
          osao::write_image(out + "/" + kind + "_" + std::to_string(n) + "_" + names[m] + ".png",
                            image);
          double w = ms_since(t1), total = ms_since(t0);
          if (f == 0) continue;
          const auto& t = pipeline.times();
          double v[10] = {
              t.pack + t.mips, t.gpu.volume,   t.gpu.cull, t.gpu.upload, t.gpu.ambient, t.gpu.draw,
              t.gpu.read_back, transparent_ms, w,          total};
          for (int k = 0; k < 10; ++k) st[k].push_back(v[k]);
          drawn = t.gpu.drawn;
        }
        std::printf("%-7s %9zu %-8s %8zu", kind, scene.count(), names[m].c_str(), drawn);
        auto pick = [&](const std::vector<double>& v) {
          return least ? *std::min_element(v.begin(), v.end()) : median(v);
        };
        for (int k = 0; k < 9; ++k) std::printf(" %6.1f", pick(st[k]));
        std::printf(" %8.1f\n", pick(st[9]));
        std::fflush(stdout);
      }
    }
  }
  if (labels && !label_ms.empty())
    std::printf("labels, legend and scale bar: %.3f ms a frame (median of %zu)\n", median(label_ms),
                label_ms.size());
  for (auto* p : pipelines) delete p;
  return 0;
}
