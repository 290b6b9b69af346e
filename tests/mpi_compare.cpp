// Compares two images pixel by pixel: exits non-zero if more than MAX_PIXELS pixels differ by
// more than TOLERANCE (0..255) in any channel. Usage: mpi_compare A B TOLERANCE MAX_PIXELS
#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <cstdlib>
#include <vector>

static std::vector<unsigned char> read(const char* path, int& w, int& h) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) return {};
  w = in->spec().width, h = in->spec().height;
  std::vector<unsigned char> px(size_t(w) * h * 3);
  in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data());
  return px;
}

int main(int argc, char** argv) {
  if (argc < 5) return 2;
  int wa = 0, ha = 0, wb = 0, hb = 0;
  auto a = read(argv[1], wa, ha), b = read(argv[2], wb, hb);
  if (a.empty() || b.empty() || wa != wb || ha != hb) {
    std::fprintf(stderr, "mpi_compare: cannot compare %s and %s\n", argv[1], argv[2]);
    return 1;
  }
  const int tolerance = std::atoi(argv[3]), max_pixels = std::atoi(argv[4]);
  int differ = 0, worst = 0;
  for (size_t i = 0; i < a.size(); i += 3) {
    int d = 0;
    for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(int(a[i + k]) - int(b[i + k])));
    worst = std::max(worst, d);
    differ += d > tolerance;
  }
  std::printf("%s vs %s: %d pixels differ by more than %d (largest difference %d)\n", argv[1],
              argv[2], differ, tolerance, worst);
  return differ > max_pixels ? 1 : 0;
}
