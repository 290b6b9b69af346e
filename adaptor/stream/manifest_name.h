// The name of a stream's manifest, in a header of its own: osao-imd, which reaches libosao through
// its C API only, reads the manifest of its output too (the steps an earlier session wrote).
#pragma once

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace osao {

// The manifest of the stream of `pattern`, in its directory: the file name up to the `*`
// without the separator before it ("melt.*.png" -> "melt.jsonl"; "*.png" -> "frames.jsonl").
inline std::string manifest_name(const std::string& pattern) {
  const auto separator = [](char c) { return c == '.' || c == '_' || c == '-'; };
  const std::string name = std::filesystem::path(pattern).filename().string();
  const size_t star = std::min(name.find('*'), name.size());
  std::string stem = name.substr(0, star);
  while (!stem.empty() && separator(stem.back())) stem.pop_back();
  if (stem.empty() && star < name.size()) {  // "*.png", "*_run.png"
    stem = name.substr(star + 1);
    stem.erase(std::min(stem.rfind('.'), stem.size()));
    while (!stem.empty() && separator(stem.front())) stem.erase(0, 1);
  }
  return (stem.empty() ? "frames" : stem) + ".jsonl";
}

// The step of one of osao's own manifest lines ({"step":N,...}); false if it holds none.
inline bool manifest_line_step(const std::string& line, long long& step) {
  if (line.compare(0, 8, "{\"step\":") != 0) return false;
  char* end = nullptr;
  errno = 0;
  step = std::strtoll(line.c_str() + 8, &end, 10);
  return end != line.c_str() + 8 && errno != ERANGE;
}

}  // namespace osao
