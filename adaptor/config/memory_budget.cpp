#include "config/memory_budget.h"

#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <utility>

namespace osao {

namespace fs = std::filesystem;

double memory_available() {
  double least = 0;
  auto take = [&](double bytes) {
    if (bytes > 0 && (least == 0 || bytes < least)) least = bytes;
  };
  std::ifstream meminfo("/proc/meminfo");
  for (std::string key; meminfo >> key;) {
    double kib = 0;
    meminfo >> kib;
    if (key == "MemAvailable:") take(kib * 1024);
    meminfo.ignore(1 << 10, '\n');
  }
  // The limits less what the process already holds (llvmpipe's threads and code count).
  double vm_size = 0, vm_data = 0;
  std::ifstream status("/proc/self/status");
  for (std::string key; status >> key;) {
    double kib = 0;
    if (key == "VmSize:" && status >> kib) vm_size = kib * 1024;
    if (key == "VmData:" && status >> kib) vm_data = kib * 1024;
    status.ignore(1 << 10, '\n');
  }
  for (const auto& [which, held] :
       {std::pair{RLIMIT_AS, vm_size}, std::pair{RLIMIT_DATA, vm_data}}) {
    rlimit r{};
    if (getrlimit(which, &r) == 0 && r.rlim_cur != RLIM_INFINITY)
      take(std::max(double(r.rlim_cur) - held, 1.0));
  }
  // The process's memory cgroup and those above it: v2 (memory.max, memory.current) and v1
  // (memory.limit_in_bytes, memory.usage_in_bytes).
  std::ifstream groups("/proc/self/cgroup");
  for (std::string line; std::getline(groups, line);) {
    const size_t a = line.find(':'), b = line.find(':', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    const std::string controllers = line.substr(a + 1, b - a - 1);
    const bool v2 = controllers.empty(), v1 = controllers.find("memory") != std::string::npos;
    if (!v1 && !v2) continue;
    fs::path dir = fs::path(v2 ? "/sys/fs/cgroup" : "/sys/fs/cgroup/memory") /
                   fs::path(line.substr(b + 1)).relative_path();
    for (int up = 0; up < 64; ++up, dir = dir.parent_path()) {
      std::ifstream max(dir / (v2 ? "memory.max" : "memory.limit_in_bytes"));
      std::ifstream current(dir / (v2 ? "memory.current" : "memory.usage_in_bytes"));
      double limit = 0, used = 0;
      if (max >> limit && current >> used && limit < 1e18) take(std::max(limit - used, 1.0));
      if (dir == dir.root_path() || dir.filename() == "cgroup" || dir.filename() == "memory") break;
    }
  }
  return least;
}

std::string memory_problem(const Settings& s, size_t views, int queue) {
  const double pixels = double(s.width) * s.height;
  const double per_picture = pixels * (4 + (s.depth_channel ? 4 : 0) + (s.ambient_channel ? 4 : 0));
  const double drawn = pixels * s.samples;  // supersampled: the renderer's and the composite's
  // Each picture in flight, and its encoded bytes (PNG level 0 is as large as the pixels).
  const int frames = std::max(queue, 0) + 1;
  const double in_flight = double(frames) * double(views) * 2 * per_picture;
  const double renderer = drawn * 32 + (s.samples > 1 ? drawn * 12 : 0);  // and the drawn picture
  const double need = in_flight + renderer, have = memory_available();
  if (have <= 0 || need <= 0.8 * have) return "";
  auto gib = [](double b) {
    char text[32];
    std::snprintf(text, sizeof text, "%.1f GiB", b / (1 << 30));
    return std::string(text);
  };
  const std::string size = "size " + std::to_string(s.width) + " " + std::to_string(s.height);
  const std::string have_text =
      "; this process has " + gib(have) + " (the machine's free memory and its limits): lower ";
  if (queue < 0)
    return size + " with samples " + std::to_string(s.samples) + " holds about " + gib(need) +
           " while a picture is drawn" + have_text + "size or samples";
  return size + " with " + std::to_string(views) + " view" + (views > 1 ? "s" : "") +
         " and queue " + std::to_string(queue) + " holds about " + gib(need) + " of pictures (" +
         std::to_string(frames) + (frames > 1 ? " frames" : " frame") + " in flight)" + have_text +
         "size, samples, views or queue";
}

}  // namespace osao
