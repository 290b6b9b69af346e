// PNG encoding of one real frame: size against time for OpenImageIO's zlib levels and filters,
// libspng (when built with it), osao's libdeflate encoder and its own run-length deflate. Encoding
// is single-threaded; run it pinned to one core (taskset -c 0) for the "one core" numbers of
// bench/RESULTS.md. Usage: png_bench FRAME.png [--repeat N]
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <string>
#include <vector>

#ifdef OSAO_HAVE_SPNG
#include <spng.h>
#endif

#include "stream/png_encode.h"
#include "timing.h"

using namespace osao;
using bench::Clock;

namespace {

struct Frame {
  int w = 0, h = 0;
  std::vector<uint8_t> rgba, rgb;
};

Frame read_frame(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw std::runtime_error("cannot read " + path + ": " + OIIO::geterror());
  Frame f;
  f.w = in->spec().width, f.h = in->spec().height;
  const size_t n = size_t(f.w) * f.h;
  f.rgba.assign(n * 4, 255);
  // Read as RGBA: a 3-channel file leaves alpha at 255 (frames are opaque).
  if (!in->read_image(0, 0, 0, std::min(4, in->spec().nchannels), OIIO::TypeDesc::UINT8,
                      f.rgba.data(), 4))
    throw std::runtime_error("cannot read pixels of " + path);
  f.rgb.resize(n * 3);
  return f;
}

// What image_io.cpp did before: RGBA to RGB, then OpenImageIO's PNG writer into memory.
void encode_oiio(Frame& f, int level, int filter, std::vector<unsigned char>& out) {
  const size_t n = size_t(f.w) * f.h;
  for (size_t i = 0; i < n; ++i) std::memcpy(&f.rgb[i * 3], &f.rgba[i * 4], 3);
  out.clear();
  OIIO::Filesystem::IOVecOutput memory(out);
  auto o = OIIO::ImageOutput::create("a.png");
  OIIO::ImageSpec spec(f.w, f.h, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("png:compressionLevel", level);
  spec.attribute("png:filter", filter);
  if (!o->set_ioproxy(&memory) || !o->open("a.png", spec) ||
      !o->write_image(OIIO::TypeDesc::UINT8, f.rgb.data()) || !o->close())
    throw std::runtime_error("OpenImageIO: " + o->geterror());
}

#ifdef OSAO_HAVE_SPNG
void encode_spng(Frame& f, int level, int filter, int strategy, std::vector<unsigned char>& out) {
  const size_t n = size_t(f.w) * f.h;
  for (size_t i = 0; i < n; ++i) std::memcpy(&f.rgb[i * 3], &f.rgba[i * 4], 3);
  spng_ctx* ctx = spng_ctx_new(SPNG_CTX_ENCODER);
  spng_set_option(ctx, SPNG_ENCODE_TO_BUFFER, 1);
  spng_set_option(ctx, SPNG_IMG_COMPRESSION_LEVEL, level);
  spng_set_option(ctx, SPNG_FILTER_CHOICE, filter);
  spng_set_option(ctx, SPNG_IMG_COMPRESSION_STRATEGY, strategy);
  spng_ihdr ihdr = {uint32_t(f.w), uint32_t(f.h), 8, SPNG_COLOR_TYPE_TRUECOLOR, 0, 0, 0};
  spng_set_ihdr(ctx, &ihdr);
  int err = spng_encode_image(ctx, f.rgb.data(), f.rgb.size(), SPNG_FMT_PNG, SPNG_ENCODE_FINALIZE);
  size_t len = 0;
  void* png = err ? nullptr : spng_get_png_buffer(ctx, &len, &err);
  if (!png) throw std::runtime_error(std::string("spng: ") + spng_strerror(err));
  out.assign(static_cast<unsigned char*>(png), static_cast<unsigned char*>(png) + len);
  std::free(png);
  spng_ctx_free(ctx);
}
#endif

// Decodes `png` (through a file) and checks that it holds the frame's RGB exactly: PNG is lossless.
void check_pixels(const Frame& f, const std::vector<unsigned char>& png, const char* what) {
  const std::string path = "/tmp/png_bench_check.png";
  FILE* file = std::fopen(path.c_str(), "wb");
  if (!file || std::fwrite(png.data(), 1, png.size(), file) != png.size() || std::fclose(file))
    throw std::runtime_error("cannot write " + path);
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw std::runtime_error(std::string(what) + ": cannot decode: " + OIIO::geterror());
  std::vector<uint8_t> px(size_t(f.w) * f.h * 3);
  if (!in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()))
    throw std::runtime_error(std::string(what) + ": cannot decode: " + in->geterror());
  for (size_t i = 0; i < size_t(f.w) * f.h; ++i)
    if (std::memcmp(&px[3 * i], &f.rgba[4 * i], 3) != 0)
      throw std::runtime_error(std::string(what) + ": pixels differ at " + std::to_string(i));
  std::remove(path.c_str());
}

double thread_cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

// Wall time and this thread's CPU time (the cost on one core, whatever else runs on the machine).
void measure(Frame& f, const char* what, int repeat,
             const std::function<void(std::vector<unsigned char>&)>& encode) {
  std::vector<unsigned char> out;
  encode(out);  // warm: buffers, compressor tables
  check_pixels(f, out, what);
  std::vector<double> wall, cpu;
  for (int r = 0; r < repeat; ++r) {
    auto t0 = Clock::now();
    double c0 = thread_cpu_ms();
    encode(out);
    cpu.push_back(thread_cpu_ms() - c0);
    wall.push_back(bench::ms_since(t0));
  }
  // The least CPU time as well: on a loaded machine it is the closest to a quiet run's.
  std::printf("| %-24s | %6.1f | %6.1f | %6.1f | %6.0f |\n", what, bench::median(cpu),
              *std::min_element(cpu.begin(), cpu.end()), bench::median(wall), out.size() / 1024.0);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: png_bench FRAME.png [--repeat N]\n");
    return 2;
  }
  int repeat = 9;
  for (int i = 2; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "--repeat") repeat = std::atoi(argv[++i]);
  try {
    Frame f = read_frame(argv[1]);
    std::printf("%s: %dx%d, raw RGB %.0f KiB, median of %d\n\n", argv[1], f.w, f.h,
                f.w * f.h * 3 / 1024.0, repeat);
    std::printf("| encoder | CPU ms | least CPU ms | wall ms | KiB |\n|---|---|---|---|---|\n");
    char what[64];
    // OpenImageIO's and libspng's PNG filters; osao writes rows unfiltered.
    const struct {
      const char* name;
      int oiio;
    } filters[] = {{"none", 8}, {"sub", 16}, {"up", 32}, {"paeth", 128}};
    for (int level : {1, 6})
      for (auto& fl : filters) {
        std::snprintf(what, sizeof what, "OIIO zlib %d, %s", level, fl.name);
        measure(f, what, repeat, [&](auto& out) { encode_oiio(f, level, fl.oiio, out); });
      }
    std::snprintf(what, sizeof what, "OIIO zlib 6, adaptive");
    measure(f, what, repeat, [&](auto& out) { encode_oiio(f, 6, 248, out); });
#ifdef OSAO_HAVE_SPNG
    // zlib's strategies (zlib.h): 0 default, 2 Huffman codes only, 3 run lengths only.
    for (auto [strategy, name] : {std::pair{0, "default"}, {2, "huffman"}, {3, "rle"}})
      for (auto& fl : filters) {
        std::snprintf(what, sizeof what, "spng zlib 1 %s, %s", name, fl.name);
        measure(f, what, repeat, [&](auto& out) { encode_spng(f, 1, fl.oiio, strategy, out); });
      }
#endif
    measure(f, "osao run-length 1, none", repeat,
            [&](auto& out) { encode_png_rgb(f.rgba.data(), f.w, f.h, PngOptions{}, out); });
    for (int level : {0, 1, 2, 4, 6, 9, 12}) {
      std::snprintf(what, sizeof what, "libdeflate %d, none", level);
      PngOptions o{level, false};
      measure(f, what, repeat, [&](auto& out) { encode_png_rgb(f.rgba.data(), f.w, f.h, o, out); });
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "png_bench: %s\n", e.what());
    return 1;
  }
}
