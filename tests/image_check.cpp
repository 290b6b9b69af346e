// Checks frames of the tests (LAMMPS, MPI).
//   image_check nonblank FILE...   each image has at least 0.5 % of its pixels lit
//                                         and is not one colour
//   image_check same A B TOL MAX   at most MAX pixels differ by more than TOL (0..255)
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

bool read(const char* path, std::vector<unsigned char>& px, int& w, int& h) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) {
    std::fprintf(stderr, "image_check: cannot read %s\n", path);
    return false;
  }
  w = in->spec().width, h = in->spec().height;
  px.assign(size_t(w) * h * 3, 0);
  return in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data());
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
    std::vector<unsigned char> a, b;
    int wa = 0, ha = 0, wb = 0, hb = 0;
    if (!read(argv[2], a, wa, ha) || !read(argv[3], b, wb, hb)) return 1;
    if (wa != wb || ha != hb) {
      std::fprintf(stderr, "%s is %dx%d, %s is %dx%d\n", argv[2], wa, ha, argv[3], wb, hb);
      return 1;
    }
    const int tolerance = std::atoi(argv[4]), max_pixels = std::atoi(argv[5]);
    int differ = 0, worst = 0;
    for (size_t i = 0; i < a.size(); i += 3) {
      int d = 0;
      for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(int(a[i + k]) - int(b[i + k])));
      worst = std::max(worst, d);
      differ += d > tolerance;
    }
    std::printf("%s vs %s: %d pixels differ by more than %d (largest difference %d)\n", argv[2],
                argv[3], differ, tolerance, worst);
    return differ > max_pixels ? 1 : 0;
  }
  std::fprintf(stderr, "usage: image_check nonblank FILE... | same A B TOLERANCE MAX_PIXELS\n");
  return 2;
}
