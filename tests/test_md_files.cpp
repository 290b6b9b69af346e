// Tests for the GROMACS, PDB and DCD readers (adaptor/tools/md_files.h): files MDAnalysis writes
// read as MDAnalysis reads them back; DCD's flavours built byte by byte; what is malformed is a
// ParseError that names the file, the frame or line, and what was wrong.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tools/md_files.h"
#include "tools/particle_file.h"

namespace fs = std::filesystem;
using osao::ParseError;
using osao::ParticleFileReader;
using osao::ParticleFormat;
using osao::ParticleFrame;

namespace {

fs::path scratch() {
  static const fs::path dir = [] {
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    fs::path d = fs::temp_directory_path() / ("osao_md_test_" + std::to_string(stamp));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

std::string write_file(const std::string& name, const std::string& bytes) {
  const fs::path p = scratch() / name;
  std::ofstream(p, std::ios::binary) << bytes;
  return p.string();
}

std::vector<ParticleFrame> read_all(const std::string& path) {
  ParticleFileReader r(path);
  std::vector<ParticleFrame> frames;
  ParticleFrame f;
  while (r.next(f)) frames.push_back(f);
  return frames;
}

// The ParseError reading `path` raises; fails the test if there is none.
std::string error_of(const std::string& path) {
  try {
    read_all(path);
  } catch (const ParseError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ParseError for " << path;
  return "";
}

// The cell's lengths a, b, c and angles alpha, beta, gamma (degrees), from its corners.
std::array<double, 6> lengths_angles(const osao::Box& box) {
  double v[3][3];
  const auto o = box.corner(0);
  for (int k = 0; k < 3; ++k) {
    const auto c = box.corner(1 << k);
    for (int a = 0; a < 3; ++a) v[k][a] = c[a] - o[a];
  }
  auto dot = [&](int i, int j) {
    return v[i][0] * v[j][0] + v[i][1] * v[j][1] + v[i][2] * v[j][2];
  };
  const double a = std::sqrt(dot(0, 0)), b = std::sqrt(dot(1, 1)), c = std::sqrt(dot(2, 2));
  auto angle = [](double cosine) { return std::acos(cosine) * 180 / M_PI; };
  return {
      a, b, c, angle(dot(1, 2) / (b * c)), angle(dot(0, 2) / (a * c)), angle(dot(0, 1) / (a * b))};
}

// `path` read by osao against MDAnalysis's reading of it (NAME.expected; see write_md_files.py).
void expect_as_mdanalysis_reads(const std::string& path) {
  std::ifstream expected(path + ".expected");
  ASSERT_TRUE(expected) << path;
  const std::vector<ParticleFrame> frames = read_all(path);
  size_t k = 0;
  for (size_t n; expected >> n; ++k) {
    ASSERT_LT(k, frames.size()) << path << ": osao reads fewer frames";
    const ParticleFrame& f = frames[k];
    ASSERT_EQ(f.count(), n) << path << " frame " << k;
    double cell[6];
    for (double& c : cell) expected >> c;
    EXPECT_EQ(f.has_box, cell[0] > 0) << path << " frame " << k;
    if (f.has_box) {
      const auto got = lengths_angles(f.box);
      for (int c = 0; c < 6; ++c) EXPECT_NEAR(got[c], cell[c], 2e-3) << path << " cell " << c;
    }
    // MDAnalysis multiplies nm by 10 in float, osao in double: a float's rounding apart.
    for (size_t i = 0; i < 3 * n; ++i) {
      double x;
      expected >> x;
      ASSERT_NEAR(f.position[i], x, 1e-6 * std::max(1.0, std::abs(x)))
          << path << " frame " << k << " atom " << i / 3;
    }
  }
  EXPECT_EQ(k, frames.size()) << path;
}

}  // namespace

// Random frames written by MDAnalysis (python3-mdanalysis, which scripts/setup installs) read as
// MDAnalysis reads them: xtc's runs of small differences, trr, dcd, a triclinic cell, gro, pdb.
TEST(MdAnalysisFiles, ReadAsMdAnalysisReadsThem) {
  const fs::path dir = scratch() / "mdanalysis";
  fs::create_directories(dir);
  const std::string command = "/usr/bin/python3 " OSAO_MD_SCRIPT " " + dir.string();
  const int status = std::system(command.c_str());
  if (WIFEXITED(status) && WEXITSTATUS(status) == 3)
    GTEST_SKIP() << "MDAnalysis is missing: install python3-mdanalysis (scripts/setup does)";
  ASSERT_EQ(status, 0) << command;
  for (const char* name : {"water.xtc", "few.xtc", "water.trr", "few.trr", "water.dcd", "few.dcd",
                           "water.gro", "water.pdb"})
    expect_as_mdanalysis_reads((dir / name).string());
  EXPECT_EQ(osao::detect_particle_format((dir / "water.xtc").string()), ParticleFormat::xtc);
  EXPECT_EQ(osao::detect_particle_format((dir / "water.trr").string()), ParticleFormat::trr);
  EXPECT_EQ(osao::detect_particle_format((dir / "water.dcd").string()), ParticleFormat::dcd);
  EXPECT_EQ(osao::detect_particle_format((dir / "water.gro").string()), ParticleFormat::gro);
  EXPECT_EQ(osao::detect_particle_format((dir / "water.pdb").string()), ParticleFormat::pdb);
}
