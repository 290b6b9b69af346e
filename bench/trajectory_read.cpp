// Reads every frame of a particle file with osao-render's reader (ParticleFileReader) and prints
// the time: the reading half of osao-render, without the drawing. bench/xtc_read.sh runs it beside
// MDAnalysis on the same file.
#include <chrono>
#include <cstdio>

#include "tools/particle_file.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: trajectory_read FILE\n");
    return 2;
  }
  try {
    const auto start = std::chrono::steady_clock::now();
    osao::ParticleFileReader reader(argv[1]);
    osao::ParticleFrame frame;
    size_t frames = 0, atoms = 0;
    double checksum = 0;  // so that nothing read is left unused
    while (reader.next(frame)) {
      ++frames, atoms += frame.count();
      checksum += frame.position.empty() ? 0 : frame.position[frame.position.size() / 2];
    }
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("osao %zu frames %zu atoms %.3f s %.1f ms/frame (checksum %g)\n", frames, atoms, s,
                1e3 * s / double(frames), checksum);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trajectory_read: %s\n", e.what());
    return 1;
  }
  return 0;
}
