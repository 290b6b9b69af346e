// Tests for the LAMMPS dump / XYZ readers (adaptor/tools/particle_file.h).
#include "particle_frames.h"
#include "tools/particle_file.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;
using osao::ParseError;
using osao::ParticleFileReader;
using osao::ParticleFormat;
using osao::ParticleFrame;

namespace {

// A temporary directory per test binary run, removed at exit.
class TempDir {
 public:
  TempDir() {
    auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    dir_ = fs::temp_directory_path() / ("osao_pf_test_" + std::to_string(stamp));
    fs::create_directories(dir_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  // Writes `text` verbatim (binary, so CRLF survives) and returns the path.
  std::string write(const std::string& name, const std::string& text) {
    static std::atomic<int> counter{0};
    fs::path p = dir_ / (std::to_string(counter++) + "_" + name);
    std::ofstream out(p, std::ios::binary);
    out << text;
    return p.string();
  }

 private:
  fs::path dir_;
};

TempDir& temp() {
  static TempDir t;
  return t;
}

// Reading the whole file must throw a ParseError "<path>:<line>: ..." containing `what`.
// `text` as a gzip stream (deflate with gzip's header: windowBits 15 + 16).
std::string gzipped(const std::string& text) {
  uLongf size = compressBound(uLong(text.size())) + 64;
  std::string out(size_t(size), '\0');
  z_stream z{};
  EXPECT_EQ(deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY), Z_OK);
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));
  z.avail_in = uInt(text.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = uInt(out.size());
  EXPECT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

void expect_parse_error(const std::string& name, const std::string& text, int line,
                        const std::string& what) {
  std::string path = temp().write(name, text);
  try {
    read_all(path);
    ADD_FAILURE() << "no ParseError for " << name;
  } catch (const ParseError& e) {
    std::string msg = e.what();
    std::string prefix = path + ":" + std::to_string(line) + ": ";
    EXPECT_EQ(msg.substr(0, prefix.size()), prefix) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

std::string dump_header(
    int64_t step, int count, const std::string& columns,
    const std::string& bounds = "ITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n0 10\n") {
  return "ITEM: TIMESTEP\n" + std::to_string(step) + "\nITEM: NUMBER OF ATOMS\n" +
         std::to_string(count) + "\n" + bounds + "ITEM: ATOMS " + columns + "\n";
}

void expect_pos(const ParticleFrame& f, size_t i, double x, double y, double z) {
  ASSERT_LT(i, f.count());
  EXPECT_NEAR(f.position[3 * i + 0], x, 1e-12) << "atom " << i;
  EXPECT_NEAR(f.position[3 * i + 1], y, 1e-12) << "atom " << i;
  EXPECT_NEAR(f.position[3 * i + 2], z, 1e-12) << "atom " << i;
}

}  // namespace

TEST(ParticleFormat, Detects) {
  EXPECT_EQ(
      osao::detect_particle_format(temp().write("a.dump", dump_header(0, 0, "id type x y z"))),
      ParticleFormat::lammps_dump);
  EXPECT_EQ(osao::detect_particle_format(temp().write("a.xyz", "\n  1 \ncomment\nH 0 0 0\n")),
            ParticleFormat::xyz);
  EXPECT_EQ(osao::detect_particle_format(temp().write("u.dump", "ITEM: UNITS\nlj\n")),
            ParticleFormat::lammps_dump);
  EXPECT_THROW(osao::detect_particle_format(temp().write("g.txt", "hello world\n")), ParseError);
  // Neither a dump, nor XYZ, nor a data file's header in the lines after the first: the error
  // quotes the first line, although the search read on (the sanitizer build checks the reads).
  try {
    osao::detect_particle_format(
        temp().write("h.txt", "hello world\n" + std::string(50 * 80, 'x') + "\nmore\n"));
    ADD_FAILURE() << "h.txt accepted";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("got 'hello world'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(osao::detect_particle_format(temp().write("e.txt", "")), ParseError);
  EXPECT_THROW(
      osao::detect_particle_format((fs::temp_directory_path() / "osao_no_such_file").string()),
      ParseError);
  ParticleFileReader r(temp().write("b.xyz", "1\n\nC 1 2 3\n"));
  EXPECT_EQ(r.format(), ParticleFormat::xyz);
}

// A file compressed otherwise than with gzip (LAMMPS's dump custom/zstd, bzip2, xz), an image,
// an HDF5 or NetCDF trajectory, a .tpr: said what it is and what to do, by its first bytes.
// Each was "expected 'ITEM: TIMESTEP' (LAMMPS dump), ..., got" its bytes as a line of text.
TEST(ParticleFormat, OtherFilesAreSaidWhatTheyAreAndWhatToDo) {
  using namespace std::string_literals;
  const std::pair<std::string, std::string> files[] = {
      {"BZh91AY&SY\x01\x02"s,
       "compressed with bzip2 (osao reads gzip'ed files itself, not these): "
       "decompress it first, `bzip2 -dc '"},
      {"\xFD"
       "7zXZ\0\0\x04"s,
       "compressed with xz"},
      {"\x28\xB5\x2F\xFD\x64\x30"s, "compressed with zstd (dump custom/zstd)"},
      {"\x89PNG\r\n\x1A\n\0\0\0\rIHDR"s, "an image, not particle data"},
      {"\x89HDF\r\n\x1A\n\0\0"s, "an HDF5 file (H5MD, LAMMPS's dump h5md)"},
      {"CDF\x02\0\0\0\x01"s, "a NetCDF file"},
      {"\0\0\0\x0e\0\0\0\x0dVERSION 2022.5\0\0\0"s, "a GROMACS run input (.tpr)"},
  };
  for (const auto& [bytes, said] : files) {
    const std::string path = temp().write("other.bin", bytes);
    try {
      osao::detect_particle_format(path);
      ADD_FAILURE() << said << ": taken";
    } catch (const ParseError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
      EXPECT_NE(what.find(said), std::string::npos) << what;
    }
  }
}

TEST(LammpsDump, DumpAtomScaled) {
  std::string text =
      dump_header(100, 3, "id type xs ys zs", "ITEM: BOX BOUNDS pp pp pp\n0 10\n-5 5\n2 4\n") +
      "1 1 0 0 0\n"
      "2 2 0.5 0.25 0.75\n"
      "3 1 1 1 1\n";
  auto frames = read_all(temp().write("melt.dump", text));
  ASSERT_EQ(frames.size(), 1u);
  const auto& f = frames[0];
  EXPECT_EQ(f.step, 100);
  ASSERT_EQ(f.count(), 3u);
  EXPECT_EQ(f.type, (std::vector<int32_t>{1, 2, 1}));
  EXPECT_TRUE(f.radius.empty());
  expect_pos(f, 0, 0, -5, 2);
  expect_pos(f, 1, 5, -2.5, 3.5);
  expect_pos(f, 2, 10, 5, 4);
  EXPECT_TRUE(f.has_box);
  EXPECT_EQ(f.box.lo, (std::array<double, 3>{0, -5, 2}));
  EXPECT_EQ(f.box.hi, (std::array<double, 3>{10, 5, 4}));
  EXPECT_EQ(f.box.periodic, (std::array<bool, 3>{true, true, true}));
}

TEST(LammpsDump, DumpAtomWithImageFlags) {
  std::string text = dump_header(0, 1, "id type xs ys zs ix iy iz") + "7 3 0.1 0.2 0.3 1 -1 0\n";
  auto frames = read_all(temp().write("img.dump", text));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].type[0], 3);
  expect_pos(frames[0], 0, 1, 2, 3);
}

TEST(LammpsDump, CustomXYZPreferredOverScaledAndIgnoresOthers) {
  std::string text = dump_header(5, 2, "id type vx xs x y ys z zs c_pe[1] element") +
                     "1 2 0.1 0.9 1.5 2.5 0.9 3.5 0.9 -7.25 Cu\n"
                     "2 1 0.1 0.9 -1 -2 0.9 -3 0.9 1e3 Ni\n";
  auto frames = read_all(temp().write("c.dump", text));
  ASSERT_EQ(frames.size(), 1u);
  expect_pos(frames[0], 0, 1.5, 2.5, 3.5);
  expect_pos(frames[0], 1, -1, -2, -3);
  EXPECT_EQ(frames[0].type, (std::vector<int32_t>{2, 1}));
}

// `dump custom ... id element x y z` with dump_modify element (as for OVITO): without a type
// column the names are the types, 1, 2, ... in the order first seen, frame after frame, as
// XYZ's are, and named (type_names). Every atom was type 1.
TEST(LammpsDump, AnElementColumnWithoutTypesGivesTheTypes) {
  const std::string text =
      dump_header(0, 3, "id element x y z") + "1 Cu 0 0 0\n2 O 1 1 1\n3 Cu 2 2 2\n" +
      dump_header(10, 3, "id element x y z") + "1 Fe 0 0 0\n2 Cu 1 1 1\n3 O 2 2 2\n";
  const auto frames = read_all(temp().write("e.dump", text));
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].type, (std::vector<int32_t>{1, 2, 1}));
  EXPECT_EQ(frames[0].type_names, (std::vector<std::string>{"Cu", "O"}));
  EXPECT_EQ(frames[1].type, (std::vector<int32_t>{3, 1, 2}));
  EXPECT_EQ(frames[1].type_names, (std::vector<std::string>{"Cu", "O", "Fe"}));
  // With a type column the types are its own, as before.
  const auto typed = read_all(temp().write(
      "te.dump", dump_header(0, 2, "id type element x y z") + "1 2 Cu 0 0 0\n2 1 O 1 1 1\n"));
  EXPECT_EQ(typed[0].type, (std::vector<int32_t>{2, 1}));
  EXPECT_TRUE(typed[0].type_names.empty());
}

// A dump or XYZ file cut inside an atom line (a run killed mid-write, a dump read while LAMMPS
// writes it) says that the file ends there: it said only "expected 5 columns ..., got 3", as
// of a malformed line. A short line with its line break is malformed, and said so alone.
TEST(LammpsDump, ALastLineCutShortIsSaidToBeCut) {
  const std::string whole = dump_header(0, 2, "id type x y z") + "1 1 0 0 0\n2 1 1 1 1\n";
  const std::string cut = whole + dump_header(100, 2, "id type x y z") + "1 1 0 0 0\n2 1 1.";
  expect_parse_error("cut.dump", cut, 22,
                     "expected 5 columns (id type x y z), got 3; the file "
                     "ends inside this line, without its line break: cut "
                     "short");
  expect_parse_error("cut.xyz", "2\nc\nC 0 0 0\nC 1 1 1\n2\nc\nC 0 0 0\nC 1", 8,
                     "got 2; the file ends inside this line");
  const std::string path = temp().write("short.dump", cut + "\n");
  try {
    read_all(path);
    ADD_FAILURE() << "short.dump read";
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()).find("cut short"), std::string::npos) << e.what();
  }
}

TEST(LammpsDump, CustomUnwrappedWithRadiusNoType) {
  std::string text = dump_header(1, 2, "xs ys zs radius zu id yu xu") +
                     "0 0 0 0.5 3 1 2 1\n"
                     "0 0 0 0.25 30 2 20 10\n";
  auto frames = read_all(temp().write("u.dump", text));
  ASSERT_EQ(frames.size(), 1u);
  expect_pos(frames[0], 0, 1, 2, 3);
  expect_pos(frames[0], 1, 10, 20, 30);
  EXPECT_EQ(frames[0].type, (std::vector<int32_t>{1, 1}));  // no type column
  EXPECT_EQ(frames[0].radius, (std::vector<double>{0.5, 0.25}));
}

TEST(LammpsDump, DiameterGivesHalfRadius) {
  std::string text = dump_header(1, 2, "id type x y z diameter") +
                     "1 1 0 0 0 1.0\n"
                     "2 1 1 1 1 3.0\n";
  auto frames = read_all(temp().write("d.dump", text));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].radius, (std::vector<double>{0.5, 1.5}));
}

TEST(LammpsDump, ScaledUnwrappedXsu) {
  std::string text = dump_header(1, 1, "id type xsu ysu zsu") + "1 1 1.5 -0.5 2\n";
  auto frames = read_all(temp().write("su.dump", text));
  ASSERT_EQ(frames.size(), 1u);
  expect_pos(frames[0], 0, 15, -5, 20);
}

TEST(LammpsDump, SeveralTimestepsAndCleanEof) {
  std::string text;
  for (int s = 0; s < 3; ++s) {
    text += dump_header(s * 1000, s + 1, "id type x y z");
    for (int i = 0; i <= s; ++i)
      text += std::to_string(i + 1) + " 1 " + std::to_string(s) + " 0 0\n";
  }
  text += "\n";  // trailing blank line is still a clean end
  ParticleFileReader r(temp().write("multi.dump", text));
  EXPECT_EQ(r.format(), ParticleFormat::lammps_dump);
  ParticleFrame f;
  for (int s = 0; s < 3; ++s) {
    ASSERT_TRUE(r.next(f));
    EXPECT_EQ(f.step, s * 1000);
    ASSERT_EQ(f.count(), size_t(s + 1));
    EXPECT_EQ(f.position.size(), 3u * (s + 1));
    EXPECT_DOUBLE_EQ(f.position[0], s);
  }
  EXPECT_FALSE(r.next(f));
  EXPECT_FALSE(r.next(f));
}

TEST(LammpsDump, CrlfLineEndings) {
  std::string text = dump_header(42, 2, "id type x y z") + "1 1 1 2 3\n2 2 4 5 6\n";
  std::string crlf;
  for (char c : text) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  auto frames = read_all(temp().write("crlf.dump", crlf));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].step, 42);
  expect_pos(frames[0], 1, 4, 5, 6);
  EXPECT_EQ(frames[0].type[1], 2);
}

TEST(LammpsDump, PeriodicFlags) {
  auto frames = read_all(temp().write(
      "flags.dump",
      dump_header(0, 1, "id type x y z", "ITEM: BOX BOUNDS pp fs pm\n0 1\n0 1\n0 1\n") +
          "1 1 0 0 0\n"));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].box.periodic, (std::array<bool, 3>{true, false, true}));

  frames = read_all(temp().write(
      "ff.dump", dump_header(0, 1, "id type x y z", "ITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n") +
                     "1 1 0 0 0\n"));
  EXPECT_EQ(frames[0].box.periodic, (std::array<bool, 3>{false, false, false}));
}

TEST(LammpsDump, OldStyleNoFlagsNoColumnNames) {
  std::string text = dump_header(3, 2, "", "ITEM: BOX BOUNDS\n0 2\n0 4\n0 8\n");
  text.replace(text.find("ITEM: ATOMS "), 12, "ITEM: ATOMS");
  text += "1 1 0.5 0.5 0.5\n2 2 1 1 1\n";
  auto frames = read_all(temp().write("old.dump", text));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].box.periodic, (std::array<bool, 3>{false, false, false}));
  expect_pos(frames[0], 0, 1, 2, 4);
  expect_pos(frames[0], 1, 2, 4, 8);
}

TEST(LammpsDump, UnitsAndTimeItems) {
  std::string text = "ITEM: UNITS\nlj\nITEM: TIME\n0.005\n" + dump_header(7, 1, "id type x y z") +
                     "1 1 1 1 1\n" + "ITEM: TIME\n0.01\n" + dump_header(8, 1, "id type x y z") +
                     "1 1 2 2 2\n";
  auto frames = read_all(temp().write("units.dump", text));
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].step, 7);
  EXPECT_EQ(frames[1].step, 8);
  expect_pos(frames[1], 0, 2, 2, 2);
}

TEST(LammpsDump, TriclinicScaledConversion) {
  // Cell: lo 0 0 0, lx 10 ly 8 lz 6, xy 2 xz -1 yz 1.5.
  // Bounds: xlo_bound = 0 + min(0,2,-1,1) = -1, xhi_bound = 10 + max(0,2,-1,1) = 12,
  //         ylo_bound = 0 + min(0,1.5) = 0,   yhi_bound = 8 + 1.5 = 9.5.
  std::string bounds = "ITEM: BOX BOUNDS xy xz yz pp pp ff\n-1 12 2\n0 9.5 -1\n0 6 1.5\n";
  std::string text = dump_header(0, 3, "id type xs ys zs", bounds) +
                     "1 1 0.5 0.5 0.5\n"
                     "2 1 1 1 1\n"
                     "3 1 0 1 0\n";
  auto frames = read_all(temp().write("tri.dump", text));
  ASSERT_EQ(frames.size(), 1u);
  const auto& f = frames[0];
  expect_pos(f, 0, 0 + 5 + 0.5 * 2 + 0.5 * -1, 4 + 0.5 * 1.5, 3);
  expect_pos(f, 1, 10 + 2 - 1, 8 + 1.5, 6);
  expect_pos(f, 2, 2, 8, 0);
  EXPECT_EQ(f.box.lo, (std::array<double, 3>{-1, 0, 0}));
  EXPECT_EQ(f.box.hi, (std::array<double, 3>{12, 9.5, 6}));
  EXPECT_EQ(f.box.periodic, (std::array<bool, 3>{true, true, false}));
  // The tilt is kept: the cell's corners, not the bounds', are drawn.
  EXPECT_EQ(f.box.tilt, (std::array<double, 3>{2, -1, 1.5}));
  EXPECT_EQ(f.box.corner(0), (std::array<double, 3>{0, 0, 0}));
  EXPECT_EQ(f.box.corner(1), (std::array<double, 3>{10, 0, 0}));
  EXPECT_EQ(f.box.corner(2), (std::array<double, 3>{2, 8, 0}));
  EXPECT_EQ(f.box.corner(4), (std::array<double, 3>{-1, 1.5, 6}));
  EXPECT_EQ(f.box.corner(7), (std::array<double, 3>{11, 9.5, 6}));

  // Unscaled positions in a triclinic dump are taken as they are.
  auto g = read_all(
      temp().write("tri_xyz.dump", dump_header(0, 1, "id type x y z", bounds) + "1 1 11 9 5\n"));
  expect_pos(g[0], 0, 11, 9, 5);
}

TEST(LammpsDump, NanAndInfAreNumbers) {
  std::string text = dump_header(0, 2, "id type x y z") + "1 1 nan 0 0\n2 1 inf -inf 1e-3\n";
  auto frames = read_all(temp().write("nan.dump", text));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_TRUE(std::isnan(frames[0].position[0]));
  EXPECT_TRUE(std::isinf(frames[0].position[3]));
  EXPECT_TRUE(std::isinf(frames[0].position[4]));
}

TEST(LammpsDump, ZeroAtoms) {
  auto frames = read_all(temp().write("zero.dump", dump_header(9, 0, "id type x y z")));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].count(), 0u);
  EXPECT_EQ(frames[0].step, 9);
  // An empty frame for the renderer: no pointer into the empty arrays (found by the fuzzer).
  osao::ParticleView view = osao::particle_view(frames[0]);
  EXPECT_EQ(view.count, 0u);
  EXPECT_EQ(view.y, nullptr);
  std::vector<osao::Sphere> spheres;
  EXPECT_TRUE(osao::pack_spheres(view, osao::Appearance{}, spheres).empty());
}

// Line numbers below: a dump_header occupies lines 1-9 (ATOMS is line 9), atoms start at 10.

TEST(LammpsDumpErrors, TruncatedFile) {
  std::string text = dump_header(0, 100, "id type x y z");
  for (int i = 0; i < 48; ++i) text += "1 1 0 0 0\n";  // lines 10..57
  expect_parse_error("trunc.dump", text, 57,
                     "expected 100 atom lines after line 9, file ends at line 57");
  expect_parse_error("trunc_hdr.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n", 3,
                     "expected an atom count after 'ITEM: NUMBER OF ATOMS', got end of file");
}

TEST(LammpsDumpErrors, WrongColumnCount) {
  std::string text = dump_header(0, 3, "id type xs ys zs") + "1 1 0 0 0\n2 1 0 0 0\n3 1 0 0\n";
  expect_parse_error("melt.dump", text, 12, "expected 5 columns (id type xs ys zs), got 4");
}

TEST(LammpsDumpErrors, CountLargerThanAtomLines) {
  // Frame 1 says 3 atoms but has 2; the next frame's header shows up at line 12.
  std::string text = dump_header(0, 3, "id type x y z") + "1 1 0 0 0\n2 1 0 0 0\n" +
                     dump_header(1, 2, "id type x y z") + "1 1 0 0 0\n2 1 0 0 0\n";
  expect_parse_error("fewer.dump", text, 12, "expected 3 atom lines after line 9");
}

TEST(LammpsDumpErrors, CountLargerThanAtomLinesWithFourColumns) {
  // "ITEM: NUMBER OF ATOMS" has as many words as this dump has columns.
  std::string text = dump_header(0, 3, "type x y z") + "1 0 0 0\n2 0 0 0\n" +
                     dump_header(1, 2, "type x y z") + "1 0 0 0\n2 0 0 0\n";
  text.replace(text.find("ITEM: TIMESTEP\n1\n"), 17, "");
  expect_parse_error("fewer4.dump", text, 12, "expected 3 atom lines after line 9");
}

TEST(LammpsDumpErrors, CountSmallerThanAtomLines) {
  std::string text = dump_header(0, 1, "id type x y z") + "1 1 0 0 0\n2 1 0 0 0\n";
  expect_parse_error("more.dump", text, 11, "expected 'ITEM: TIMESTEP'");
}

// A line past 16 MiB is refused as it is read (a 1.5 GB line once took 2.3 GB, and under a
// memory limit the message said "end of file").
TEST(LammpsDumpErrors, ALineLongerThan16MiBIsRefused) {
  const std::string text =
      dump_header(0, 1, "id type x y z") + "1 1 0 0 " + std::string(17 << 20, '7') + "\n";
  expect_parse_error("long.dump", text, 10, "a line longer than 16 MiB");
}

// XYZ labels (C1 ... CN) are N element names: found by a lookup (100,000 took 7.6 s by a scan).
// Per-atom labels (C0 ... CN, every atom its own name): the first 1000 names are types in the
// order seen, those after it all type 1001 (drawn grey, as any type past the colour table). The
// table of names stays at 1000, so the lookup cannot grow with the atoms.
TEST(Xyz, ManyLabelsAreTypesInTheOrderSeenUpToTheColourTable) {
  std::string text = "3000\nlabels\n";
  for (int i = 0; i < 3000; ++i) text += "C" + std::to_string(i % 1500) + " 0 0 0\n";
  osao::ParticleFileReader reader(temp().write("labels.xyz", text));
  osao::ParticleFrame f;
  ASSERT_TRUE(reader.next(f));
  ASSERT_EQ(f.type.size(), 3000u);
  EXPECT_EQ(f.type[0], 1);
  EXPECT_EQ(f.type[999], 1000);
  EXPECT_EQ(f.type[1000], 1001);  // C1000: past the table
  EXPECT_EQ(f.type[1499], 1001);
  EXPECT_EQ(f.type[1500], 1);  // C0 again
  EXPECT_EQ(f.type[2499], 1000);
  EXPECT_EQ(f.type[2999], 1001);
  EXPECT_EQ(reader.element_names(), 1000u);
}

TEST(LammpsDumpErrors, NonNumericField) {
  std::string text = dump_header(0, 2, "id type x y z") + "1 1 0 0 0\n2 1 0 abc 0\n";
  expect_parse_error("nn.dump", text, 11, "expected a number for y, got 'abc'");
  text = dump_header(0, 1, "id type x y z") + "1 1 0 0 1.5x\n";
  expect_parse_error("nn2.dump", text, 10, "got '1.5x'");
  // A file's terminal escapes are quoted as bytes, not sent to the terminal.
  expect_parse_error("esc.dump", "ITEM: TIMESTEP\n\x1b]0;pwned\x07\x1b[2J\n", 2,
                     "expected a timestep (an integer), got '\\x1b]0;pwned\\x07\\x1b[2J'");
  text = dump_header(0, 1, "id type x y z") + "1 one 0 0 0\n";
  expect_parse_error("nt.dump", text, 10, "expected an atom type (an integer >= 1), got 'one'");
  text = dump_header(0, 1, "id type x y z") + "1 0 0 0 0\n";
  expect_parse_error("t0.dump", text, 10, "expected an atom type (an integer >= 1), got '0'");
  text = dump_header(0, 1, "id type x y z") + "1.5 1 0 0 0\n";
  expect_parse_error("id.dump", text, 10, "expected an integer atom id, 0 or more, got '1.5'");
  text = dump_header(0, 1, "id type x y z", "ITEM: BOX BOUNDS pp pp pp\n0 10\n0 ten\n0 10\n");
  expect_parse_error("box.dump", text, 7, "expected 2 numbers (ylo yhi), got 'ten'");
  expect_parse_error("step.dump", "ITEM: TIMESTEP\n12a\n", 2,
                     "expected a timestep (an integer), got '12a'");
}

TEST(LammpsDumpErrors, LongOffendingTextIsTruncated) {
  std::string junk(200, 'q');
  std::string text = dump_header(0, 1, "id type x y z") + "1 1 0 0 " + junk + "\n";
  std::string path = temp().write("long.dump", text);
  try {
    read_all(path);
    FAIL();
  } catch (const ParseError& e) {
    std::string msg = e.what();
    EXPECT_LT(msg.size(), path.size() + 120) << msg;
    EXPECT_NE(msg.find("qqqq..."), std::string::npos) << msg;
  }
}

TEST(LammpsDumpErrors, MissingPositionColumns) {
  std::string text = dump_header(0, 1, "id type x y vx") + "1 1 0 0 0\n";
  expect_parse_error("nopos.dump", text, 9, "missing z");
  text = dump_header(0, 1, "id type xs zs") + "1 1 0 0\n";
  expect_parse_error("nopos2.dump", text, 9, "missing ys");
}

TEST(LammpsDumpErrors, BadCountsAndMissingItems) {
  expect_parse_error("neg.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n-5\n", 4,
                     "expected an atom count between 0 and 2147483647, got '-5'");
  expect_parse_error("big.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3000000000\n", 4,
                     "got '3000000000'");
  expect_parse_error("nocount.dump", "ITEM: TIMESTEP\n0\nITEM: BOX BOUNDS pp pp pp\n", 3,
                     "expected 'ITEM: NUMBER OF ATOMS', got 'ITEM: BOX BOUNDS pp pp pp'");
  std::string text = dump_header(0, 1, "id type x y z");
  text.replace(text.find("ITEM: BOX BOUNDS pp pp pp\n"), 26, "");
  expect_parse_error("nobox.dump", text, 5, "expected 'ITEM: BOX BOUNDS', got '0 10'");
  text = dump_header(0, 1, "id type x y z");
  text.erase(text.find("ITEM: ATOMS"));
  text += "1 1 0 0 0\n";
  expect_parse_error("noatoms.dump", text, 9, "expected 'ITEM: ATOMS', got '1 1 0 0 0'");
  expect_parse_error("flags.dump",
                     dump_header(0, 0, "id type x y z", "ITEM: BOX BOUNDS pp xx pp\n"), 5,
                     "expected a boundary flag");
}

TEST(LammpsDumpErrors, BoxBoundsMustBeFiniteAndOrdered) {
  expect_parse_error(
      "nanbox.dump",
      dump_header(0, 0, "id type x y z", "ITEM: BOX BOUNDS pp pp pp\n0 10\nnan 10\n0 10\n"), 7,
      "expected 2 numbers (ylo yhi), finite, got 'nan'");
  expect_parse_error(
      "infbox.dump",
      dump_header(0, 0, "id type x y z", "ITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n-inf 10\n"), 8,
      "expected 2 numbers (zlo zhi), finite, got '-inf'");
  expect_parse_error(
      "backwards.dump",
      dump_header(0, 0, "id type x y z", "ITEM: BOX BOUNDS pp pp pp\n10 0\n0 10\n0 10\n"), 6,
      "expected 2 numbers (xlo xhi) with hi >= lo, got '10 0'");
}

// A file of blank lines is not empty: 2 GB of gzip'ed newlines was said to be "the file is
// empty". Now only a file with no bytes is.
TEST(ParticleFileErrors, EmptyFile) {
  expect_parse_error("empty.dump", "", 1, "no frames (the file is empty)");
  expect_parse_error("blank.xyz", "\n\n  \n", 3, "no frames: only blank lines (3 read)");
  const std::string newlines(size_t(4) << 20, '\n');
  expect_parse_error("blank.dump.gz", gzipped(newlines), 262144,
                     "no frames: only blank lines (262144 read), no particle data");
}

TEST(Xyz, SingleFrameElements) {
  std::string text =
      "3\nwater molecule\n"
      "O 0.0 0.0 0.0\n"
      "H 0.757 0.586 0.0 extra columns\n"
      "H -0.757 0.586 0.0\n";
  ParticleFileReader r(temp().write("water.xyz", text));
  EXPECT_EQ(r.format(), ParticleFormat::xyz);
  ParticleFrame f;
  ASSERT_TRUE(r.next(f));
  EXPECT_EQ(f.step, 0);
  EXPECT_EQ(f.type, (std::vector<int32_t>{1, 2, 2}));
  expect_pos(f, 1, 0.757, 0.586, 0);
  EXPECT_FALSE(f.has_box);
  EXPECT_TRUE(f.radius.empty());
  EXPECT_EQ(f.box.lo, (std::array<double, 3>{-0.757, 0, 0}));
  EXPECT_EQ(f.box.hi, (std::array<double, 3>{0.757, 0.586, 0}));
  EXPECT_EQ(f.box.periodic, (std::array<bool, 3>{false, false, false}));
  EXPECT_FALSE(r.next(f));
}

TEST(Xyz, MultiFrameElementsKeepOrderAcrossFrames) {
  std::string text =
      "2\nframe 0\nAr 0 0 0\nKr 1 1 1\n"
      "3\nframe 1\nXe 5 5 5\nKr 2 2 2\nAr nan 0 0\n";
  auto frames = read_all(temp().write("multi.xyz", text));
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].step, 0);
  EXPECT_EQ(frames[1].step, 1);
  EXPECT_EQ(frames[0].type, (std::vector<int32_t>{1, 2}));
  EXPECT_EQ(frames[1].type, (std::vector<int32_t>{3, 2, 1}));
  EXPECT_TRUE(std::isnan(frames[1].position[6]));
  // Bounds skip the non-finite particle.
  EXPECT_EQ(frames[1].box.lo, (std::array<double, 3>{2, 2, 2}));
  EXPECT_EQ(frames[1].box.hi, (std::array<double, 3>{5, 5, 5}));
}

TEST(Xyz, NumericTypesAndCrlf) {
  std::string text = "2\r\n\r\n3 1 2 3\r\n1 4 5 6\r\n2\r\nsecond\r\n2 0 0 0\r\n1 1 1 1\r\n";
  auto frames = read_all(temp().write("num.xyz", text));
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].type, (std::vector<int32_t>{3, 1}));
  EXPECT_EQ(frames[1].type, (std::vector<int32_t>{2, 1}));
  expect_pos(frames[0], 1, 4, 5, 6);
}

TEST(Xyz, ExtendedLattice) {
  std::string text =
      "2\nLattice=\"10.0 0.0 0.0 0.0 12.0 0.0 0.0 0.0 14.0\" Properties=species:S:1:pos:R:3 "
      "pbc=\"T F T\" time=1.5\n"
      "Si 1 2 3\nSi 4 5 6\n"
      "1\nlattice=\"2 0 0 0 3 0 0 0 4\"\nSi 1 1 1\n";
  auto frames = read_all(temp().write("ext.xyz", text));
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_TRUE(frames[0].has_box);
  EXPECT_EQ(frames[0].box.lo, (std::array<double, 3>{0, 0, 0}));
  EXPECT_EQ(frames[0].box.hi, (std::array<double, 3>{10, 12, 14}));
  EXPECT_EQ(frames[0].box.periodic, (std::array<bool, 3>{true, false, true}));
  EXPECT_TRUE(frames[1].has_box);
  EXPECT_EQ(frames[1].box.hi, (std::array<double, 3>{2, 3, 4}));
  EXPECT_EQ(frames[1].box.periodic, (std::array<bool, 3>{false, false, false}));  // no pbc key
}

TEST(Xyz, TriclinicLatticeKeepsItsTilt) {
  // a = (10, 0, 0), b = (2, 8, 0), c = (-1, 1.5, 6): LAMMPS's xy 2, xz -1, yz 1.5.
  auto frames =
      read_all(temp().write("tri.xyz", "1\nLattice=\"10 0 0 2 8 0 -1 1.5 6\"\nSi 1 1 1\n"));
  ASSERT_EQ(frames.size(), 1u);
  const osao::Box& b = frames[0].box;
  EXPECT_EQ(b.tilt, (std::array<double, 3>{2, -1, 1.5}));
  EXPECT_EQ(b.lo, (std::array<double, 3>{-1, 0, 0}));
  EXPECT_EQ(b.hi, (std::array<double, 3>{12, 9.5, 6}));
  EXPECT_EQ(b.corner(7), (std::array<double, 3>{11, 9.5, 6}));
  // Not in that form (a not along x): its bounding box, untilted.
  frames = read_all(temp().write("gen.xyz", "1\nLattice=\"8 6 0 0 10 0 0 0 5\"\nSi 1 1 1\n"));
  EXPECT_FALSE(frames[0].box.triclinic());
  EXPECT_EQ(frames[0].box.hi, (std::array<double, 3>{8, 16, 5}));
}

// Origin="x y z" (OVITO writes it beside Lattice) is the cell's corner: a LAMMPS box from -5 to
// 5 was drawn from 0 to 10, half its atoms outside it (and wrapped where periodic).
TEST(Xyz, AnOriginIsTheCellsCorner) {
  auto frames = read_all(temp().write(
      "origin.xyz",
      "2\nLattice=\"10 0 0 0 10 0 0 0 10\" Origin=\"-5 -5 -5\" Properties=species:S:1:pos:R:3 "
      "pbc=\"T T T\"\nAr -4 -4 -4\nAr 4 4 4\n"));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].box.lo, (std::array<double, 3>{-5, -5, -5}));
  EXPECT_EQ(frames[0].box.hi, (std::array<double, 3>{5, 5, 5}));
  frames = read_all(temp().write(
      "tri_origin.xyz", "1\nLattice=\"10 0 0 2 8 0 -1 1.5 6\" Origin=\"1 2 3\"\nSi 1 1 1\n"));
  EXPECT_EQ(frames[0].box.corner(0), (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(frames[0].box.corner(7), (std::array<double, 3>{12, 11.5, 9}));
  frames = read_all(temp().write("gen_origin.xyz",
                                 "1\nLattice=\"8 6 0 0 10 0 0 0 5\" Origin=\"1 2 3\"\nSi 1 1 1\n"));
  EXPECT_EQ(frames[0].box.lo, (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(frames[0].box.hi, (std::array<double, 3>{9, 18, 8}));
  expect_parse_error("bad_origin.xyz", "1\nLattice=\"1 0 0 0 1 0 0 0 1\" Origin=\"0 0\"\nH 0 0 0\n",
                     2, "expected 3 numbers in Origin");
}

// i-PI's xyz: the cell as a b c alpha beta gamma in its own unit (the bohr by default, with the
// positions in Angstrom), and the step. Drawn in the positions' unit, triclinic where the angles
// say so; the cell was ignored (the picture framed by the atoms) and the step was the index.
TEST(Xyz, IPiCellAndStepAreRead) {
  auto frames = read_all(temp().write(
      "ipi.xyz",
      "2\n# CELL(abcABC):   10.00000    20.00000    30.00000    90.00000    90.00000    "
      "90.00000  Step:         400  Bead:       0 positions{angstrom}  cell{atomic_unit}\n"
      "       O  1.0e+00  2.0e+00  3.0e+00\n       H  1.5e+00  2.0e+00  3.0e+00\n"
      "1\n# CELL(abcABC): 10 10 10 90 90 60 Step: 800 Bead: 0 x_centroid{angstrom} "
      "cell{angstrom}\nO 1 1 1\n"));
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].step, 400);
  ASSERT_TRUE(frames[0].has_box);
  EXPECT_FALSE(frames[0].box.triclinic());
  EXPECT_NEAR(frames[0].box.hi[0], 5.29177210903, 1e-9);
  EXPECT_NEAR(frames[0].box.hi[2], 15.8753163271, 1e-9);
  EXPECT_EQ(frames[0].box.periodic, (std::array<bool, 3>{true, true, true}));
  EXPECT_EQ(frames[1].step, 800);
  EXPECT_NEAR(frames[1].box.tilt[0], 5, 1e-9);  // xy = b cos(gamma)
  EXPECT_NEAR(frames[1].box.corner(7)[1], 10 * std::sqrt(0.75), 1e-9);
  expect_parse_error("ipi_unit.xyz", "1\n# CELL(abcABC): 1 1 1 90 90 90 cell{furlong}\nH 0 0 0\n",
                     2, "unknown i-PI length unit 'furlong'");
  expect_parse_error("ipi_short.xyz", "1\n# CELL(abcABC): 1 1 1 90\nH 0 0 0\n", 2,
                     "expected 6 numbers after CELL(abcABC):");
}

TEST(XyzErrors, BadCount) {
  expect_parse_error("x.xyz", "1\nc\nH 0 0 0\nabc\n", 4, "expected an atom count");
  expect_parse_error("x2.xyz", "1\nc\nH 0 0 0\nabc\n", 4, "got 'abc'");
  expect_parse_error("neg.xyz", "1\nc\nH 0 0 0\n-1\n", 4, "got '-1'");
}

TEST(XyzErrors, TruncatedAndCountMismatch) {
  expect_parse_error("t.xyz", "5\ncomment\nH 0 0 0\nH 1 1 1\n", 4,
                     "expected 5 atom lines after line 2, file ends at line 4");
  expect_parse_error("nocomment.xyz", "5\n", 1, "expected a comment line");
  // Count says 3, frame has 2, the next count line turns up as atom 3.
  expect_parse_error("fewer.xyz", "3\nc\nH 0 0 0\nH 1 1 1\n2\nc\nH 0 0 0\nH 1 1 1\n", 5,
                     "expected 3 atom lines after line 2");
  // Count says 1, frame has 2: the second atom line sits where a count should be.
  expect_parse_error("more.xyz", "1\nc\nH 0 0 0\nH 1 1 1\n", 4,
                     "expected an atom count (is the atom count of the previous frame wrong?), "
                     "got 'H 1 1 1'");
}

TEST(XyzErrors, BadFields) {
  expect_parse_error("cols.xyz", "2\nc\nH 0 0 0\nH 1 1\n", 4,
                     "expected at least 4 columns (name x y z), got 3");
  expect_parse_error("num.xyz", "1\nc\nH 0 zz 0\n", 3, "expected a number for y, got 'zz'");
  expect_parse_error("type0.xyz", "1\nc\n0 0 0 0\n", 3, "got '0'");
  expect_parse_error("lat.xyz", "1\nLattice=\"1 0 0 0 1 0 0 0\"\nH 0 0 0\n", 2,
                     "expected 9 numbers in Lattice");
}

TEST(Performance, LargeDumpReadsQuickly) {
  const int n = 200000;
  std::string text = dump_header(0, n, "id type x y z vx vy vz");
  text.reserve(size_t(n) * 60);
  char buf[128];
  for (int i = 0; i < n; ++i) {
    snprintf(buf, sizeof buf, "%d %d %.6f %.6f %.6f 0.1 -0.2 0.3\n", i + 1, i % 3 + 1, i * 1e-4,
             1.0 + i * 1e-5, 2.5);
    text += buf;
  }
  std::string path = temp().write("big.dump", text);
  auto t0 = std::chrono::steady_clock::now();
  auto frames = read_all(path);
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(frames.size(), 1u);
  ASSERT_EQ(frames[0].count(), size_t(n));
  EXPECT_EQ(frames[0].type[n - 1], (n - 1) % 3 + 1);
  EXPECT_NEAR(frames[0].position[3 * (n - 1)], (n - 1) * 1e-4, 1e-6);
  EXPECT_LT(s, 2.0);  // 10x the expected time even at -O0
}

// A LAMMPS data file (write_data's layout) is one frame at step 0 with its box, found by its
// header whatever the file is called.
TEST(LammpsDataFile, IsOneFrameWithItsBoxFoundByItsHeader) {
  const std::string path = temp().write(
      "melt.settings",  // not a name that says what it is
      "LAMMPS data file via write_data, version 29 Oct 2020, timestep = 0\n\n2 atoms\n"
      "2 atom types\n\n0 4 xlo xhi\n0 5 ylo yhi\n0 6 zlo zhi\n\nMasses\n\n1 1\n2 1\n\n"
      "Atoms # atomic\n\n2 2 1 2 3 0 0 0\n1 1 0.5 0.5 0.5 0 0 0\n\nVelocities\n\n1 0 0 0\n"
      "2 0 0 0\n");
  EXPECT_EQ(osao::detect_particle_format(path), ParticleFormat::lammps_data);
  ParticleFileReader r(path);
  ParticleFrame f;
  ASSERT_TRUE(r.next(f));
  EXPECT_EQ(f.step, 0);
  ASSERT_EQ(f.count(), 2u);
  EXPECT_EQ(f.type[0], 1);  // by ID
  expect_pos(f, 1, 1, 2, 3);
  ASSERT_TRUE(f.has_box);
  EXPECT_EQ(f.box.hi[2], 6);
  EXPECT_TRUE(f.box.periodic[0]);
  EXPECT_FALSE(r.next(f));
  // What the data reader refuses comes back as the particle reader's error, with its line.
  expect_parse_error("bad.data", "title\n\n1 atoms\n1 atom types\n\nAtoms # atomic\n\n1 2 0 0 0\n",
                     8, "outside 1..1");
  EXPECT_THROW(ParticleFileReader(path, "c_pe"), ParseError);  // nothing to colour by
}

// The time a file gives is the frame's: a text dump's ITEM: TIME (dump_modify time yes), LAMMPS
// XYZ's "Timestep: N Time: T" (whose step it is, too); none (NaN) where it says nothing.
TEST(ParticleFile, TheTimeAndStepTheFileGivesAreTheFrames) {
  ParticleFrame f;
  ParticleFileReader dump(temp().write(
      "t.dump", "ITEM: TIME\n0.125\n" + dump_header(40, 1, "id type x y z") + "1 1 0 0 0\n" +
                    dump_header(50, 1, "id type x y z") + "1 1 0 0 0\n"));
  ASSERT_TRUE(dump.next(f));
  EXPECT_EQ(f.step, 40);
  EXPECT_EQ(f.time, 0.125);
  ASSERT_TRUE(dump.next(f));
  EXPECT_TRUE(std::isnan(f.time));  // this frame has no ITEM: TIME
  expect_parse_error("badtime.dump", "ITEM: TIME\nsoon\n" + dump_header(1, 0, "id type x y z"), 2,
                     "expected a time (a number) after 'ITEM: TIME'");
  ParticleFileReader xyz(temp().write(
      "t.xyz",
      "1\n Atoms. Timestep: 500 Time: 2.5\nC 0 0 0\n1\n Atoms. Timestep: 600\nC 0 0 0\n"
      "1\nplain comment\nC 0 0 0\n"));
  ASSERT_TRUE(xyz.next(f));
  EXPECT_EQ(f.step, 500);
  EXPECT_EQ(f.time, 2.5);
  ASSERT_TRUE(xyz.next(f));
  EXPECT_EQ(f.step, 600);
  EXPECT_TRUE(std::isnan(f.time));
  ASSERT_TRUE(xyz.next(f));
  EXPECT_EQ(f.step, 2);  // no step given: the frame's index
  // Extended XYZ's Time= key (ASE writes it so; only "Time: T" was read, the label said '?').
  ParticleFileReader ext(
      temp().write("t.extxyz",
                   "1\nLattice=\"5 0 0 0 5 0 0 0 5\" Properties=species:S:1:pos:R:3 Time=0.5\n"
                   "C 0 0 0\n1\nframe time = 1.5e3\nC 0 0 0\n"));
  ASSERT_TRUE(ext.next(f));
  EXPECT_EQ(f.time, 0.5);
  ASSERT_TRUE(ext.next(f));
  EXPECT_EQ(f.time, 1500);
}

// A tilted cell's data file gives LAMMPS's boxlo, boxhi and tilt: it is framed as the dump of the
// same cell is (LammpsDump.TriclinicScaledConversion's), by its bounding box with the tilt kept.
TEST(LammpsDataFile, ATiltedCellIsItsBoundingBoxAsInADump) {
  const std::string path = temp().write(
      "tri.data",
      "LAMMPS data file via write_data\n\n1 atoms\n1 atom types\n\n0 10 xlo xhi\n0 8 ylo yhi\n"
      "0 6 zlo zhi\n2 -1 1.5 xy xz yz\n\nAtoms # atomic\n\n1 1 5 4 3 0 0 0\n");
  ParticleFileReader r(path);
  ParticleFrame f;
  ASSERT_TRUE(r.next(f));
  ASSERT_TRUE(f.has_box);
  EXPECT_EQ(f.box.lo, (std::array<double, 3>{-1, 0, 0}));
  EXPECT_EQ(f.box.hi, (std::array<double, 3>{12, 9.5, 6}));
  EXPECT_EQ(f.box.tilt, (std::array<double, 3>{2, -1, 1.5}));
  EXPECT_EQ(f.box.corner(0), (std::array<double, 3>{0, 0, 0}));
  EXPECT_EQ(f.box.corner(7), (std::array<double, 3>{11, 9.5, 6}));
}

// LAMMPS skips a data file's first line unread, so a blank one is a title too (stock examples
// such as smtbq/data.Alpha have one).
TEST(LammpsDataFile, ABlankTitleLineIsATitle) {
  for (const char* header : {"2 atoms\n1 atom types\n", "1 atom types\n2 atoms\n"}) {
    const std::string path = temp().write(
        "blank.data", std::string("\n\n") + header +
                          "\n0 4 xlo xhi\n0 5 ylo yhi\n0 6 zlo zhi\n\nAtoms # atomic\n\n"
                          "1 1 1 2 3\n2 1 2 2 3\n");
    EXPECT_EQ(osao::detect_particle_format(path), ParticleFormat::lammps_data) << header;
    ParticleFileReader r(path);
    ParticleFrame f;
    ASSERT_TRUE(r.next(f)) << header;
    EXPECT_EQ(f.count(), 2u);
  }
}

// A comment after the atom count ("3 atoms # water"), which read_data takes, is a data file's
// header too: it was refused as no format osao knows, the title line quoted.
TEST(LammpsDataFile, ACommentAfterTheAtomCountIsStillItsHeader) {
  for (const char* title : {"# hand-written\n", "\n"}) {
    const std::string path =
        temp().write("comment.data", std::string(title) +
                                         "2 atoms # count\n1 atom types # one\n\n0 4 xlo xhi # x\n"
                                         "0 5 ylo yhi\n0 6 zlo zhi\n\nAtoms # atomic\n\n"
                                         "1 1 1 2 3\n2 1 2 2 3\n");
    EXPECT_EQ(osao::detect_particle_format(path), ParticleFormat::lammps_data) << title;
    ParticleFileReader r(path);
    ParticleFrame f;
    ASSERT_TRUE(r.next(f)) << title;
    EXPECT_EQ(f.count(), 2u);
    EXPECT_EQ(f.box.hi[0], 4);
  }
  // "2 atoms of water" is no header line.
  EXPECT_THROW(osao::detect_particle_format(temp().write("prose.txt", "t\n2 atoms of water\n")),
               ParseError);
}

// A data file's line is bounded before it is held whole (it was read whole, then measured).
TEST(LammpsDataFile, ALineLongerThan1MiBIsRefusedBeforeItIsReadWhole) {
  expect_parse_error("long.data", "title\n\n1 atoms\n" + std::string(size_t(3) << 20, 'x'), 4,
                     "a line longer than 1 MiB");
}

// `dump custom/gz` and gzip'ed XYZ read as the plain files do, told by content, not by name; a
// .gz cut short is an error that says so, not a shorter run.
TEST(GzipFiles, ReadAsThePlainOnesWhateverTheirName) {
  const std::string dump = dump_header(7, 2, "id type x y z") + "1 1 0 0 0\n2 2 1 2 3\n" +
                           dump_header(8, 2, "id type x y z") + "1 1 0 0 1\n2 2 1 2 4\n";
  for (const char* name : {"run.dump.gz", "run.dump"}) {  // the name does not matter
    ParticleFileReader r(temp().write(name, gzipped(dump)));
    EXPECT_EQ(r.format(), ParticleFormat::lammps_dump);
    ParticleFrame f;
    ASSERT_TRUE(r.next(f));
    EXPECT_EQ(f.step, 7);
    expect_pos(f, 1, 1, 2, 3);
    ASSERT_TRUE(r.next(f));
    expect_pos(f, 1, 1, 2, 4);
    EXPECT_FALSE(r.next(f));
  }
  ParticleFileReader xyz(temp().write("a.xyz.gz", gzipped("1\ncomment\nC 1 2 3\n")));
  EXPECT_EQ(xyz.format(), ParticleFormat::xyz);
  // Two gzip members (`cat a.gz b.gz`, a dump appended to) read as one file, as gzip -dc reads
  // them; what follows the last member that is no gzip is left unread, as zlib's gzread did.
  const std::string second = dump_header(9, 2, "id type x y z") + "1 1 0 0 2\n2 2 1 2 5\n";
  const auto frames =
      read_all(temp().write("two.dump.gz", gzipped(dump) + gzipped(second) + std::string(8, '\0')));
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[2].step, 9);
  expect_pos(frames[2], 1, 1, 2, 5);
  const std::string whole = gzipped(dump);
  const std::string path = temp().write("cut.dump.gz", whole.substr(0, whole.size() / 2));
  try {
    read_all(path);
    ADD_FAILURE() << "a cut .gz read without an error";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("not a whole gzip file"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("<fd:"), std::string::npos) << e.what();  // zlib's name
  }
}

namespace {

// A LAMMPS binary dump frame as LAMMPS writes it (dump_custom.cpp's header_binary and
// write_binary): native byte order, bigint int64. `magic` empty: the old header.
struct BinaryFrame {
  std::string magic = "DUMPCUSTOM";
  int32_t endian = 1, revision = 2;
  int64_t step = 0, natoms = 0;
  int32_t triclinic = 0;
  std::vector<int32_t> boundary = {0, 0, 0, 0, 1, 1};  // pp pp ff
  std::vector<double> bounds = {0, 10, 0, 10, 0, 10}, tilt = {0, 0, 0};
  int32_t size_one = 5;
  std::string units, columns = "id type x y z";
  bool has_time = false;
  std::vector<std::vector<double>> chunks;  // one per rank

  std::string bytes() const {
    std::string b;
    auto put = [&](const auto& v) { b.append(reinterpret_cast<const char*>(&v), sizeof v); };
    auto text = [&](const std::string& s) { put(int32_t(s.size())), b += s; };
    if (!magic.empty()) {
      put(int64_t(-int64_t(magic.size())));
      b += magic;
      put(endian), put(revision);
    }
    put(step), put(natoms), put(triclinic);
    for (int32_t f : boundary) put(f);
    for (double v : bounds) put(v);
    for (int k = 0; k < 3 && triclinic; ++k) put(tilt[k]);
    put(size_one);
    if (!magic.empty() && revision >= 2) {
      text(units);
      put(char(has_time));
      if (has_time) put(1.5);
      text(columns);
    }
    put(int32_t(chunks.size()));
    for (const auto& c : chunks) {
      put(int32_t(c.size()));
      for (double v : c) put(v);
    }
    return b;
  }
};

// Reading `bytes` must fail with a message that names the frame and byte, and says `what`.
void expect_binary_error(const std::string& bytes, const std::string& where,
                         const std::string& what) {
  const std::string path = temp().write("bad.bin", bytes);
  try {
    read_all(path);
    ADD_FAILURE() << "no ParseError for " << what;
  } catch (const ParseError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path + ": " + where, 0), 0u) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

}  // namespace

// The newer header with units, time and column names; a triclinic box; two ranks' chunks (one
// empty), frames after it; color_by a column.
TEST(LammpsBinaryDump, NewHeaderTriclinicChunksAndColumns) {
  BinaryFrame a;
  a.step = 100, a.natoms = 3, a.triclinic = 1, a.size_one = 6;
  a.bounds = {-1, 11, 0, 10, 0, 10}, a.tilt = {1, -1, 0};
  a.units = "lj", a.has_time = true, a.columns = "id type xs ys zs c_pe";
  a.chunks = {{1, 2, 0.5, 0.5, 0.5, -3.5, 2, 1, 0, 0, 0, -4}, {}, {3, 7, 1, 1, 1, 0.25}};
  BinaryFrame b = a;
  b.step = 200, b.units = "", b.natoms = 1, b.chunks = {{9, 1, 0, 0, 0, 1}};
  const std::string path = temp().write("run.bin", a.bytes() + b.bytes());
  EXPECT_EQ(osao::detect_particle_format(path), ParticleFormat::lammps_binary_dump);
  ParticleFileReader r(path, "c_pe");
  ParticleFrame f;
  ASSERT_TRUE(r.next(f));
  EXPECT_EQ(f.step, 100);
  EXPECT_EQ(f.time, 1.5);  // the header's time, for `label "{time}"`
  ASSERT_EQ(f.count(), 3u);
  EXPECT_EQ(f.type, (std::vector<int32_t>{2, 1, 7}));
  // The cell: x from -1 - min(0, 1, -1, 0) = 0 to 11 - max(...) = 10; tilts xy 1, xz -1.
  expect_pos(f, 0, 0.5 * 10 + 0.5 * 1 - 0.5 * 1, 5, 5);
  expect_pos(f, 1, 0, 0, 0);
  expect_pos(f, 2, 10, 10, 10);
  EXPECT_EQ(f.scalar, (std::vector<double>{-3.5, -4, 0.25}));
  EXPECT_TRUE(f.has_box);
  EXPECT_EQ(f.box.tilt, (std::array<double, 3>{1, -1, 0}));
  EXPECT_TRUE(f.box.periodic[0] && f.box.periodic[1] && !f.box.periodic[2]);
  ASSERT_TRUE(r.next(f));
  EXPECT_EQ(f.step, 200);
  EXPECT_EQ(f.count(), 1u);
  EXPECT_FALSE(r.next(f));
}

// Without column names (the old header; revision 1) the values are `dump atom`'s: id type xs ys
// zs [ix iy iz]; another width is refused, saying what would name them.
TEST(LammpsBinaryDump, OldHeaderIsReadAsDumpAtomsLayout) {
  BinaryFrame old;
  old.magic = "", old.natoms = 1, old.size_one = 5, old.chunks = {{1, 2, 0.5, 0.25, 0.1}};
  const std::string path = temp().write("old.bin", old.bytes());
  EXPECT_EQ(osao::detect_particle_format(path), ParticleFormat::lammps_binary_dump);
  std::vector<ParticleFrame> frames = read_all(path);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].type[0], 2);
  expect_pos(frames[0], 0, 5, 2.5, 1);
  old.size_one = 8, old.chunks = {{1, 1, 0.5, 0.5, 0.5, 1, 0, -1}};
  BinaryFrame revision1 = old;
  revision1.magic = "DUMPATOM", revision1.revision = 1;
  frames = read_all(temp().write("old8.bin", old.bytes() + revision1.bytes()));
  ASSERT_EQ(frames.size(), 2u);
  expect_pos(frames[1], 0, 5, 5, 5);
  old.size_one = 4, old.chunks = {{1, 1, 0.5, 0.5}};
  expect_binary_error(old.bytes(), "frame 1 (its header at byte 0)",
                      "no column names (a header before LAMMPS's format revision 2) and 4 values "
                      "per atom; osao reads such a dump as `dump atom`'s id type xs ys zs");
}

// Hostile headers: each refused before anything is allocated for it, naming frame and byte.
TEST(LammpsBinaryDumpErrors, HostileHeadersAndChunks) {
  BinaryFrame f;
  f.natoms = 2, f.chunks = {{1, 1, 0, 0, 0, 2, 1, 1, 1, 1}};
  const std::string good = f.bytes();
  auto with = [&](auto change) {
    BinaryFrame g = f;
    change(g);
    return good + g.bytes();  // the second frame is the bad one: its header at byte good.size()
  };
  const std::string second = "frame 2 (its header at byte " + std::to_string(good.size()) + ")";
  expect_binary_error(with([](BinaryFrame& g) { g.natoms = int64_t(1) << 40; }), second,
                      "expected an atom count between 0 and 2147483647, got 1099511627776");
  expect_binary_error(with([](BinaryFrame& g) { g.natoms = -5; }), second, "got -5");
  expect_binary_error(with([](BinaryFrame& g) { g.size_one = -1; }), second,
                      "expected the values per atom (1 to 100000), got -1");
  expect_binary_error(with([](BinaryFrame& g) { g.magic = std::string(65, 'D'); }), second,
                      "expected a timestep or minus a magic string's length, got -65");
  expect_binary_error(with([](BinaryFrame& g) { g.magic = "DUMPGRID"; }), second,
                      "a binary dump of kind 'DUMPGRID'");
  expect_binary_error(with([](BinaryFrame& g) { g.endian = 0x01000000; }), second,
                      "the other byte order");
  expect_binary_error(with([](BinaryFrame& g) { g.revision = 3; }), second, "format revision 3");
  expect_binary_error(with([](BinaryFrame& g) { g.triclinic = 2; }), second,
                      "a general triclinic box");
  expect_binary_error(with([](BinaryFrame& g) { g.boundary[3] = 7; }), second,
                      "expected a boundary flag 0 to 3 (p f s m), got 7");
  expect_binary_error(with([](BinaryFrame& g) { g.bounds[1] = NAN; }), second,
                      "expected finite bounds xlo xhi with hi >= lo, got 0 nan");
  expect_binary_error(with([](BinaryFrame& g) { g.columns = "id type x y"; }), second,
                      "the header names 4 columns (id type x y) for 5 values per atom");
  expect_binary_error(with([](BinaryFrame& g) { g.columns = "id type a b c"; }), second,
                      "expected position columns x y z");
  expect_binary_error(with([](BinaryFrame& g) {
                        g.chunks = {{1, 1, 0, 0}};
                      }),
                      second,
                      "expected a chunk's value count, a multiple of 5 values per atom, got 4");
  expect_binary_error(with([](BinaryFrame& g) { g.chunks[0].resize(15); }), second,
                      "chunk 1 of 1 holds 3 atoms, past the header's 2 (0 before it)");
  expect_binary_error(with([](BinaryFrame& g) { g.chunks[0].resize(5); }), second,
                      "the frame's 1 chunks hold 1 atoms, and its header says 2");
  expect_binary_error(with([](BinaryFrame& g) { g.chunks[0][6] = 1.5; }), second,
                      "atom 2: expected an atom type (an integer >= 1), got 1.5");
  expect_binary_error(with([](BinaryFrame& g) { g.units = std::string(300, 'u'); }), second,
                      "expected the length of the unit style (0 to 256), got 300");
  // Cut anywhere: in the header, in a chunk.
  for (size_t cut : {good.size() + 5, good.size() + 40, 2 * good.size() - 3}) {
    const std::string whole = good + good;
    expect_binary_error(whole.substr(0, cut), second, "(is it cut short?)");
  }
  // A chunk count of 2^31 - 1 with nothing after it: an end of file, not a loop or a buffer.
  std::string many = good;
  many.replace(good.size() - 4 - 4 - 80, 4, std::string("\xff\xff\xff\x7f", 4));
  expect_binary_error(many, "frame 1", "the file ends where a chunk's value count should be");
}

// Extended XYZ's Properties: species, pos and radius where they are declared, a per-atom value
// for color_by, the other columns skipped by their width whatever their type.
TEST(Xyz, PropertiesSayWhereEachColumnIs) {
  const std::string text =
      "2\nLattice=\"10 0 0 0 10 0 0 0 10\" Properties=id:I:1:species:S:1:force:R:3:pos:R:3:"
      "fixed:L:1:radius:R:1:c_pe:R:1 pbc=\"T T F\"\n"
      "7 Ar 1 2 3 0.5 0.5 0.5 T 0.7 -1.5\n"
      "8 Ne 0 0 0 1.5 2.5 3.5 F 0.9 2\n"
      "1\nProperties=pos:R:3:radii:R:1:c_pe:I:1\n1 1 1 0.3 4\n";
  ParticleFileReader r(temp().write("props.xyz", text), "c_pe");
  ParticleFrame f;
  ASSERT_TRUE(r.next(f));
  ASSERT_EQ(f.count(), 2u);
  expect_pos(f, 0, 0.5, 0.5, 0.5);
  expect_pos(f, 1, 1.5, 2.5, 3.5);
  EXPECT_EQ(f.type, (std::vector<int32_t>{1, 2}));
  EXPECT_EQ(f.radius, (std::vector<double>{0.7, 0.9}));
  EXPECT_EQ(f.scalar, (std::vector<double>{-1.5, 2}));
  EXPECT_TRUE(f.has_box && f.box.periodic[1] && !f.box.periodic[2]);
  ASSERT_TRUE(r.next(f));  // no species: every atom type 1
  EXPECT_EQ(f.type, (std::vector<int32_t>{1}));
  EXPECT_EQ(f.radius, (std::vector<double>{0.3}));
  EXPECT_EQ(f.scalar, (std::vector<double>{4}));
  EXPECT_FALSE(r.next(f));
}

TEST(XyzErrors, BadPropertiesAreRefusedWithTheirText) {
  auto frame = [](const std::string& properties, const std::string& atom = "C 0 0 0") {
    return "1\nProperties=" + properties + "\n" + atom + "\n";
  };
  const std::string triples = "expected Properties=name:type:width:... (type S, R, I or L, width";
  expect_parse_error("p1.xyz", frame("species:S:1:pos:R"), 2, triples);
  expect_parse_error("p2.xyz", frame("species:S:1:pos:X:3"), 2,
                     triples + " 1 to 1000), got 'pos:X:3'");
  expect_parse_error("p3.xyz", frame("species:S:0:pos:R:3"), 2, "got 'species:S:0'");
  expect_parse_error("p4.xyz", frame("species:S:1:pos:R:99999999999"), 2,
                     "got 'pos:R:99999999999'");
  expect_parse_error("p5.xyz", frame("species:S:1:pos:R:2"), 2,
                     "expected pos as R:3 in Properties, got 'pos:R:2'");
  expect_parse_error("p6.xyz", frame("species:S:1:velo:R:3"), 2, "expected pos:R:3 in Properties");
  expect_parse_error("p7.xyz", frame("species:S:1:pos:R:3:radius:S:1", "C 0 0 0 big"), 2,
                     "expected radius as R:1 in Properties, got 'radius:S:1'");
  expect_parse_error("p8.xyz", frame(":S:1:pos:R:3"), 2, "got ':S:1'");
  expect_parse_error("p9.xyz", frame("species:S:1:pos:R:3:q:R:1"), 3,
                     "expected 5 columns (species:S:1:pos:R:3:q:R:1), got 4");
  expect_parse_error("p10.xyz", frame("species:S:1:pos:R:3:r:R:1", "C 0 0 0 1 2"), 3,
                     "expected 5 columns");
  const std::string lacking =
      temp().write("p12.xyz", frame("species:S:1:pos:R:3:q:R:1", "C 0 0 0 1"));
  try {
    ParticleFileReader r(lacking, "c_pe");
    ParticleFrame f;
    r.next(f);
    ADD_FAILURE() << "color_by a property the file lacks";
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()), lacking +
                                         ":2: `color_by c_pe` needs a property 'c_pe' in "
                                         "the Properties of each frame, and this one has "
                                         "species pos q");
  }
  expect_parse_error("p11.xyz", frame("species:S:1:pos:R:3:radius:R:1", "C 0 0 0 wide"), 3,
                     "expected a number for the radius, got 'wide'");
  // color_by needs the property in every frame: a plain XYZ frame has none.
  const std::string path = temp().write(
      "nope.xyz", frame("species:S:1:pos:R:3:c_pe:R:1", "C 0 0 0 1") + "1\n\nC 0 0 0\n");
  ParticleFileReader r(path, "c_pe");
  ParticleFrame f;
  ASSERT_TRUE(r.next(f));
  try {
    r.next(f);
    ADD_FAILURE() << "color_by a property the frame lacks";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find(":5: `color_by c_pe` needs a property 'c_pe' in an "
                                         "extended XYZ comment line"),
              std::string::npos)
        << e.what();
  }
}
