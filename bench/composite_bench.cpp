// Under mpiexec: the cost of the two reductions a parallel frame makes, the density volume
// allreduce and the depth compositing onto rank 0, against a naive gather of every rank's full
// picture to rank 0 (then merged there), measured in the same run. Two coverages: "full" (every
// rank covers 70 % of pixels all over the picture: the worst case for rectangles) and "slab"
// (rank r covers the r-th vertical band, 10 % wider, as a slab decomposition seen from the side);
// and "full+amb", the full case with the ambient channel (the naive gather still sends 8 bytes).
// Each way of compositing (shared memory on one node, the gather of rectangles, the reduction
// in pieces) is timed side by side. Usage: mpiexec -n P composite_bench [repeats]
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

#include "frame/parallel.h"

using Clock = std::chrono::steady_clock;

static double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

static double least(const std::vector<double>& v) {
  return *std::min_element(v.begin(), v.end());
}

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 10;
  osao::MpiCollectives mpi(MPI_COMM_WORLD);
  if (rank == 0)
    std::printf("%d ranks, %d repeats, the slowest rank's\n%-22s %15s %10s %10s %12s\n", size,
                repeats, "what", "size", "median ms", "least ms", "MB sent/rank");

  for (int n : {32, 64, 128}) {
    osao::VolumeData volume(size_t(n) * n * n, 1.0f / (rank + 1));
    std::vector<double> t;
    for (int r = 0; r < repeats + 1; ++r) {
      MPI_Barrier(MPI_COMM_WORLD);
      auto t0 = Clock::now();
      mpi.reduce_volume(true, volume);
      if (r) t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    }
    double ms = median(t);
    MPI_Allreduce(MPI_IN_PLACE, &ms, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    if (rank == 0)
      std::printf("%-22s %13d^3 %10.2f %10s %12.2f\n", "volume allreduce", n, ms, "",
                  size > 1 ? 2.0 * (size - 1) / size * volume.size() * 4 / 1e6 : 0.0);
  }

  for (auto [w, h] : {std::pair{1280, 720}, std::pair{1920, 1080}})
    for (const char* coverage : {"full", "slab", "full+amb"}) {
      const bool slab = coverage[0] == 's', ambient = coverage[4] == '+';
      const size_t pixels = size_t(w) * h;
      osao::FrameImage image;
      image.width = w, image.height = h;
      image.rgba.resize(pixels * 4);
      image.depth.resize(pixels);
      if (ambient) image.ambient.assign(pixels, 0.5f);
      std::mt19937 rng(rank + 1);
      std::uniform_real_distribution<float> u(0, 1);
      const int band_lo = int(w * (rank - 0.05) / size), band_hi = int(w * (rank + 1.05) / size);
      auto fill = [&] {
        for (size_t i = 0; i < pixels; ++i) {
          const int x = int(i % w);
          const bool hit = slab ? x >= band_lo && x < band_hi : u(rng) >= 0.3f;
          image.depth[i] = hit ? u(rng) : std::numeric_limits<float>::infinity();
          uint32_t c = rng();
          std::memcpy(&image.rgba[4 * i], &c, 4);
        }
      };
      // The ways of compositing side by side, then the naive gather, alternately.
      using C = osao::MpiCollectives::Compositing;
      const std::pair<C, const char*> ways[] = {{C::automatic, "composite (auto)"},
                                                {C::shared, "composite shared"},
                                                {C::gather, "composite gather"},
                                                {C::reduce, "composite reduce"}};
      std::vector<std::vector<double>> t(5);
      std::vector<unsigned char> all;
      std::vector<unsigned char> mine(pixels * 8);
      for (int r = 0; r < repeats + 1; ++r) {
        for (size_t k = 0; k < 4; ++k) {
          mpi.method = ways[k].first;
          fill();
          MPI_Barrier(MPI_COMM_WORLD);
          auto t0 = Clock::now();
          mpi.composite(image, ambient);
          if (r)
            t[k].push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        }
        // Naive: every rank's full colour + depth to rank 0, merged there.
        fill();
        MPI_Barrier(MPI_COMM_WORLD);
        auto t1 = Clock::now();
        for (size_t i = 0; i < pixels; ++i) {
          std::memcpy(&mine[8 * i], &image.depth[i], 4);
          std::memcpy(&mine[8 * i + 4], &image.rgba[4 * i], 4);
        }
        if (rank == 0) all.resize(mine.size() * size);
        MPI_Gather(mine.data(), int(mine.size()), MPI_BYTE, all.data(), int(mine.size()), MPI_BYTE,
                   0, MPI_COMM_WORLD);
        if (rank == 0)
          for (int q = 1; q < size; ++q)
            for (size_t i = 0; i < pixels; ++i) {
              float d, best;
              std::memcpy(&d, &all[(q * pixels + i) * 8], 4);
              std::memcpy(&best, &all[i * 8], 4);
              if (d < best) std::memcpy(&all[i * 8], &all[(q * pixels + i) * 8], 8);
            }
        if (r) t[4].push_back(std::chrono::duration<double, std::milli>(Clock::now() - t1).count());
      }
      double ms[10];
      for (int k = 0; k < 5; ++k) ms[k] = median(t[k]), ms[5 + k] = least(t[k]);
      MPI_Allreduce(MPI_IN_PLACE, ms, 10, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
      if (rank == 0) {
        char what[32];
        std::snprintf(what, sizeof what, "%dx%d %s", w, h, coverage);
        double image_mb = pixels * 8 / 1e6;
        for (int k = 0; k < 4; ++k)
          std::printf("%-22s %15s %10.2f %10.2f\n", ways[k].second, what, ms[k], ms[5 + k]);
        std::printf("%-22s %15s %10.2f %10.2f %12.2f\n", "naive gather to rank 0", what, ms[4],
                    ms[9], size > 1 ? image_mb : 0.0);
      }
    }
  MPI_Finalize();
  return 0;
}
