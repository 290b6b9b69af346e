// osao-render: renders particle files (LAMMPS text dumps, XYZ) offline, one image per frame,
// with the same keywords as an input deck.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "huge_pages.h"
#include "image_io.h"
#include "movie.h"
#include "particle_file.h"
#include "pipeline.h"
#include "settings.h"

namespace {

const char* const kUsage =
    "usage: osao-render FILE... [keyword value...]\n"
    "  Renders every frame of LAMMPS text dumps (dump atom / dump custom) and XYZ files.\n"
    "  Keywords (as in an osao deck; see docs/deck.md):\n"
    "    output PATTERN        image files, '*' becomes the step (default: FILE.*.png)\n"
    "    size W H              image size in pixels (default 512 512)\n"
    "    view THETA PHI        camera direction in degrees, as dump image (default 60 30)\n"
    "    zoom Z | up X Y Z | center s CX CY CZ | projection ortho|persp [FOV]\n"
    "    camera X Y Z look_at X Y Z up X Y Z fov DEG|ortho WIDTH\n"
    "    color TYPE COLOR | radius TYPE R | diameter TYPE D | background COLOR\n"
    "    box yes|no [DIAM] | boxcolor COLOR | depth yes|no (Z channel in .exr)\n"
    "    ao fragment|vertex|off | strength S | offset VOXELS | volume auto|NX NY NZ\n"
    "    volume_gen cpu|gpu | shade lit|color|ao | ao_channel yes|no (AO channel in .exr)\n"
    "    views NAME THETA PHI ... | views orbit K   several cameras, one file each\n"
    "    movie FILE fps N [view NAME]   also encode the frames with ffmpeg (output none: only)\n"
    "    color_by COLUMN MAP MIN MAX     colour by a dump column (c_pe, vx, ...): viridis,\n"
    "                          plasma, coolwarm or grey from MIN to MAX\n"
    "    compression N         PNG deflate level, 0 (fastest) to 12 (smallest) (default 1)\n";

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

bool is_keyword(const std::string& word) {
  for (const auto& k : osao::setting_keywords())
    if (k == word) return true;
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  // llvmpipe draws 2-3x faster on huge pages (render/huge_pages.h): 500,000 atoms at 1280x720,
  // draw 66 -> 26 ms, write 21 -> 14 ms.
  osao::restart_with_huge_pages(argv);
  std::vector<std::string> files, tokens;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    // Leading arguments that name files are the inputs; the keywords follow.
    if (tokens.empty() && !is_keyword(a) && std::filesystem::is_regular_file(a))
      files.push_back(a);
    else
      tokens.push_back(a);
  }
  if (files.empty()) {
    if (!tokens.empty() && !is_keyword(tokens[0])) {
      std::fprintf(stderr, "osao-render: '%s' is not a readable file\n", tokens[0].c_str());
      return 2;
    }
    std::fputs(kUsage, stderr);
    return 2;
  }
  osao::Settings settings;
  try {
    osao::apply_settings(tokens, settings);
  } catch (const osao::SettingsError& e) {
    std::fprintf(stderr, "osao-render: %s\n", e.what());
    return 2;
  }

  try {
    osao::FramePipeline pipeline(settings);
    const auto& context = pipeline.renderer().context();
    std::fprintf(stderr, "osao-render: OpenGL renderer %s (%s)\n", context.renderer().c_str(),
                 context.platform().c_str());
    const std::vector<osao::NamedView> cameras = osao::frame_views(settings);
    size_t movie_view = 0;
    for (size_t k = 0; k < cameras.size(); ++k)
      if (cameras[k].name == settings.movie_view) movie_view = k;
    std::unique_ptr<osao::Movie> movie;
    if (!settings.movie.empty()) {
      auto dir = std::filesystem::path(settings.movie).parent_path();
      if (!dir.empty()) std::filesystem::create_directories(dir);
      movie = std::make_unique<osao::Movie>(settings.movie, settings.movie_fps, settings.width,
                                            settings.height);
    }
    osao::ParticleFrame frame;
    bool unknown_types_said = false;
    for (const auto& file : files) {
      std::string pattern = settings.output;
      if (pattern.empty()) pattern = std::filesystem::path(file).stem().string() + ".*.png";
      auto dir = std::filesystem::path(pattern).parent_path();
      if (!dir.empty()) std::filesystem::create_directories(dir);
      osao::ParticleFileReader reader(file, settings.color_by);
      while (reader.next(frame)) {
        const osao::ParticleView view = osao::particle_view(frame);
        pipeline.prepare(view, frame.has_box ? &frame.box : nullptr);
        const auto& n = pipeline.counts();
        std::string left_out = osao::left_out_message(n, !unknown_types_said);
        unknown_types_said |= n.unknown_type > 0;
        if (!left_out.empty())
          std::fprintf(stderr, "osao-render: %s step %lld: %s\n", file.c_str(),
                       (long long)frame.step, left_out.c_str());
        for (size_t k = 0; k < cameras.size(); ++k) {
          const osao::NamedView& camera = cameras[k];
          const osao::FrameImage& image = pipeline.draw(camera.view);
          if (movie && k == movie_view && !movie->add(image))
            throw std::runtime_error(movie->error());
          if (!settings.write_images) continue;
          auto t1 = Clock::now();
          std::string name = osao::output_name(pattern, frame.step, camera.name);
          osao::ImageWriteOptions options;
          options.depth_channel = settings.depth_channel;
          options.ambient_channel = settings.ambient_channel;
          options.compression = settings.compression;
          osao::write_image(name, image, options);
          const auto& t = pipeline.times();
          std::printf(
              "step %lld: %zu particles, ms pack %.1f volume %.1f cull %.1f draw %.1f "
              "read %.1f write %.1f -> %s\n",
              (long long)frame.step, frame.count(), t.pack, t.gpu.volume, t.gpu.cull,
              t.gpu.upload + t.gpu.draw, t.gpu.read_back, ms_since(t1), name.c_str());
          std::fflush(stdout);
        }
      }
    }
    if (movie && !movie->finish()) throw std::runtime_error(movie->error());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "osao-render: %s\n", e.what());
    return 1;
  }
  return 0;
}
