// Checks frames of the tests (LAMMPS, MPI).
//   image_check nonblank FILE...   each image has at least 0.5 % of its pixels lit
//                                         and is not one colour
//   image_check same A B TOL MAX   at most MAX pixels differ by more than TOL (0..255)
#include "image_compare.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

namespace {

bool read(const char* path, std::vector<unsigned char>& px, int& w, int& h) {
  osao::test::Picture p = osao::test::read_rgb(path);
  if (p.width == 0) {
    std::fprintf(stderr, "image_check: cannot read %s (a PNG file)\n", path);
    return false;
  }
  w = p.width, h = p.height;
  px = std::move(p.data);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 3 && std::strcmp(argv[1], "nonblank") == 0) {
    int bad = 0;
    for (int i = 2; i < argc; ++i) {
      std::vector<unsigned char> px;
      int w = 0, h = 0;
      if (!read(argv[i], px, w, h)) return 1;
      size_t lit = 0, n = size_t(w) * h;
      bool constant = true;
      for (size_t p = 0; p < n; ++p) {
        const unsigned char* c = &px[3 * p];
        if (c[0] > 8 || c[1] > 8 || c[2] > 8) ++lit;
        if (std::memcmp(c, &px[0], 3) != 0) constant = false;
      }
      double share = n ? 100.0 * double(lit) / double(n) : 0;
      bool ok = !constant && share >= 0.5;
      std::printf("%s: %dx%d, %.1f %% of the pixels lit%s\n", argv[i], w, h, share,
                  ok ? "" : " -- BLANK");
      bad += !ok;
    }
    return bad ? 1 : 0;
  }
  if (argc == 6 && std::strcmp(argv[1], "same") == 0) {
    // On failure the diff image and report go beside B (tests/image_compare.h).
    const osao::test::Tolerance tol{std::atoi(argv[4]), size_t(std::atoll(argv[5]))};
    const osao::test::ImageComparison r = osao::test::compare_images(argv[2], argv[3], tol);
    std::printf("%s vs %s: %zu pixels differ by more than %d (largest difference %d)\n", argv[2],
                argv[3], r.over, tol.channel, r.largest);
    if (!r.passed) std::fprintf(stderr, "%s\n", r.message.c_str());
    return r.passed ? 0 : 1;
  }
  std::fprintf(stderr, "usage: image_check nonblank FILE... | same A B TOLERANCE MAX_PIXELS\n");
  return 2;
}
