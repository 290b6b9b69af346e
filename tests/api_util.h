// Shared pieces of the tests that call the C API as a simulation does: particles as a
// simulation holds them, a context, what osao reported, and what a frame's files hold.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "osao/osao.h"
#include "test_util.h"  // pixels, particles_of

namespace osao::test {

namespace fs = std::filesystem;

// Particles as a simulation holds them: positions x[i][3] of doubles and 1-based types.
struct Atoms {
  std::vector<double> xyz;
  std::vector<int32_t> type;
  osao_box box{};
  osao_particles view() const { return particles_of(xyz, type); }
};

// What osao reported through the error callback (osao_set_error_callback(c, on_error, &r)).
struct Reported {
  int calls = 0;
  std::string last, all;
};

inline void on_error(osao_status, const char* message, void* user) {
  auto* r = static_cast<Reported*>(user);
  ++r->calls;
  r->last = message;
  r->all += r->last + "\n";
}

// 216 atoms of two types on a cubic lattice in a 6^3 box.
struct Lattice : Atoms {
  explicit Lattice(double shift = 0) {
    box = {{0, 0, 0}, {6, 6, 6}, {1, 1, 0}};
    for (int k = 0; k < 6; ++k)
      for (int j = 0; j < 6; ++j)
        for (int i = 0; i < 6; ++i) {
          for (double v : {0.5 + i + shift, 0.5 + j, 0.5 + k}) xyz.push_back(v);
          type.push_back(1 + (i + j + k) % 2);
        }
  }
};

// A context for `deck`, without MPI; a failure fails the test.
inline osao_context* start(const std::string& deck) {
  osao_context* c = nullptr;
  osao_status s = osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c);
  EXPECT_EQ(s, OSAO_OK) << osao_last_error(nullptr);
  return c;
}

// The working directory is `dir` while this lives, as a host's `cd` makes it (LAMMPS `shell
// cd`, Python os.chdir); the one before it again at its end, also when a test fails.
struct WorkingDirectory {
  fs::path before = fs::current_path();
  explicit WorkingDirectory(const fs::path& dir) { fs::current_path(dir); }
  ~WorkingDirectory() { fs::current_path(before); }
  void change(const fs::path& dir) { fs::current_path(dir); }
  WorkingDirectory(const WorkingDirectory&) = delete;
  WorkingDirectory& operator=(const WorkingDirectory&) = delete;
};

// The manifest of the one stream in `dir` (its only NAME.jsonl); a test failure if there are
// several.
inline std::filesystem::path manifest_of(const std::filesystem::path& dir) {
  std::filesystem::path found;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().extension() == ".jsonl") {
      EXPECT_TRUE(found.empty()) << "two manifests in " << dir << ": " << found << ", " << e.path();
      found = e.path();
    }
  return found.empty() ? dir / "no manifest" : found;
}

// The files the manifest lists, in order.
inline std::vector<std::string> manifest_files(const std::filesystem::path& dir) {
  std::vector<std::string> files;
  std::ifstream in(manifest_of(dir));
  std::string line;
  while (std::getline(in, line)) {
    auto a = line.find("\"file\":\"");
    if (a == std::string::npos) continue;
    a += 8;
    files.push_back(line.substr(a, line.find('"', a) - a));
  }
  return files;
}

}  // namespace osao::test
