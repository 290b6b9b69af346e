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
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "particle_frames.h"
#include "tools/gro_pdb.h"
#include "tools/md_files.h"
#include "tools/particle_file.h"

namespace fs = std::filesystem;
using osao::ParseError;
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

// The same, without MDAnalysis: small files it wrote, and what it read back from them, committed
// in tests/md (the first frames of the fuzzer's seeds).
TEST(MdAnalysisFiles, CommittedFixturesReadAsMdAnalysisReadThem) {
  for (const char* name : {"water.xtc", "water.trr", "water.dcd", "water.gro", "water.pdb"})
    expect_as_mdanalysis_reads(std::string(OSAO_MD_FIXTURES "/") + name);
}

namespace {

// Bytes of a binary file, big- or little-endian.
struct Bytes {
  bool big_endian;
  std::string s;
  Bytes& u32(uint32_t v) {
    for (int k = 0; k < 4; ++k) s += char(big_endian ? v >> (24 - 8 * k) : v >> (8 * k));
    return *this;
  }
  Bytes& f32(float f) {
    uint32_t u;
    std::memcpy(&u, &f, 4);
    return u32(u);
  }
  Bytes& f64(double d) {
    uint64_t u;
    std::memcpy(&u, &d, 8);
    const uint32_t hi = uint32_t(u >> 32), lo = uint32_t(u);
    return big_endian ? u32(hi).u32(lo) : u32(lo).u32(hi);
  }
  Bytes& text(const std::string& t) { return s += t, *this; }
  // A Fortran record: its length, the bytes, the length again.
  Bytes& record(const Bytes& body) {
    return u32(uint32_t(body.s.size())).text(body.s).u32(uint32_t(body.s.size()));
  }
};

struct DcdFlavour {
  bool big_endian = false, charmm = true, cell = true, cosines = false;
  bool fixed = false;  // atom 0 fixed: after the first frame, records of atom 1 alone
};

// A DCD file of `frames` frames of 2 atoms: atom i at (i + f, 2 i, -f); cell 30 40 50, 90 90 120.
std::string dcd(const DcdFlavour& v, int frames) {
  Bytes h{v.big_endian, ""};
  h.text("CORD").u32(uint32_t(frames)).u32(100).u32(10);  // frames, first step, interval
  for (int k = 3; k < 8; ++k) h.u32(0);
  h.u32(v.fixed ? 1 : 0);
  if (v.charmm)
    h.f32(0.002f).u32(v.cell ? 1 : 0);
  else
    h.f64(0.002);  // X-PLOR: the time step as a double, no cell flag
  for (int k = 11; k < 19; ++k) h.u32(0);
  h.u32(v.charmm ? 24 : 0);  // CHARMM's version
  Bytes out{v.big_endian, ""};
  out.record(h);
  Bytes title{v.big_endian, ""};
  title.u32(1).text(std::string(80, ' ').replace(0, 9, "osao test"));
  out.record(title).record(Bytes{v.big_endian, ""}.u32(2));
  if (v.fixed) out.record(Bytes{v.big_endian, ""}.u32(2));  // the free atoms, 1-based
  for (int f = 0; f < frames; ++f) {
    if (v.charmm && v.cell) {
      Bytes c{v.big_endian, ""};
      const double gamma = v.cosines ? std::cos(120 * M_PI / 180) : 120, right = v.cosines ? 0 : 90;
      c.f64(30).f64(gamma).f64(40).f64(right).f64(right).f64(50);
      out.record(c);
    }
    for (int a = 0; a < 3; ++a) {
      Bytes r{v.big_endian, ""};
      for (int i = v.fixed && f > 0 ? 1 : 0; i < 2; ++i)
        r.f32(a == 0 ? float(i + f) : a == 1 ? float(2 * i) : float(-f));
      out.record(r);
    }
  }
  return out.s;
}

}  // namespace

// Both byte orders, CHARMM with a cell in degrees (NAMD) or cosines (CHARMM), and X-PLOR's
// flavour without one: the same positions, steps first + k interval.
TEST(Dcd, FlavoursReadAlike) {
  int k = 0;
  for (DcdFlavour v :
       {DcdFlavour{false, true, true, false}, DcdFlavour{true, true, true, true},
        DcdFlavour{true, false, false, false}, DcdFlavour{false, true, false, false}}) {
    const std::string path = write_file("flavour" + std::to_string(k++) + ".dcd", dcd(v, 3));
    EXPECT_EQ(osao::detect_particle_format(path), ParticleFormat::dcd);
    const auto frames = read_all(path);
    ASSERT_EQ(frames.size(), 3u) << path;
    for (int f = 0; f < 3; ++f) {
      EXPECT_EQ(frames[f].step, 100 + 10 * f);
      ASSERT_EQ(frames[f].count(), 2u);
      EXPECT_EQ(frames[f].position[3], 1 + f);  // atom 1's x
      EXPECT_EQ(frames[f].position[4], 2);
      EXPECT_EQ(frames[f].position[5], -f);
      EXPECT_EQ(frames[f].has_box, v.cell && v.charmm) << path;
    }
    if (!frames[0].has_box) continue;
    const auto cell = lengths_angles(frames[0].box);
    const double expected[6] = {30, 40, 50, 90, 90, 120};
    for (int c = 0; c < 6; ++c) EXPECT_NEAR(cell[c], expected[c], 1e-9) << path << " " << c;
  }
}

// A frame's time is its step times the header's time step, in AKMA units as CHARMM, NAMD and
// OpenMM write it: ps, as MDAnalysis reads it (0.004 ps for OpenMM's 2 fs frames of step 2);
// LAMMPS's dump dcd writes the run's own. It was NaN: {time} drawn '?'.
TEST(Dcd, TheTimeIsTheStepTimesTheHeadersTimeStep) {
  constexpr double kPsPerAkma = 0.0488882129;
  for (DcdFlavour v : {DcdFlavour{false, true, true, false}, DcdFlavour{true, false, false}}) {
    const auto frames = read_all(write_file("time.dcd", dcd(v, 2)));
    ASSERT_EQ(frames.size(), 2u);
    const double delta = v.charmm ? double(0.002f) : 0.002;
    EXPECT_NEAR(frames[0].time, 100 * delta * kPsPerAkma, 1e-12);
    EXPECT_NEAR(frames[1].time, 110 * delta * kPsPerAkma, 1e-12);
  }
  std::string lammps = dcd(DcdFlavour{}, 1);
  lammps.replace(lammps.find("osao test"), 9, "LAMMPS 29");
  const auto frames = read_all(write_file("lammps.dcd", lammps));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_NEAR(frames[0].time, 100 * double(0.002f), 1e-12);
}

// With fixed atoms, frames after the first hold the free ones alone.
TEST(Dcd, FixedAtomsStayWhereTheFirstFramePutThem) {
  for (bool big_endian : {false, true}) {
    const auto frames =
        read_all(write_file("fixed.dcd", dcd(DcdFlavour{big_endian, true, true, false, true}, 3)));
    ASSERT_EQ(frames.size(), 3u);
    for (int f = 0; f < 3; ++f) {
      ASSERT_EQ(frames[f].count(), 2u);
      EXPECT_EQ(frames[f].position[0], 0);  // atom 0, fixed where frame 0 put it
      EXPECT_EQ(frames[f].position[2], 0);
      EXPECT_EQ(frames[f].position[3], 1 + f);  // atom 1, free
      EXPECT_EQ(frames[f].position[5], -f);
    }
  }
}

TEST(Dcd, MalformedFilesNameTheFrameAndWhat) {
  const std::string whole = dcd(DcdFlavour{}, 2);
  // Cut inside the second frame's z record.
  std::string e = error_of(write_file("cut.dcd", whole.substr(0, whole.size() - 6)));
  EXPECT_NE(e.find("cut.dcd: frame 2"), std::string::npos) << e;
  EXPECT_NE(e.find("ends inside the record of z"), std::string::npos) << e;
  // A record that says another length than 4 bytes per atom.
  std::string bad = whole;
  Bytes eight{false, ""};
  eight.u32(8);
  const size_t marker = whole.find(eight.s, 200);  // an x, y or z record of 2 atoms
  ASSERT_NE(marker, std::string::npos);
  bad.replace(marker, 4, Bytes{false, ""}.u32(4000).s);
  e = error_of(write_file("length.dcd", bad));
  EXPECT_NE(e.find("has 4000 bytes, expected 8"), std::string::npos) << e;
  // 64-bit record lengths: told, not misread.
  bad = whole;
  bad.insert(4, std::string(4, '\0'));
  e = error_of(write_file("long.dcd", bad));
  EXPECT_NE(e.find("64-bit record lengths"), std::string::npos) << e;
  // A free atom that is not one of the file's.
  bad = dcd(DcdFlavour{false, true, true, false, true}, 1);
  bad.replace(bad.rfind(Bytes{false, ""}.u32(4).u32(2).u32(4).s) + 4, 4, Bytes{false, ""}.u32(3).s);
  e = error_of(write_file("free.dcd", bad));
  EXPECT_NE(e.find("free.dcd: header (byte "), std::string::npos) << e;
  EXPECT_NE(e.find("a free atom's index 3 outside 1..2"), std::string::npos) << e;
  // A hostile atom count: refused when its records are not there, nothing allocated for it.
  bad = dcd(DcdFlavour{}, 0);
  bad.replace(bad.size() - 8, 4, Bytes{false, ""}.u32(0x7fffffff).s);
  bad += Bytes{false, ""}.u32(48).s;
  e = error_of(write_file("huge.dcd", bad));
  EXPECT_NE(e.find("frame 1"), std::string::npos) << e;
  bad = dcd(DcdFlavour{false, true, false, false}, 0);  // no cell: the x record comes first
  bad.replace(bad.size() - 8, 4, Bytes{false, ""}.u32(0x7fffffff).s);
  bad += Bytes{false, ""}.u32(8).s;
  e = error_of(write_file("huge_no_cell.dcd", bad));
  EXPECT_NE(e.find("the record of x has 8 bytes, expected 8589934588"), std::string::npos) << e;
}

TEST(Gro, ElementsAsTypesNmAsAngstromAndTheTriclinicBox) {
  const std::string gro =
      "water and an ion, t= 0.0\n"
      "    4\n"
      "    1SOL     OW    1   0.126   1.624   1.679\n"
      "    1SOL    HW1    2   0.190   1.661   1.747\n"
      "    2NA      NA    3   1.000   2.000   3.000\n"
      "    3LIG     C1    4  -0.500   0.000   0.250\n"
      "   3.0   4.0   5.0   0.0   0.0   1.0   0.0   0.5   0.25\n"
      "frame 2\n"
      "1\n"
      "    1SOL     CA    1   0.100   0.200   0.300\n"
      "   3.0   4.0   5.0\n";
  const std::string path = write_file("w.gro", gro);
  EXPECT_EQ(osao::detect_particle_format(path), ParticleFormat::gro);
  const auto frames = read_all(path);
  ASSERT_EQ(frames.size(), 2u);
  const ParticleFrame& f = frames[0];
  ASSERT_EQ(f.count(), 4u);
  EXPECT_EQ(f.type, (std::vector<int32_t>{1, 2, 3, 4}));
  EXPECT_EQ(f.type_names, (std::vector<std::string>{"O", "H", "Na", "C"}));
  EXPECT_NEAR(f.position[0], 1.26, 1e-12);
  EXPECT_NEAR(f.position[9], -5, 1e-12);
  ASSERT_TRUE(f.has_box);
  EXPECT_EQ(f.box.tilt, (std::array<double, 3>{10, 5, 2.5}));  // xy = b(x), xz = c(x), yz = c(y)
  EXPECT_EQ(frames[1].type, (std::vector<int32_t>{4}));        // "CA" outside residue CA: carbon
  EXPECT_FALSE(frames[1].box.triclinic());
}

// Ions by the names force fields give them, where the residue is the ion's (or holds ions or
// the metal): CHARMM's SOD, POT, CLA, CAL were read as S, P, C, C, and heme's FE as F in a .gro
// and in a PDB's ATOM records. The same letters in a protein are its atoms: CA is carbon alpha,
// SER's HG a hydrogen, ARG's NE a nitrogen, heme's NA a nitrogen.
TEST(Gro, IonsAndMetalsByTheirForceFieldNamesNotProteinAtoms) {
  using osao::element_of_atom;
  const std::pair<const char*, const char*> ions[] = {
      {"SOD", "SOD"}, {"POT", "POT"}, {"CLA", "CLA"}, {"CAL", "CAL"}, {"MG", "MG"}, {"ZN", "ZN2"},
      {"FE", "HEM"},  {"FE", "HEME"}, {"NA", "NA"},   {"CL", "CL"},   {"K", "K"},   {"Na+", "Na+"},
      {"Cl-", "Cl-"}, {"CA", "ION"},  {"CA", "CAL"},  {"MG", "CLA"}};
  const char* elements[] = {"Na", "K",  "Cl", "Ca", "Mg", "Zn", "Fe", "Fe",
                            "Na", "Cl", "K",  "Na", "Cl", "Ca", "Ca", "Mg"};
  for (size_t k = 0; k < std::size(ions); ++k)
    EXPECT_EQ(element_of_atom(ions[k].first, ions[k].second), elements[k])
        << ions[k].first << " in " << ions[k].second;
  const std::pair<const char*, const char*> atoms[] = {
      {"CA", "ALA"}, {"HG", "SER"}, {"HG", "CYS"},  {"NE", "ARG"}, {"ND1", "HIS"},
      {"CD", "GLU"}, {"NA", "HEM"}, {"CL1", "LIG"}, {"C1'", "DA"}, {"OP1", "DA"}};
  const char* protein[] = {"C", "H", "H", "N", "N", "C", "N", "C", "C", "O"};
  for (size_t k = 0; k < std::size(atoms); ++k)
    EXPECT_EQ(element_of_atom(atoms[k].first, atoms[k].second), protein[k])
        << atoms[k].first << " in " << atoms[k].second;

  const auto gro =
      read_all(write_file("ions.gro",
                          "ions\n    5\n    1SOD    SOD    1   0.100   0.100   0.100\n"
                          "    2CLA    CLA    2   0.500   0.100   0.100\n"
                          "    3HEM     FE    3   0.100   0.900   0.100\n"
                          "    4CAL    CAL    4   0.900   0.900   0.100\n"
                          "    5ALA     CA    5   0.100   0.100   0.500\n   1.0   1.0   1.0\n"));
  ASSERT_EQ(gro.size(), 1u);
  EXPECT_EQ(gro[0].type_names, (std::vector<std::string>{"Na", "Cl", "Fe", "Ca", "C"}));
  const std::string tail = "       1.000   1.000   1.000  1.00  0.00\n";
  const auto pdb = read_all(write_file("ions.pdb", "ATOM      1 POT  POT I   1" + tail +
                                                       "ATOM      2 FE   HEMEA   2" + tail +
                                                       "ATOM      3  CA  ALA A   3" + tail));
  ASSERT_EQ(pdb.size(), 1u);
  EXPECT_EQ(pdb[0].type_names, (std::vector<std::string>{"K", "Fe", "C"}));
}

// GROMACS's titles give each frame's time (ps) and step ("t= 10.00000 step= 5000"); a step
// that does not rise (a converter's step= 0 on every frame) takes the one after the last, so
// that no frame replaces an earlier one's picture. Both were ignored: steps 0, 1, 2, no time.
TEST(Gro, TheTitlesTimeAndStepAreTheFrames) {
  const std::string atom =
      "    1\n    1SOL     OW    1   0.126   1.624   1.679\n   1.0   1.0   1.0\n";
  const auto frames = read_all(write_file(
      "steps.gro", "Protein in water t=   0.00000 step= 0\n" + atom +
                       "Protein in water t=  10.00000 step= 5000\n" + atom +
                       "Protein in water t=  20.00000 step= 0\n" + atom + "at=5 no step\n" + atom));
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames[0].step, 0);
  EXPECT_EQ(frames[0].time, 0.0);
  EXPECT_EQ(frames[1].step, 5000);
  EXPECT_EQ(frames[1].time, 10.0);
  EXPECT_EQ(frames[2].step, 5001);  // step= 0 again
  EXPECT_EQ(frames[2].time, 20.0);
  EXPECT_EQ(frames[3].step, 5002);          // none given
  EXPECT_TRUE(std::isnan(frames[3].time));  // "at=5" is no t=
}

// Blank lines after the last box line (an editor's, `cat a.gro b.gro` of files that end so)
// are no frame: two or more of them were read as a title and a blank atom count.
TEST(Gro, BlankLinesAtTheEndAreNoFrame) {
  const std::string one =
      "t\n    1\n    1SOL     OW    1   0.126   1.624   1.679\n   1.0   1.0   1.0\n";
  for (const char* tail : {"\n", "\n\n", "\n  \n\n\n", "\r\n\r\n"}) {
    const auto frames = read_all(write_file("tail.gro", one + tail));
    EXPECT_EQ(frames.size(), 1u) << std::strlen(tail) << " bytes after the frame";
  }
  // A blank title before a frame is still a title.
  EXPECT_EQ(read_all(write_file("blank_title.gro", one + "\n" + one.substr(2))).size(), 2u);
}

TEST(Gro, MalformedLinesAreNamed) {
  const std::string head = "t\n    2\n    1SOL     OW    1   0.126   1.624   1.679\n";
  std::string e = error_of(write_file("short.gro", head));
  EXPECT_NE(e.find("short.gro:3: expected 2 atom lines, file ends after 1"), std::string::npos)
      << e;
  e = error_of(write_file("x.gro", head + "    1SOL     OW    1   0.126   1.6x4   1.679\n1 1 1\n"));
  EXPECT_NE(e.find("x.gro:4: expected a number for y in columns 29-36, got '1.6x4'"),
            std::string::npos)
      << e;
  e = error_of(write_file("box.gro", head + head.substr(10, 44) + "\n1 1\n"));
  EXPECT_NE(e.find("box.gro:5: expected a box line of 3 or 9 numbers"), std::string::npos) << e;
  e = error_of(write_file("count.gro", "t\n 99999999999\n"));
  EXPECT_NE(e.find("count.gro:2: expected an atom count"), std::string::npos) << e;
}

// Without an element column, a hetero atom's name from column 13 is a two-letter element (the
// PDB's rule); from column 14 it is one letter, as are standard residues' names and hydrogens'.
TEST(Pdb, AHeteroAtomsNameFromColumn13IsATwoLetterElement) {
  const std::string tail = "       1.000   2.000   3.000  1.00  0.00\n";
  const std::string pdb = "HETATM    1 FE   HEM A   1" + tail +  // iron
                          "HETATM    2  CA  LIG A   1" + tail +  // a carbon
                          "HETATM    3 HG21 LIG A   1" + tail +  // a hydrogen
                          "HETATM    4 CL1  LIG A   1" + tail +  // chlorine
                          "ATOM      5 CD1  LEU A   2" + tail;   // a carbon, written from 13
  const auto frames = read_all(write_file("het.pdb", pdb));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].type_names, (std::vector<std::string>{"Fe", "C", "H", "Cl"}));
  EXPECT_EQ(frames[0].type, (std::vector<int32_t>{1, 2, 3, 4, 2}));
}

// CONECT records are the bonds (they were ignored: "has no bonds"), each once however often it
// is written, by the serials as written (hexadecimal past 99999 too); of an atom's alternate
// locations the first is drawn (both were, one inside the other), said once, as are CONECT
// serials that name no atom or more than one. Records after a model's ENDMDL are its.
TEST(Pdb, ConectRecordsAreBondsAndTheFirstAlternateLocationIsKept) {
  const std::string tail = "       1.000   2.000   3.000  1.00  0.00           C\n";
  const std::string atoms = "HETATM    1  C1  LIG A   1" + tail + "HETATM    2  C2  LIG A   1" +
                            tail + "HETATM    3  O1  LIG A   1" + tail +
                            "ATOM      4  CA AALA B   3" + tail + "ATOM      5  CA BALA B   3" +
                            tail + "ATOM  A0000  CB  ALA B   3" + tail;
  const std::string conect =
      "CONECT    1    2\nCONECT    2    1    3    3\nCONECT    3    2\n"
      "CONECT    4A0000\nCONECT    5A0000\nCONECT    1   99\n";
  const auto frames = read_all(write_file("conect.pdb", atoms + conect + "END\n"));
  ASSERT_EQ(frames.size(), 1u);
  const ParticleFrame& f = frames[0];
  ASSERT_EQ(f.count(), 5u);  // CA B left out
  EXPECT_EQ(f.position[9], 1);
  EXPECT_EQ(f.bonds, (std::vector<int32_t>{0, 1, 1, 2, 3, 4}));
  EXPECT_EQ(f.bond_type, (std::vector<int32_t>{1, 1, 1}));
  ASSERT_EQ(f.notes.size(), 2u);
  EXPECT_NE(f.notes[0].find("1 atom record is an alternate location"), std::string::npos)
      << f.notes[0];
  EXPECT_NE(f.notes[1].find("1 CONECT bond names an atom serial that no ATOM or HETATM"),
            std::string::npos)
      << f.notes[1];

  // Two models, CONECT after the first's ENDMDL: both have the bonds; serials written twice
  // (*****) name no atom.
  const std::string model = "MODEL        1\n" + atoms + "ENDMDL\n";
  const auto two = read_all(write_file("conect2.pdb", model + conect + model + "END\n"));
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0].bonds, f.bonds);
  EXPECT_EQ(two[1].bonds, f.bonds);
  EXPECT_EQ(two[1].notes.size(), 0u);  // said once
  const auto stars = read_all(write_file("stars.pdb", "ATOM  *****  C1  LIG A   1" + tail +
                                                          "ATOM  *****  C2  LIG A   1" + tail +
                                                          "CONECT*****    1\nEND\n"));
  ASSERT_EQ(stars.size(), 1u);
  EXPECT_TRUE(stars[0].bonds.empty());
  ASSERT_EQ(stars[0].notes.size(), 1u);
  EXPECT_NE(stars[0].notes[0].find("more than one atom record"), std::string::npos);
}

TEST(Pdb, ModelsAreFramesWithTheCrystalCell) {
  const std::string atom1 =
      "ATOM      1  OW  SOL X   1       1.000   2.000   3.000  1.00  0.00           O\n";
  const std::string atom2 = "HETATM    2 FE   HEM A   2      -1.500   0.000  10.250  1.00  0.00\n";
  const std::string pdb =
      "REMARK  written by hand\n"
      "CRYST1   30.000   40.000   50.000  90.00  90.00 120.00 P 1           1\n"
      "MODEL        5\n" +
      atom1 + atom2 + "ENDMDL\nMODEL        6\n" + atom2 + atom1 + "ENDMDL\nEND\n";
  const std::string path = write_file("m.pdb", pdb);
  EXPECT_EQ(osao::detect_particle_format(path), ParticleFormat::pdb);
  const auto frames = read_all(path);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].step, 5);
  EXPECT_EQ(frames[1].step, 6);
  // Heme's iron by the PDB's rule: a hetero atom's name from column 13 is a two-letter element
  // (it was read as F, fluorine).
  EXPECT_EQ(frames[0].type_names, (std::vector<std::string>{"O", "Fe"}));
  EXPECT_EQ(frames[1].type, (std::vector<int32_t>{2, 1}));
  EXPECT_EQ(frames[0].position[2], 3);
  EXPECT_EQ(frames[0].position[3], -1.5);
  EXPECT_EQ(frames[0].position[5], 10.25);
  const auto cell = lengths_angles(frames[0].box);
  const double expected[6] = {30, 40, 50, 90, 90, 120};
  for (int c = 0; c < 6; ++c) EXPECT_NEAR(cell[c], expected[c], 1e-9) << c;
  const std::string e = error_of(write_file("bad.pdb", "CRYST1   30.000\n" + atom1));
  EXPECT_NE(e.find("bad.pdb:1: expected CRYST1 a b c alpha beta gamma"), std::string::npos) << e;
}

namespace {

// An xtc frame of `n` atoms at 0, 0.1, ... nm on x, coded at precision 1000: the header, then
// the coordinates as a small file MDAnalysis writes them would hold them.
std::string xtc_frame_header(uint32_t n, uint32_t step, float time = 0) {
  Bytes b{true, ""};
  b.u32(1995).u32(n).u32(step).f32(time);
  for (int k = 0; k < 9; ++k) b.f32(k % 4 == 0 ? 3.0f : 0.0f);
  return b.u32(n).s;
}

}  // namespace

TEST(Xtc, MalformedFramesAreRefusedNotShortened) {
  // Up to 9 atoms an xtc holds plain floats.
  Bytes few{true, xtc_frame_header(2, 7, 2.5f)};
  few.f32(0.1f).f32(0.2f).f32(0.3f).f32(1).f32(2).f32(3);
  const auto frames = read_all(write_file("few.xtc", few.s + few.s));
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].step, 7);
  EXPECT_EQ(frames[0].time, 2.5);                 // ps, for `label "{time}"`
  EXPECT_NEAR(frames[0].position[1], 2.0, 1e-6);  // 0.2 nm
  EXPECT_NEAR(frames[0].box.hi[0], 30, 1e-12);
  std::string e = error_of(write_file("cut.xtc", few.s + few.s.substr(0, 60)));
  EXPECT_NE(e.find("cut.xtc: frame 2 (byte "), std::string::npos) << e;
  EXPECT_NE(e.find("the file ends inside the coordinates"), std::string::npos) << e;
  e = error_of(write_file("magic.xtc", few.s + "not an xtc frame at all, 40 bytes long..."));
  EXPECT_NE(e.find("frame 2"), std::string::npos) << e;
  EXPECT_NE(e.find("expected an xtc frame (magic number 1995)"), std::string::npos) << e;
  // 2^31 - 1 atoms claimed in 8 compressed bytes: refused before anything is allocated.
  Bytes huge{true, xtc_frame_header(0x7fffffff, 0)};
  huge.f32(1000).u32(0).u32(0).u32(0).u32(10).u32(10).u32(10).u32(9).u32(8).u32(0).u32(0);
  e = error_of(write_file("huge.xtc", huge.s));
  EXPECT_NE(e.find("more atoms than the frame's bytes can hold"), std::string::npos) << e;
  // 10 atoms whose bits end early.
  Bytes cut{true, xtc_frame_header(10, 0)};
  cut.f32(1000).u32(0).u32(0).u32(0).u32(10).u32(10).u32(10).u32(9).u32(4).u32(0);
  e = error_of(write_file("bits.xtc", cut.s));
  EXPECT_NE(e.find("the bits end inside"), std::string::npos) << e;
}

TEST(Trr, HostileSizesAreRefused) {
  auto trr = [](uint32_t atoms, uint32_t x_size) {
    Bytes b{true, ""};
    b.u32(1993).u32(13).u32(12).text("GMX_trn_file");
    for (uint32_t v : {0u, 0u, 36u, 0u, 0u, 0u, 0u, x_size, 0u, 0u, atoms, 0u, 0u}) b.u32(v);
    b.f32(0).f32(0);
    for (int k = 0; k < 9; ++k) b.f32(1);
    return b.s;
  };
  // 178,956,970 atoms of 12 bytes in a file of 128 bytes: its end is met, nothing allocated for
  // them.
  std::string e = error_of(write_file("huge.trr", trr(178956970, 0x7ffffff8)));
  EXPECT_NE(e.find("huge.trr: frame 1"), std::string::npos) << e;
  EXPECT_NE(e.find("the file ends inside the positions"), std::string::npos) << e;
  e = error_of(write_file("size.trr", trr(2, 36 * 8)));
  EXPECT_NE(e.find("of another size than 3 per atom"), std::string::npos) << e;
}

// Reals in doubles (GROMACS's double build) in a frame without a box: the first of positions,
// velocities and forces that is there says which, as GROMACS reads them. A frame of velocities
// alone was taken as floats and refused ("of another size than 3 per atom").
TEST(Trr, DoublesAreToldByTheVelocitiesWhereAFrameHasNoBoxOrPositions) {
  auto frame = [](uint32_t step, bool positions) {
    const uint32_t n = 2, size = 3 * n * 8;
    Bytes b{true, ""};
    b.u32(1993).u32(13).u32(12).text("GMX_trn_file");
    for (uint32_t v : {0u, 0u, 0u, 0u, 0u, 0u, 0u, positions ? size : 0u, size, 0u, n, step, 0u})
      b.u32(v);
    b.f64(0.5 * step).f64(0);
    for (int k = 0; k < (positions ? 12 : 6); ++k) b.f64(0.25 * k);  // x (where there), v
    return b.s;
  };
  const auto frames =
      read_all(write_file("doubles.trr", frame(0, true) + frame(10, false) + frame(20, true)));
  ASSERT_EQ(frames.size(), 2u);  // the frame of velocities alone is no picture
  EXPECT_EQ(frames[1].step, 20);
  EXPECT_EQ(frames[1].time, 10);
  EXPECT_NEAR(frames[1].position[5], 12.5, 1e-12);  // 1.25 nm
}

// osao-imd's --topology: a .gro or PDB file's first frame as a data file's atoms.
TEST(Topology, GroAndPdbAsTheAtomsOfADataFile) {
  const std::string gro =
      write_file("top.gro",
                 "t\n    2\n    1SOL     OW    1   0.100   0.200   0.300\n"
                 "    1SOL    HW1    2   0.200   0.200   0.300\n   2.0   2.0   2.0\n");
  std::vector<std::string> names;
  const osao::LammpsData d = osao::read_topology_file(gro, &names);
  EXPECT_EQ(d.id, (std::vector<int64_t>{1, 2}));
  EXPECT_EQ(d.type, (std::vector<int32_t>{1, 2}));
  EXPECT_EQ(names, (std::vector<std::string>{"O", "H"}));
  EXPECT_TRUE(d.has_box);
  EXPECT_EQ(d.hi, (std::array<double, 3>{20, 20, 20}));
  EXPECT_NEAR(d.x[3], 2, 1e-12);
  const std::string pdb = write_file(
      "top.pdb",
      "ATOM      1  C   LIG X   1       1.000   2.000   3.000  1.00  0.00           C\n");
  EXPECT_EQ(osao::read_topology_file(pdb, nullptr).type, (std::vector<int32_t>{1}));
  // Open Babel's first records (COMPND, AUTHOR), which osao-render takes: it was read as a
  // LAMMPS data file and refused.
  const std::string babel = write_file(
      "babel.pdb",
      "COMPND    UNNAMED\nAUTHOR    GENERATED BY OPEN BABEL 3.1.0\n"
      "HETATM    1  C   UNL     1       0.000   0.000   0.000  1.00  0.00           C  \n"
      "HETATM    2  O   UNL     1       1.200   0.000   0.000  1.00  0.00           O  \n"
      "CONECT    1    2\nEND\n");
  std::vector<std::string> babel_names;
  EXPECT_EQ(osao::read_topology_file(babel, &babel_names).type, (std::vector<int32_t>{1, 2}));
  EXPECT_EQ(babel_names, (std::vector<std::string>{"C", "O"}));
  EXPECT_THROW(osao::read_topology_file(write_file("bad.gro", "t\n 3\n"), nullptr),
               osao::DataFileError);
}

namespace {

std::string file_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// One water molecule, 1 nm box.
const char* const kWaterGro =
    "t\n    3\n    1SOL     OW    1   0.100   0.100   0.100\n"
    "    1SOL    HW1    2   0.196   0.100   0.100\n"
    "    1SOL    HW2    3   0.076   0.193   0.100\n   1.0   1.0   1.0\n";

}  // namespace

// A trajectory and a topology of another atom count: refused before anything is written.
TEST(Topology, OsaoRenderRefusesAnotherAtomCountAndWritesNothing) {
  const fs::path dir = scratch() / "render";
  fs::create_directories(dir);
  const std::string top = write_file("three.gro", kWaterGro);
  Bytes few{true, xtc_frame_header(2, 7)};
  few.f32(0.1f).f32(0.2f).f32(0.3f).f32(1).f32(2).f32(3);
  const std::string xtc = write_file("two.xtc", few.s);
  const std::string command = "cd " + dir.string() + " && " OSAO_RENDER_TOOL " " + xtc +
                              " --topology " + top + " size 64 48 2> err.txt";
  EXPECT_NE(std::system(command.c_str()), 0);
  const std::string text = file_text(dir / "err.txt");
  EXPECT_NE(text.find("step 7 has 2 atoms, the topology " + top + " 3"), std::string::npos) << text;
  size_t written = 0;
  for (const auto& entry : fs::directory_iterator(dir))
    written += entry.path().filename() != "err.txt";
  EXPECT_EQ(written, 0u);
}

// A trajectory typed by its topology is drawn as if `element O H` were given (the same bytes),
// and unlike the same frames untyped.
TEST(Topology, OsaoRenderDrawsATrajectoryByItsTopologysElements) {
  const fs::path dir = scratch() / "typed";
  fs::create_directories(dir);
  const std::string top = write_file("water.gro", kWaterGro);
  Bytes water{true, xtc_frame_header(3, 4)};
  for (float x : {0.1f, 0.1f, 0.1f, 0.196f, 0.1f, 0.1f, 0.076f, 0.193f, 0.1f}) water.f32(x);
  const std::string xtc = write_file("water.xtc", water.s);
  auto render = [&](const std::string& name, const std::string& args) {
    const std::string command = "cd " + dir.string() + " && " OSAO_RENDER_TOOL " " + xtc + " " +
                                args + " size 64 48 zoom 4 output " + name + ".*.png 2> " + name +
                                ".log";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return file_text(dir / (name + ".000000004.png"));  // the step, padded
  };
  const std::string typed = render("typed", "--topology " + top);
  EXPECT_NE(
      file_text(dir / "typed.log").find("type 2 is H (drawn in its element's colour and size)"),
      std::string::npos);
  EXPECT_FALSE(typed.empty());
  EXPECT_EQ(typed, render("element", "--topology " + top + " element O H"));
  EXPECT_NE(typed, render("untyped", ""));
  EXPECT_NE(file_text(dir / "untyped.log").find("names no atom types: all are type 1"),
            std::string::npos);
}

// A name that is no element (TIP4P's virtual site MW, M; a PDB's element column "cl" was one
// too) leaves the other types drawn as their elements, as `element O H` would draw them, and
// said so. One such name left every type plain, the water grey and green.
TEST(Topology, ANameThatIsNoElementLeavesTheOthersDrawnAsElements) {
  const fs::path dir = scratch() / "tip4p";
  fs::create_directories(dir);
  const std::string gro =
      write_file("tip4p.gro",
                 "t\n    4\n    1SOL     OW    1   0.100   0.100   0.100\n"
                 "    1SOL    HW1    2   0.196   0.100   0.100\n"
                 "    1SOL    HW2    3   0.076   0.193   0.100\n"
                 "    1SOL     MW    4   0.110   0.115   0.100\n   1.0   1.0   1.0\n");
  auto render = [&](const std::string& file, const std::string& name, const std::string& args) {
    const std::string command = "cd " + dir.string() + " && " OSAO_RENDER_TOOL " " + file + " " +
                                args + " color 3 '#0000ff' diameter 3 0.4 size 64 48 zoom 4 " +
                                "output " + name + ".*.png 2> " + name + ".log";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return file_text(dir / (name + ".000000000.png"));
  };
  const std::string named = render(gro, "named", "");
  const std::string log = file_text(dir / "named.log");
  EXPECT_NE(log.find("type 1 is O (drawn in its element's colour and size)"), std::string::npos)
      << log;
  EXPECT_NE(log.find("type 3 is M\n"), std::string::npos) << log;
  EXPECT_FALSE(named.empty());
  EXPECT_TRUE(named == render(gro, "element", "element O H C")) << "the pictures differ";
  const std::string pdb = write_file(
      "cl.pdb",
      "HETATM    1 CL    CL A   1       1.000   1.000   1.000  1.00  0.00          cl\n"
      "HETATM    2 NA    NA A   2       4.000   1.000   1.000  1.00  0.00          Na\n");
  render(pdb, "pdb", "");
  EXPECT_NE(file_text(dir / "pdb.log").find("type 1 is Cl (drawn in its element's colour"),
            std::string::npos)
      << file_text(dir / "pdb.log");
}
