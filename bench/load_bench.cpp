// Load: a big frame stream through the C API, as a simulation drives it, watching what a long
// run must not accumulate: resident memory (VmRSS each frame, VmHWM), open file descriptors and
// GL objects (counted after the first frame and after the last), and the time per frame (wall
// and CPU).
// Usage (under mpiexec for several ranks; PARTICLES is per rank):
//   load_bench PARTICLES FRAMES [--size W H] [--out DIR] [--check]
// --check: exit 1 if descriptors or GL objects grew between the first and the last frame (a
// leak), so that a small run can be a test.
#define GL_GLEXT_PROTOTYPES 1  // libOpenGL (glvnd) exports every core entry point
#include <GL/glcorearb.h>
#include <dirent.h>
#include <mpi.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "osao/osao.h"

namespace {

// A field of /proc/self/status in kB (VmRSS, VmHWM).
long status_kb(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(field, 0) == 0) return std::atol(line.c_str() + std::strlen(field) + 1);
  return -1;
}

int open_descriptors() {
  int n = 0;
  if (DIR* d = opendir("/proc/self/fd")) {
    while (dirent* e = readdir(d)) n += e->d_name[0] != '.';
    closedir(d);
  }
  return n - 1;  // the directory stream's own
}

// GL objects alive in the current context: every name up to `range` that is one.
long gl_objects(unsigned range = 1 << 16) {
  long n = 0;
  for (GLuint name = 1; name <= range; ++name)
    n += glIsBuffer(name) + glIsTexture(name) + glIsFramebuffer(name) + glIsRenderbuffer(name) +
         glIsVertexArray(name) + glIsProgram(name) + glIsShader(name) + glIsQuery(name) +
         glIsSampler(name) + glIsProgramPipeline(name);
  return n;
}

// CPU seconds of the whole process (every thread: osao's and the rasterizer's), which a shared
// machine disturbs much less than wall time.
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (argc < 3) {
    if (rank == 0)
      std::fprintf(stderr,
                   "usage: load_bench PARTICLES FRAMES [--size W H] [--out DIR] [--check]\n");
    MPI_Finalize();
    return 2;
  }
  const long long per_rank = std::atoll(argv[1]);
  const int frames = std::atoi(argv[2]);
  int width = 1920, height = 1080;
  bool check = false;
  std::string out = (std::filesystem::temp_directory_path() / "osao-load-bench").string();
  for (int i = 3; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--size" && i + 2 < argc)
      width = std::atoi(argv[++i]), height = std::atoi(argv[++i]);
    else if (a == "--out" && i + 1 < argc)
      out = argv[++i];
    else if (a == "--check")
      check = true;
  }
  if (rank == 0) std::filesystem::remove_all(out);

  // A uniform liquid (number density 0.8442) in a cube; rank r holds the r-th slab in x.
  const double side = std::cbrt(double(per_rank) * size / 0.8442);
  std::mt19937_64 rng(7 + rank);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> xyz(3 * per_rank);
  std::vector<int32_t> type(per_rank);
  for (long long i = 0; i < per_rank; ++i) {
    xyz[3 * i] = side * (rank + u(rng)) / size;
    xyz[3 * i + 1] = side * u(rng), xyz[3 * i + 2] = side * u(rng);
    type[i] = 1 + int(i % 3);
  }
  osao_particles p{};
  p.count = size_t(per_rank);
  p.real = OSAO_FLOAT64;
  p.x = xyz.data(), p.y = xyz.data() + 1, p.z = xyz.data() + 2;
  p.position_stride = 24;
  p.type = type.data(), p.type_stride = 4;
  osao_box box{{0, 0, 0}, {side, side, side}, {1, 1, 1}};

  const std::string deck = "every 1 log none ao fragment view 60 30 zoom 1.7 size " +
                           std::to_string(width) + " " + std::to_string(height) + "\noutput " +
                           out + "/f.*.png\non_error abort\n";
  osao_context* c = nullptr;
  if (osao_initialize(nullptr, deck.c_str(), MPI_Comm_c2f(MPI_COMM_WORLD), &c) != OSAO_OK) {
    std::fprintf(stderr, "load_bench: %s\n", osao_last_error(nullptr));
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  if (rank == 0)
    std::printf(
        "load_bench: %d rank(s) x %lld particles, %dx%d, %d frames; VmRSS %ld MB after "
        "initialize\n%6s %9s %9s %9s %5s\n",
        size, per_rank, width, height, frames, status_kb("VmRSS:") / 1024, "frame", "seconds",
        "cpu s", "VmRSS MB", "fds");
  long fds_first = 0, gl_first = 0, rss_first = 0, rss_last = 0, rss_min = 1L << 40, rss_max = 0;
  double total = 0, first_seconds = 0;
  std::vector<double> cpu(frames);
  for (int f = 0; f < frames; ++f) {
    MPI_Barrier(MPI_COMM_WORLD);
    auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_seconds();
    if (osao_execute(c, f, 0.0, &p, &box) != OSAO_OK) {
      std::fprintf(stderr, "load_bench: rank %d: %s\n", rank, osao_last_error(c));
      MPI_Abort(MPI_COMM_WORLD, 1);
    }
    double seconds = seconds_since(t0);
    cpu[f] = cpu_seconds() - c0;
    MPI_Allreduce(MPI_IN_PLACE, &cpu[f], 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    MPI_Allreduce(MPI_IN_PLACE, &seconds, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    long rss = status_kb("VmRSS:");
    MPI_Allreduce(MPI_IN_PLACE, &rss, 1, MPI_LONG, MPI_MAX, MPI_COMM_WORLD);  // largest rank
    int fds = open_descriptors();
    if (f == 0) {
      fds_first = fds, gl_first = gl_objects(), rss_first = rss, first_seconds = seconds;
    } else {
      total += seconds;
      rss_min = std::min(rss_min, rss), rss_max = std::max(rss_max, rss);
    }
    rss_last = rss;
    if (rank == 0)
      std::printf("%6d %9.3f %9.3f %9.1f %5d\n", f, seconds, cpu[f], rss / 1024.0, fds);
  }
  long fds_last = open_descriptors(), gl_last = gl_objects();
  long hwm = status_kb("VmHWM:");
  MPI_Allreduce(MPI_IN_PLACE, &hwm, 1, MPI_LONG, MPI_MAX, MPI_COMM_WORLD);
  int grew = fds_last != fds_first || gl_last != gl_first;
  MPI_Allreduce(MPI_IN_PLACE, &grew, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (rank == 0) {
    std::printf(
        "load_bench: first frame %.3f s, then %.3f s a frame; VmRSS (largest rank) after frame "
        "0 %.1f MB, frames 1-%d between %.1f and %.1f MB, last %.1f MB; VmHWM %.1f MB\n",
        first_seconds, frames > 1 ? total / (frames - 1) : 0.0, rss_first / 1024.0, frames - 1,
        rss_min / 1024.0, rss_max / 1024.0, rss_last / 1024.0, hwm / 1024.0);
    // CPU time a frame early (after the first frame) and late: a growing cost shows here.
    const int window = std::max(1, (frames - 1) / 10);
    double early = 0, late = 0;
    for (int f = 1; f <= window && f < frames; ++f) early += cpu[f];
    for (int f = frames - window; f < frames; ++f) late += cpu[f];
    if (frames > 2 * window)
      std::printf(
          "load_bench: CPU s a frame (slowest rank), frames 1-%d %.4f, last %d %.4f "
          "(ratio %.3f)\n",
          window, early / window, window, late / window, late / early);
    std::printf("load_bench: rank 0 open descriptors %ld -> %ld, GL objects %ld -> %ld%s\n",
                fds_first, fds_last, gl_first, gl_last, grew ? " (GREW)" : "");
  }
  osao_finalize(c);
  MPI_Finalize();
  return check && grew ? 1 : 0;
}
