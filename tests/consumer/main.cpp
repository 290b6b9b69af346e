// A simulation code's view of the installed library: osao.h only. Renders one sphere into
// DIR (argv[1]) and checks that the frame was written; exits non-zero on failure.
#include <osao/osao.h>
#include <osao/osao_query.h>

#include <cstdio>
#include <string>

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  const std::string deck =
      "every 1 size 64 64 log none output " + std::string(argv[1]) + "/sphere.*.png\n";
  osao_context* ctx = nullptr;
  if (osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &ctx) != OSAO_OK) {
    std::fprintf(stderr, "consumer: %s\n", osao_last_error(nullptr));
    return 1;
  }
  const double xyz[3] = {0, 0, 0};
  osao_particles p{};
  p.count = 1;
  p.real = OSAO_FLOAT64;
  p.x = xyz, p.y = xyz + 1, p.z = xyz + 2;
  p.position_stride = sizeof xyz;
  const osao_box box = {{-1, -1, -1}, {1, 1, 1}, {0, 0, 0}};
  const osao_status s = osao_execute(ctx, 0, 0.0, &p, &box);
  osao_flush(ctx);  // the frame is written behind the call (`queue`): in place now
  osao_frame_report report{};
  osao_last_report(ctx, &report);
  std::printf("status %d, file %s, %lld frames\n", int(s), report.file, report.frames);
  const bool written = s == OSAO_OK && !report.dropped && report.frames == 1 &&
                       std::string(report.file).find("sphere.000000000.png") != std::string::npos;
  if (!written) std::fprintf(stderr, "consumer: %s\n", osao_last_error(ctx));
  return osao_finalize(ctx) == OSAO_OK && written ? 0 : 1;
}
