// What a long manifest costs a frame: a stream whose manifest holds N lines (written by an
// earlier run), then frames that append a new step and frames that render a step again, whose
// line is replaced and the manifest written again whole (atomically). Tiny pictures, so that
// the manifest's cost is what shows. Usage: manifest_bench DIR [--lines N] [--frames K]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "config/settings.h"
#include "stream/image_stream.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: manifest_bench DIR [--lines N] [--frames K]\n");
    return 2;
  }
  const fs::path dir = argv[1];
  long lines = 10000, frames = 200;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--lines")) lines = std::atol(argv[i + 1]);
    if (!std::strcmp(argv[i], "--frames")) frames = std::atol(argv[i + 1]);
  }
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream m(dir / "b.jsonl");
    for (long s = 0; s < lines; ++s)
      m << "{\"step\":" << s << ",\"time\":" << s * 0.005 << ",\"file\":\"b." << s
        << ".png\",\"particles\":31104,\"skipped\":{\"nonfinite\":0,\"radius\":0,\"outside\":0},"
           "\"unknown_type\":0,\"ms\":{\"volume\":4.1,\"draw\":61.0,\"composite\":0.00,"
           "\"write\":38.2}}\n";
  }
  osao::Settings settings;
  settings.width = settings.height = 4;
  settings.output = (dir / "b.*.png").string();
  const auto t0 = std::chrono::steady_clock::now();
  osao::ImageStream stream(osao::stream_settings(settings), settings.output);
  const double open_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  osao::FrameImage image;
  image.width = image.height = 4;
  image.rgba.assign(64, 128);
  image.depth.assign(16, 0);
  const auto time = [&](long first) {
    const auto t = std::chrono::steady_clock::now();
    for (long k = 0; k < frames; ++k) {
      osao::FrameFacts facts;
      facts.step = first + k;
      stream.add(image, facts, false);
    }
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count() /
           double(frames);
  };
  const double append_ms = time(lines), replace_ms = time(0);
  std::printf(
      "%ld lines (%.1f MB): open %.1f ms; per frame: new step %.3f ms, step again "
      "(line replaced, manifest rewritten) %.3f ms\n",
      lines, fs::file_size(dir / "b.jsonl") / 1e6, open_ms, append_ms, replace_ms);
  return 0;
}
