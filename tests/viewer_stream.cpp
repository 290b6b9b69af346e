// Writes a real image stream with the C API for the viewer's browser test: a block of atoms
// with a band of the second type that moves with the step, and a column on one corner that
// tells the views of an orbit apart. Run again with later steps, it appends to the stream.
// Usage: viewer_stream DIR FIRST LAST [keyword value...]
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "osao/osao.h"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: viewer_stream DIR FIRST LAST [keyword value...]\n");
    return 2;
  }
  const std::string dir = argv[1];
  const long first = std::atol(argv[2]), last = std::atol(argv[3]);
  std::string deck =
      "size 320 240 every 1 log none on_error abort view 70 30 zoom 1.4 box yes\noutput \"" + dir +
      "/melt.*.png\"\n";
  for (int i = 4; i < argc; ++i) deck += std::string(argv[i]) + " ";
  osao_context* c = nullptr;
  if (osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c) != OSAO_OK) {
    std::fprintf(stderr, "viewer_stream: %s\n", osao_last_error(nullptr));
    return 1;
  }
  const int n = 10;
  std::vector<double> xyz;
  std::vector<int32_t> type;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) xyz.insert(xyz.end(), {i + 0.5, j + 0.5, k + 0.5});
  for (int k = n; k < n + 6; ++k) xyz.insert(xyz.end(), {0.5, 0.5, k + 0.5});
  const size_t count = xyz.size() / 3;
  type.resize(count);
  osao_box box{{0, 0, 0}, {double(n), double(n), double(n + 6)}, {0, 0, 0}};
  int failed = 0;
  for (long step = first; step <= last; ++step) {
    for (size_t a = 0; a < count; ++a)
      type[a] = a >= size_t(n * n * n) ? 3 : int(xyz[3 * a]) == step % n ? 2 : 1;
    osao_particles p{};
    p.count = count;
    p.real = OSAO_FLOAT64;
    p.x = xyz.data(), p.y = xyz.data() + 1, p.z = xyz.data() + 2;
    p.position_stride = 24;
    p.type = type.data(), p.type_stride = 4;
    if (osao_execute(c, step, 0.005 * step, &p, &box) != OSAO_OK) failed = 1;
  }
  if (osao_finalize(c) != OSAO_OK) failed = 1;
  return failed;
}
