// Under mpiexec: every way of depth compositing (gather, reduce, shared memory) gives rank 0
// exactly the picture a serial merge of all ranks' pictures gives, for pictures that cover all,
// a band, a corner or nothing, one row (not all on rank 0), with ties in depth, with and without
// the ambient channel. Usage: mpiexec -n P mpi_composite
#include <mpi.h>

#include <cstdio>
#include <cstring>
#include <limits>
#include <random>

#include "frame/parallel.h"

namespace {

using osao::FrameImage;

// Rank q's picture of a case: reproducible on every rank from (case, q).
FrameImage picture(int which, int q, int size, bool ambient) {
  const int w = 97 + 13 * which, h = 61 + 7 * which;
  FrameImage image;
  image.width = w, image.height = h;
  const size_t n = size_t(w) * h;
  image.rgba.assign(4 * n, 7);  // the background colour, the same on every rank
  image.depth.assign(n, std::numeric_limits<float>::infinity());
  if (ambient) image.ambient.assign(n, 1.0f);
  std::mt19937 rng(1000 * which + q);
  for (size_t i = 0; i < n; ++i) {
    const int x = int(i % w), y = int(i / w);
    bool hit = false;
    if (which == 0) hit = rng() % 10 < 7;                                       // all over
    if (which == 1) hit = x >= w * q / size - 3 && x < w * (q + 1) / size + 3;  // bands
    if (which == 2) hit = q % 2 == 0 && x < 10 + q && y < 5 + q;                // corners, or none
    if (which == 3) hit = q > 0 && y == h / 2 && x >= q && x < w - q;  // one row, fewer than ranks
    if (!hit) continue;
    image.depth[i] = float(rng() % 4);  // few depths: ties between ranks
    const uint32_t c = rng();
    std::memcpy(&image.rgba[4 * i], &c, 4);
    if (ambient) image.ambient[i] = float(rng() % 256) / 255;
  }
  return image;
}

// The serial merge: nearest wins, equal depths fall to the smaller packed colour.
FrameImage reference(int which, int size, bool ambient) {
  FrameImage all = picture(which, 0, size, ambient);
  for (int q = 1; q < size; ++q) {
    const FrameImage other = picture(which, q, size, ambient);
    for (size_t i = 0; i < all.depth.size(); ++i) {
      uint32_t a, b;
      std::memcpy(&a, &all.rgba[4 * i], 4);
      std::memcpy(&b, &other.rgba[4 * i], 4);
      if (!(other.depth[i] < all.depth[i] || (other.depth[i] == all.depth[i] && b < a))) continue;
      all.depth[i] = other.depth[i];
      std::memcpy(&all.rgba[4 * i], &b, 4);
      if (ambient) all.ambient[i] = other.ambient[i];
    }
  }
  return all;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int failures = 0;
  {
    osao::MpiCollectives mpi(MPI_COMM_WORLD);
    using C = osao::MpiCollectives::Compositing;
    const std::pair<C, const char*> methods[] = {{C::gather, "gather"},
                                                 {C::reduce, "reduce"},
                                                 {C::shared, "shared"},
                                                 {C::automatic, "auto"}};
    for (auto [method, name] : methods)
      for (int which = 0; which < 4; ++which)
        for (bool ambient : {false, true}) {
          mpi.method = method;
          FrameImage image = picture(which, mpi.rank, mpi.size, ambient);
          mpi.composite(image, ambient);
          if (mpi.rank != 0) continue;
          const FrameImage want = reference(which, mpi.size, ambient);
          const bool same =
              image.rgba == want.rgba && image.depth == want.depth && image.ambient == want.ambient;
          std::printf("%-6s case %d%s: %s\n", name, which, ambient ? " ambient" : "",
                      same ? "same as the serial merge" : "DIFFERS from the serial merge");
          failures += same ? 0 : 1;
        }
  }
  MPI_Bcast(&failures, 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Finalize();
  return failures ? 1 : 0;
}
