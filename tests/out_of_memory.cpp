// Frames drawn while the process is short of memory: an address-space limit (RLIMIT_AS) a given
// margin above what the process holds, stepped from nothing to plenty, so that the allocation
// that fails lands in every stage of a frame in turn (OpenMP regions too, whose exceptions
// ended the process: std::terminate). Every frame must return, failed or not, and one drawn
// without the limit after each must succeed. Prints one line per margin; exits 0 when no frame
// ended the process, some failed and some were drawn under a limit.
#include <osao/osao.h>
#include <osao/osao_query.h>
#include <sys/resource.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace {

size_t address_space() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmSize:", 0) == 0) return std::stoull(line.substr(7)) * 1024;
  return 0;
}

void limit(rlim_t bytes) {
  rlimit r{};
  getrlimit(RLIMIT_AS, &r);
  r.rlim_cur = bytes;
  setrlimit(RLIMIT_AS, &r);
}

// Whether the last frame was written, and `frames` have been in all (-1: any number; under
// `on_error warn` a dropped frame returns OSAO_OK).
bool written(osao_context* c, long long frames) {
  osao_frame_report report{};
  return osao_last_report(c, &report) == OSAO_OK && !report.dropped &&
         (frames < 0 || report.frames == frames);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: out_of_memory DIR\n");
    return 2;
  }
  const std::string deck =
      "every 1 size 160 120 log none on_error warn\noutput " + std::string(argv[1]) + "/f.*.png\n";
  // 4,000,000 spheres at a liquid's density: the volume, the contact lists, the pictures.
  const size_t n = 4000000;
  const double edge = 160;
  std::vector<double> xyz(3 * n);
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> at(0, edge);
  for (double& v : xyz) v = at(random);
  osao_particles p{};
  p.real = OSAO_FLOAT64;
  p.x = xyz.data(), p.y = xyz.data() + 1, p.z = xyz.data() + 2, p.position_stride = 24;
  const osao_box box = {{0, 0, 0}, {edge, edge, edge}, {1, 1, 1}};
  int failed = 0, drawn = 0;
  for (int margin_mb = 0; margin_mb <= 800; margin_mb += margin_mb < 300 ? 10 : 100) {
    // A fresh context each time, set up on 1,000 particles: the large frame's buffers are new.
    osao_context* c = nullptr;
    if (osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c) != OSAO_OK) {
      std::fprintf(stderr, "out_of_memory: %s\n", osao_last_error(nullptr));
      return 1;
    }
    osao_set_error_callback(
        c, [](osao_status, const char*, void*) {}, nullptr);  // said below
    p.count = 1000;
    if (osao_execute(c, 0, 0, &p, &box) != OSAO_OK || osao_flush(c) != OSAO_OK || !written(c, 1)) {
      std::fprintf(stderr, "out_of_memory: the small frame failed: %s\n", osao_last_error(c));
      return 1;
    }
    p.count = n;
    const size_t before = address_space();
    limit(before + (size_t(margin_mb) << 20));
    const osao_status s = osao_execute(c, 1, 0, &p, &box);
    const osao_status flushed = osao_flush(c);  // the pictures written behind the call
    limit(RLIM_INFINITY);
    const bool ok = s == OSAO_OK && flushed == OSAO_OK && written(c, 2);
    std::printf("margin %3d MB (VmSize %zu -> %zu MB): %s\n", margin_mb, before >> 20,
                address_space() >> 20, ok ? "drawn" : osao_last_error(c));
    (ok ? drawn : failed) += 1;
    const osao_status after = osao_execute(c, 2, 0, &p, &box);
    if (after != OSAO_OK || osao_flush(c) != OSAO_OK || !written(c, -1) ||
        osao_finalize(c) != OSAO_OK) {
      std::fprintf(stderr, "out_of_memory: the frame after margin %d MB failed: %s\n", margin_mb,
                   osao_last_error(c));
      return 1;
    }
  }
  std::printf("%d frames failed, %d drawn under a limit\n", failed, drawn);
  return failed > 0 && drawn > 0 ? 0 : 1;
}
