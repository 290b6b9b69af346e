// What osao_execute costs a simulation on a step that the deck does not render: the call and
// one comparison. Usage: api_bench [calls]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "osao/osao.h"

int main(int argc, char** argv) {
  long long calls = argc > 1 ? std::atoll(argv[1]) : 100000000LL;
  std::string dir = (std::filesystem::temp_directory_path() / "osao-api-bench").string();
  std::string deck = "every 1000000000000 log none size 64 64\noutput " + dir + "/f.*.png\n";
  osao_context* c = nullptr;
  if (osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c) != OSAO_OK) {
    std::fprintf(stderr, "api_bench: %s\n", osao_last_error(nullptr));
    return 1;
  }
  double x[3] = {0, 0, 0};
  osao_particles p{};
  p.count = 1, p.x = x, p.y = x + 1, p.z = x + 2, p.position_stride = 24;
  long long skipped = 0;
  auto t0 = std::chrono::steady_clock::now();
  for (long long step = 1; step <= calls; ++step)
    skipped += osao_execute(c, step, 0.0, &p, nullptr) == OSAO_SKIPPED;
  double ns =
      std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
  osao_finalize(c);
  std::printf("%lld non-rendered steps: %.2f ns each (%lld skipped)\n", calls, ns / calls, skipped);
  return skipped == calls ? 0 : 1;
}
