// osao-render: renders particle files (LAMMPS text dumps, XYZ) offline, one image per frame,
// with the same keywords as an input deck.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "config/settings.h"
#include "frame/annotations.h"
#include "frame/pipeline.h"
#include "osao/osao_process.h"
#include "particle_file.h"
#include "stream/image_stream.h"
#include "supersample.h"

namespace {

const char* const kUsage =
    "usage: osao-render FILE... [keyword value...]\n"
    "  Renders every frame of LAMMPS dumps (dump atom / dump custom, text or binary), XYZ files\n"
    "  (extended XYZ too) and LAMMPS data files (write_data), each found by its content,\n"
    "  gzip'ed or not. FILE '-' is standard input (its frames: stdin.*.png).\n"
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

// The input files (the leading arguments that name files) and the keywords after them; an exit
// status when the arguments are all there is to it (help, usage), else -1.
int read_arguments(int argc, char** argv, std::vector<std::string>& files,
                   std::vector<std::string>& tokens) {
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    std::error_code ec;  // a name too long for the system is no file, not an exception
    const bool is_file = a == "-" || std::filesystem::is_regular_file(a, ec);  // "-": stdin
    if (tokens.empty() && !osao::is_setting_keyword(a) && is_file)
      files.push_back(a);
    else
      tokens.push_back(a);
  }
  if (!files.empty()) return -1;
  if (!tokens.empty() && !osao::is_setting_keyword(tokens[0])) {
    std::fprintf(stderr, "osao-render: '%s' is not a readable file\n", tokens[0].c_str());
    return 2;
  }
  std::fputs(kUsage, stderr);
  return 2;
}

// The name of a file's frames without `output`: the file's own without its extension; standard
// input's are stdin.*.png ("-" would make names that read as options); a '*' in the name would
// be a second step.
std::string stream_stem(const std::string& file) {
  std::string stem = file == "-" ? "stdin" : std::filesystem::path(file).stem().string();
  std::replace(stem.begin(), stem.end(), '*', '_');
  return stem;
}

// Without `output`, each file's frames go to FILE.*.png in the current directory: two files of
// one name (a/run.dump, b/run.dump) would write the same frames and manifest. Refused before
// anything is rendered; with `output` all files are one stream, a step seen twice replacing
// its frame.
void check_streams(const std::vector<std::string>& files, const osao::Settings& settings) {
  if (std::count(files.begin(), files.end(), "-") > 1)
    throw osao::SettingsError("'-' (standard input) is given twice; it can be read once");
  if (!osao::output_pattern(settings).empty() || !settings.write_images) return;
  for (size_t i = 0; i < files.size(); ++i)
    for (size_t j = 0; j < i; ++j) {
      const auto a = stream_stem(files[j]), b = stream_stem(files[i]);
      if (a == b && std::filesystem::path(files[j]) != std::filesystem::path(files[i]))
        throw osao::SettingsError("'" + files[j] + "' and '" + files[i] + "' would both write " +
                                  a + ".*.png and its manifest; give `output PATTERN` " +
                                  "(one stream for all the files, in their order) or render them " +
                                  "one at a time");
    }
}

// Renders every frame of every file through one image stream (a manifest and a viewer page
// next to the frames, as a live run leaves them), one progress line per picture.
class Replay {
 public:
  explicit Replay(const osao::Settings& settings)
      : settings_(settings), pipeline_(settings), cameras_(osao::frame_views(settings)) {
    const auto& context = pipeline_.renderer().context();
    std::fprintf(stderr, "osao-render: OpenGL renderer %s (%s)\n", context.renderer().c_str(),
                 context.platform().c_str());
    for (size_t k = 0; k < cameras_.size(); ++k)
      if (cameras_[k].name == settings.movie_view) movie_view_ = k;
  }

  void file(const std::string& file) {
    // The first frame is read before the stream opens: a file that is refused leaves no
    // manifest, page or lock behind.
    osao::ParticleFileReader reader(file, settings_.color_by);
    osao::ParticleFrame frame;
    if (!reader.next(frame)) return;
    std::string pattern = osao::output_pattern(settings_);
    if (pattern.empty()) pattern = stream_stem(file) + ".*.png";
    if (!stream_)
      stream_ = std::make_unique<osao::ImageStream>(osao::stream_settings(settings_), pattern);
    else if (settings_.write_images && pattern != pattern_)
      stream_->open_images(pattern);
    pattern_ = pattern;
    do step(file, frame);
    while (reader.next(frame));
  }

  void finish() {
    const std::string why = stream_ ? stream_->finish() : "";
    if (!why.empty()) throw std::runtime_error(why);
  }

 private:
  void step(const std::string& file, const osao::ParticleFrame& frame) {
    pipeline_.prepare(osao::particle_view(frame), frame.has_box ? &frame.box : nullptr);
    osao::FrameFacts facts;
    facts.step = frame.step;
    facts.time = std::nan("");  // a dump does not say
    facts.particles = pipeline_.counts().drawn;
    facts.counts = pipeline_.counts();
    const std::string left_out = osao::left_out_message(facts.counts, !unknown_types_said_);
    unknown_types_said_ |= facts.counts.unknown_type > 0;
    if (!left_out.empty())
      std::fprintf(stderr, "osao-render: %s step %lld: %s\n",
                   file == "-" ? "standard input" : file.c_str(), (long long)frame.step,
                   left_out.c_str());
    if (!pipeline_.scalar_range_found().empty())
      std::printf("step %lld: %s\n", (long long)frame.step, pipeline_.scalar_range_found().c_str());
    const auto& t = pipeline_.times();
    facts.volume_ms = t.volume();
    for (size_t k = 0; k < cameras_.size(); ++k, facts.volume_ms = 0) {
      // The pipeline's picture, reused view to view: averaged down in place when supersampled.
      osao::FrameImage& image = const_cast<osao::FrameImage&>(pipeline_.draw(cameras_[k].view));
      osao::resolve_samples(image, osao::sample_factor(settings_));
      annotations_.draw(image, frame.step, facts.time, pipeline_.appearance(),
                        pipeline_.pixel_size());
      facts.view = cameras_[k].name;
      facts.draw_ms = t.gpu.total();
      facts.parts = t.parts(facts.volume_ms > 0);
      const osao::Written w = stream_->add(image, facts, k == movie_view_);
      if (!w.warning.empty()) std::fprintf(stderr, "osao-render: %s\n", w.warning.c_str());
      if (!settings_.write_images) continue;
      std::printf(
          "step %lld: %zu particles, ms pack %.1f volume %.1f cull %.1f draw %.1f read %.1f "
          "write %.1f -> %s\n",
          (long long)frame.step, frame.count(), t.pack + t.mips, t.gpu.volume, t.gpu.cull,
          t.gpu.upload + t.gpu.ambient + t.gpu.draw, t.gpu.read_back, w.write_ms, w.file.c_str());
      std::fflush(stdout);
    }
  }

  const osao::Settings& settings_;
  osao::FramePipeline pipeline_;
  osao::Annotations annotations_{settings_};
  const std::vector<osao::NamedView> cameras_;
  size_t movie_view_ = 0;
  std::unique_ptr<osao::ImageStream> stream_;
  std::string pattern_;
  bool unknown_types_said_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  osao_restart_with_huge_pages(argv);  // osao/osao_process.h says why
  std::vector<std::string> files, tokens;
  const int done = read_arguments(argc, argv, files, tokens);
  if (done >= 0) return done;
  osao::Settings settings;
  try {
    osao::apply_settings(tokens, settings);
    check_streams(files, settings);
    Replay replay(settings);
    for (const auto& file : files) replay.file(file);
    replay.finish();
  } catch (const osao::SettingsError& e) {
    std::fprintf(stderr, "osao-render: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "osao-render: %s\n", e.what());
    return 1;
  } catch (...) {
    std::fprintf(stderr, "osao-render: internal error (an unknown exception); please report it\n");
    return 1;
  }
  return 0;
}
