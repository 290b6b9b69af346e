// LAMMPS data files as osao-imd and osao-render read them.
#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "tools/lammps_data.h"

namespace {

using osao::DataFileError;
using osao::LammpsData;
using osao::read_lammps_data;

LammpsData parse(const std::string& text) {
  std::istringstream in(text);
  return read_lammps_data(in, "test.data");
}

std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const DataFileError& e) {
    return e.what();
  }
  return "";
}

const char* const kFull =
    "LAMMPS data file via write_data\n"
    "\n"
    "3 atoms\n"
    "2 atom types\n"
    "\n"
    "-1 9 xlo xhi\n"
    "0 10 ylo yhi\n"
    "0 5 zlo zhi\n"
    "1.5 0 0 xy xz yz\n"
    "\n"
    "Masses\n"
    "\n"
    "1 12.0\n"
    "2 1.0\n"
    "\n"
    "Atoms # full\n"
    "\n"
    "7 1 2 -0.4 1 2 3 0 0 0\n"
    "2 1 1 0.8 4 5 6 0 0 1\n"
    "5 2 2 -0.4 7 8 9 0 0 0\n"
    "\n"
    "Velocities\n"
    "\n"
    "7 0 0 0\n"
    "2 0 0 0\n"
    "5 0 0 0\n";

TEST(LammpsData, FullStyleInIdOrderWithTheBox) {
  const LammpsData d = parse(kFull);
  EXPECT_EQ(d.atom_style, "full");
  ASSERT_EQ(d.id.size(), 3u);
  EXPECT_EQ(d.id, (std::vector<int64_t>{2, 5, 7}));  // as fix imd sends them: by ID
  EXPECT_EQ(d.type, (std::vector<int32_t>{1, 2, 2}));
  EXPECT_EQ(d.x[0], 4);
  EXPECT_EQ(d.x[8], 3);
  EXPECT_TRUE(d.has_box);
  EXPECT_EQ(d.lo[0], -1);
  EXPECT_EQ(d.hi[2], 5);
  EXPECT_EQ(d.tilt[0], 1.5);
  EXPECT_TRUE(d.radius.empty());
}

// An Atoms line that names no style takes the one given (the run's atom_style: osao-render's
// --atom-style); without one the error says how to give it; a named style wins.
TEST(LammpsData, AnAtomsLineWithoutAStyleTakesTheOneGiven) {
  std::string bare = kFull;
  bare.replace(bare.find("Atoms # full"), 12, "Atoms");
  EXPECT_NE(error_of(bare).find("or give osao-render --atom-style full"), std::string::npos)
      << error_of(bare);
  std::istringstream in(bare);
  const LammpsData d = read_lammps_data(in, "bare.data", "full");
  EXPECT_EQ(d.atom_style, "full");
  EXPECT_EQ(d.type, (std::vector<int32_t>{1, 2, 2}));
  EXPECT_EQ(d.x[0], 4);
  std::istringstream named(kFull);
  EXPECT_EQ(read_lammps_data(named, "named.data", "charge").atom_style, "full");
}

TEST(LammpsData, BondsAreIndexPairsOfTheAtomsInIdOrder) {
  std::string text = kFull;
  text.replace(text.find("3 atoms\n"), 8, "3 atoms\n2 bonds\n");
  text += "\nBonds\n\n1 1 7 2\n2 3 5 7\n\nAngles\n\n1 1 7 2 5\n";
  const LammpsData d = parse(text);
  // IDs 2, 5, 7 are indices 0, 1, 2.
  EXPECT_EQ(d.bonds, (std::vector<int32_t>{2, 0, 1, 2}));
  EXPECT_EQ(d.bond_type, (std::vector<int32_t>{1, 3}));
  std::string missing = text;
  missing.replace(missing.find("2 3 5 7"), 7, "2 3 5 9");
  EXPECT_NE(error_of(missing).find("a bond names atom ID 9, which the Atoms section does not have"),
            std::string::npos)
      << error_of(missing);
  std::string short_count = text;
  short_count.replace(short_count.find("2 bonds"), 7, "3 bonds");
  EXPECT_NE(error_of(short_count).find("the header says 3 bonds, the Bonds section has 2"),
            std::string::npos);
  std::string bad = text;
  bad.replace(bad.find("2 3 5 7"), 7, "2 3 5");
  EXPECT_NE(error_of(bad).find("a Bonds line needs ID, type and two atom IDs"), std::string::npos);
  EXPECT_TRUE(parse(kFull).bonds.empty());
}

TEST(LammpsData, AtomicWithoutAStyleCommentAndSphereRadii) {
  const LammpsData a =
      parse("t\n\n1 atoms\n1 atom types\n0 1 xlo xhi\n\nAtoms\n\n1 1 0.5 0.5 0.5\n");
  EXPECT_EQ(a.atom_style, "atomic");
  const LammpsData s =
      parse("t\n\n1 atoms\n1 atom types\n\nAtoms # sphere\n\n1 1 3.0 1.0 0.5 0.5 0.5\n");
  EXPECT_EQ(a.id.size(), 1u);
  ASSERT_EQ(s.radius.size(), 1u);
  EXPECT_EQ(s.radius[0], 1.5);
  EXPECT_EQ(s.x[0], 0.5);
}

// read_data wraps an atom outside the cell into it along the periodic axes (Domain::remap), a
// tilted cell's along its lattice vectors; image flags do not unwrap it. The other axes are left
// as given; an atom far off comes back without a loop over its periods.
TEST(LammpsData, AtomsOutsideTheCellAreWrappedIntoItAsReadDataDoes) {
  LammpsData d = parse(
      "t\n\n6 atoms\n1 atom types\n0 10 xlo xhi\n0 8 ylo yhi\n0 6 zlo zhi\n\nAtoms # atomic\n\n"
      "1 1 -0.5 1 1\n2 1 10 8.25 -0.75 1 0 0\n3 1 25 -16 7\n4 1 1e20 2 3\n5 1 1 2 3 0 0 0\n"
      "6 1 9.75 0 5.75\n");
  osao::wrap_into_cell(d, {true, true, false});
  const std::vector<double> want = {9.5, 1, 1, 0, 0.25, -0.75, 5,    0, 7,
                                    0,   2, 3, 1, 2,    3,     9.75, 0, 5.75};
  ASSERT_EQ(d.x.size(), want.size());
  for (size_t k = 0; k < want.size(); ++k) EXPECT_EQ(d.x[k], want[k]) << "coordinate " << k;
  // A tilted cell: a = (10, 0, 0), b = (2, 8, 0), c = (-1, 1.5, 6). Each atom is (1, 1, 1)
  // moved by lattice vectors; z is periodic here too.
  LammpsData t = parse(
      "t\n\n4 atoms\n1 atom types\n0 10 xlo xhi\n0 8 ylo yhi\n0 6 zlo zhi\n2 -1 1.5 xy xz yz\n"
      "\nAtoms # atomic\n\n1 1 -1 -7 1\n2 1 0 2.5 7\n3 1 11 1 1\n4 1 1 1 1\n");
  osao::wrap_into_cell(t, {true, true, true});
  for (size_t i = 0; i < 4; ++i)
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(t.x[3 * i + a], 1, 1e-12) << "atom " << i + 1;
  EXPECT_EQ(t.x[9], 1);  // inside: as given
  // Along y only: b moves x as well; x and z stay as given, even outside the cell.
  LammpsData y = parse(
      "t\n\n1 atoms\n1 atom types\n0 10 xlo xhi\n0 8 ylo yhi\n0 6 zlo zhi\n2 0 0 xy xz yz\n"
      "\nAtoms # atomic\n\n1 1 13 9 -1\n");
  osao::wrap_into_cell(y, {false, true, false});
  EXPECT_NEAR(y.x[0], 11, 1e-12);
  EXPECT_NEAR(y.x[1], 1, 1e-12);
  EXPECT_NEAR(y.x[2], -1, 1e-12);
}

TEST(LammpsData, WhatCannotBeDrawnIsRefusedWithTheLine) {
  auto has = [](const std::string& e, const char* part) {
    return e.find(part) != std::string::npos;
  };
  std::string e = error_of("t\n\n1 atoms\n\nMasses\n\n1 1.0\n");
  EXPECT_TRUE(has(e, "no Atoms section")) << e;
  e = error_of("t\n\n1 atoms\n1 atom types\n\nAtoms # atomic\n\n1 3 0 0 0\n");
  EXPECT_TRUE(has(e, "outside 1..1")) << e;
  EXPECT_TRUE(has(e, "test.data:8")) << e;  // the atom's line
  e = error_of("t\n\n2 atoms\n\nAtoms # atomic\n\n1 1 0 0 0\n1 1 1 1 1\n");
  EXPECT_TRUE(has(e, "appears twice")) << e;
  e = error_of("t\n\n3 atoms\n\nAtoms # atomic\n\n1 1 0 0 0\n");
  EXPECT_TRUE(has(e, "header says 3")) << e;
  e = error_of("t\n\n1 atoms\n\nAtoms # dipole\n\n1 1 0 0 0 0 0 0 0\n");
  EXPECT_TRUE(has(e, "atom style 'dipole'")) << e;
  e = error_of("t\n\n1 atoms\n\nAtoms # atomic\n\n1 1 0 nan 0\n");
  EXPECT_TRUE(has(e, "not a finite number")) << e;
  e = error_of("t\n\n1 atoms\n\nAtoms # full\n\n1 1 1 0 0 0\n");
  EXPECT_TRUE(has(e, "7 columns")) << e;
  e = error_of("t\n\n1 atoms\n\nAtoms\n\n1 1 1 0 0 0\n");  // six columns: which style?
  EXPECT_TRUE(has(e, "Atoms # full")) << e;
  e = error_of("t\n\n1 atoms\n5 1 xlo xhi\n\nAtoms\n\n1 1 0 0 0\n");
  EXPECT_TRUE(has(e, "upper side")) << e;
  e = error_of("t\n\nAtoms # atomic\n\n1 1 0 0 0\n");  // no count: a cut section would pass
  EXPECT_TRUE(has(e, "no 'N atoms'")) << e;
  e = error_of("t\n\n1 atoms\n1 atom types\n\nAtoms # sphere\n\n1 1 -2 1 0 0 0\n");
  EXPECT_TRUE(has(e, "negative diameter")) << e;
  e = error_of("t\n\n1 atoms\n1 atom types\n\nAtoms # atomic\n\n1 3000000000 0 0 0\n");
  EXPECT_TRUE(has(e, "outside")) << e;
  e = error_of("t\n\n1 atoms\n10 0 0 avec\n\nAtoms # atomic\n\n1 1 0 0 0\n");
  EXPECT_TRUE(has(e, "general triclinic")) << e;
  e = error_of("t\n\n1 atoms\n0 atom types\n\nAtoms # atomic\n\n1 1 0 0 0\n");
  EXPECT_TRUE(has(e, "atom types")) << e;
}

}  // namespace
