// Shared pieces of the tests: one renderer per process, and small image helpers.
#pragma once

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "frame.h"
#include "image_compare.h"
#include "osao/osao.h"
#include "particles.h"
#include "sphere_renderer.h"
#include "stream/image_stream.h"

namespace osao::test {

// The sanitizers' runtimes take address space and descriptors of their own (ASan reserves
// terabytes of shadow memory; UBSan reads memory it checks through a pipe): under them limits
// such as `ulimit -v` and `ulimit -n` are theirs to hit, and tests of those are for the plain
// build.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true, kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAddressSanitizer = true, kSanitized = true;
#elif __has_feature(undefined_behavior_sanitizer)
constexpr bool kAddressSanitizer = false, kSanitized = true;
#else
constexpr bool kAddressSanitizer = false, kSanitized = false;
#endif
#else
constexpr bool kAddressSanitizer = false, kSanitized = false;
#endif

// A Unix socket bound at `path`, as a hostile user plants one at a file osao opens; the
// socket file stays until `close` and unlink.
struct PlantedSocket {
  explicit PlantedSocket(const std::filesystem::path& path)
      : fd(::socket(AF_UNIX, SOCK_STREAM, 0)) {
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::snprintf(address.sun_path, sizeof address.sun_path, "%s", path.c_str());
    bound = ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
  }
  ~PlantedSocket() { ::close(fd); }
  PlantedSocket(const PlantedSocket&) = delete;
  PlantedSocket& operator=(const PlantedSocket&) = delete;
  int fd;
  bool bound = false;
};

// GL context creation and shader compilation cost a fraction of a second: do them once.
inline SphereRenderer& renderer() {
  static std::unique_ptr<SphereRenderer> r = std::make_unique<SphereRenderer>();
  return *r;
}

inline const uint8_t* pixel(const FrameImage& im, int x, int row) {
  return &im.rgba[(size_t(row) * im.width + x) * 4];
}

// A background that no lit sphere can have: spheres facing away from every light are black, and
// the highlight is white, so pure blue marks "no sphere" unambiguously for non-blue spheres.
inline RenderStyle marker_style() {
  RenderStyle s;
  s.background = {0, 0, 1};
  return s;
}

inline bool is_background(const FrameImage& im, int x, int row,
                          const RenderStyle& style = marker_style()) {
  const uint8_t* p = pixel(im, x, row);
  for (int c = 0; c < 3; ++c)
    if (p[c] != uint8_t(style.background[c] * 255 + 0.5f)) return false;
  return true;
}

// The share of pixels whose colour may differ at all (compare_frames, channel tolerance 0)
// between two pictures of one scene: pictures whose visibility the CPU found (culling) and those
// the GPU rasterized agree but where a pixel centre lies within rounding of a rim or of the curve
// where two spheres meet. The GPU's rim is the rougher: its discriminant subtracts squares of the
// view distance. A few in 100,000 pixels of MD data; up to 4 in 10,000 where a lattice puts pixel
// centres on the rims (test_ellipsoid's wall).
inline constexpr double kRoundingPixels = 1e-3;  // their share, at most

inline std::string output_path(const std::string& name) {
  std::filesystem::create_directories(OSAO_TEST_OUTPUT);
  return std::string(OSAO_TEST_OUTPUT) + "/" + name;
}

// Borrowed x[i][3] positions of doubles and their types, as the renderer reads them.
inline ParticleView view_of(const std::vector<double>& xyz, const std::vector<int32_t>& type) {
  ParticleView p;
  p.count = type.size();
  p.x = xyz.data(), p.y = xyz.data() + 1, p.z = xyz.data() + 2;
  p.position_stride = 24;
  p.type = type.data();
  return p;
}

// An empty directory of that name under the test output.
inline std::filesystem::path fresh_dir(const std::string& name) {
  std::filesystem::path d = output_path(name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// Particles for osao_execute: AoS positions x[i][3] (stride 24) and their types.
inline osao_particles particles_of(const std::vector<double>& xyz,
                                   const std::vector<int32_t>& type) {
  osao_particles p{};
  p.count = type.size();
  p.real = OSAO_FLOAT64;
  p.x = xyz.data(), p.y = xyz.data() + 1, p.z = xyz.data() + 2;
  p.position_stride = 24;
  p.type = type.data(), p.type_stride = 4;
  return p;
}

// A frame whose every pixel differs from its neighbours: colour (x, y, x + y), depth x / 2,
// ambient y / h; for the image writers' round trips.
inline FrameImage gradient(int w, int h) {
  FrameImage im;
  im.width = w, im.height = h;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      for (uint8_t v : {uint8_t(x), uint8_t(y), uint8_t(x + y), uint8_t(255)}) im.rgba.push_back(v);
      im.depth.push_back(float(x) * 0.5f);
      im.ambient.push_back(float(y) / h);
    }
  return im;
}

// A rendered frame as a picture for compare_pictures (its colour; alpha is not compared).
inline Picture picture_of(const FrameImage& im) {
  return Picture{im.width, im.height, 4, im.rgba};
}

// compare_pictures for two frames drawn in the test. On failure both go to the test output as
// NAME.png and NAME.expected.png, beside NAME.diff.png and NAME.report.txt.
inline ImageComparison compare_frames(const FrameImage& expected, const FrameImage& actual,
                                      Tolerance tol, const std::string& name) {
  const std::filesystem::path stem = output_path(name);
  ImageComparison r = compare_pictures(picture_of(expected), picture_of(actual), tol, stem);
  if (!r.passed) {
    write_image(stem.string() + ".png", actual);
    write_image(stem.string() + ".expected.png", expected);
    r.message += "\npictures:   " + stem.string() + ".png, " + stem.string() + ".expected.png";
  }
  return r;
}

// The 8-bit pixels of a PNG file, RGB or RGBA as the file has them (empty if it cannot be read).
inline std::vector<uint8_t> pixels(const std::filesystem::path& file) {
  return read_picture(file).data;
}

// Sets (or, with nullptr, unsets) an environment variable for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) had_ = true, old_ = old;
    value ? setenv(name, value, 1) : unsetenv(name);
  }
  ~ScopedEnv() { had_ ? setenv(name_, old_.c_str(), 1) : unsetenv(name_); }

 private:
  const char* name_;
  bool had_ = false;
  std::string old_;
};

}  // namespace osao::test
