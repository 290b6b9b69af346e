// LAMMPS binary dumps as Debian's lmp writes them (`dump custom` and `dump atom` to *.bin, on
// one rank and on two: a chunk per rank), read against the text dumps of the same run: the
// same frames, number for number.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "test_util.h"
#include "tools/particle_file.h"

namespace osao {
namespace {

std::vector<ParticleFrame> read_all(const std::string& path, const std::string& color_by = "") {
  ParticleFileReader reader(path, color_by);
  std::vector<ParticleFrame> frames;
  ParticleFrame f;
  while (reader.next(f)) frames.push_back(f);
  return frames;
}

// Positions within `tolerance` (0: equal), everything else equal.
void expect_same_frames(const std::vector<ParticleFrame>& a, const std::vector<ParticleFrame>& b,
                        double tolerance, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].step, b[k].step) << what;
    EXPECT_EQ(a[k].type, b[k].type) << what << " frame " << k;
    EXPECT_EQ(a[k].scalar, b[k].scalar) << what << " frame " << k;
    EXPECT_EQ(a[k].box.lo, b[k].box.lo) << what;
    EXPECT_EQ(a[k].box.hi, b[k].box.hi) << what;
    EXPECT_EQ(a[k].box.tilt, b[k].box.tilt) << what;
    EXPECT_EQ(a[k].box.periodic, b[k].box.periodic) << what;
    ASSERT_EQ(a[k].position.size(), b[k].position.size()) << what;
    size_t off = 0;
    for (size_t i = 0; i < a[k].position.size(); ++i)
      off += std::abs(a[k].position[i] - b[k].position[i]) > tolerance;
    EXPECT_EQ(off, 0u) << what << " frame " << k << ": positions that differ";
  }
}

void run_lammps(const std::string& dir, const std::string& launch) {
  std::ofstream(dir + "/in.bin")
      << "units lj\natom_style atomic\nboundary p p m\nlattice fcc 0.8442\n"
         "region box prism 0 4 0 5 0 3 0.5 -0.3 0.2\ncreate_box 2 box\ncreate_atoms 1 box\n"
         "set type 1 type/fraction 2 0.3 123\nmass * 1.0\n"
         "velocity all create 1.0 87287\npair_style lj/cut 2.5\npair_coeff * * 1.0 1.0 2.5\n"
         "fix 1 all nve\n"
         "dump b all custom 10 run.bin id type x y z vx\ndump_modify b units yes time yes\n"
         "dump t all custom 10 run.dump id type x y z vx\n"
         "dump_modify t format float %.17g units yes time yes\n"
         "dump a all atom 10 atom.bin\ndump at all atom 10 atom.dump\n"
         "dump_modify at format line \"%d %d %.17g %.17g %.17g\"\nrun 20\n";
  const std::string command =
      "cd '" + dir + "' && " + launch + " " OSAO_LMP " -in in.bin -log none -screen none";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
}

void expect_binary_equals_text(const std::string& dir) {
  EXPECT_EQ(detect_particle_format(dir + "/run.bin"), ParticleFormat::lammps_binary_dump);
  const auto binary = read_all(dir + "/run.bin", "vx"), text = read_all(dir + "/run.dump", "vx");
  ASSERT_EQ(binary.size(), 3u);
  EXPECT_EQ(binary[0].count(), 240u);
  // x y z as doubles both ways (%.17g): equal.
  expect_same_frames(binary, text, 0, dir + " custom");
  // dump atom writes xs ys zs: the same arithmetic from the same doubles, so equal too.
  expect_same_frames(read_all(dir + "/atom.bin"), read_all(dir + "/atom.dump"), 0, dir + " atom");
}

TEST(LammpsBinaryDump, FramesEqualTheTextDumpsOfTheSameRun) {
  const std::string dir = test::fresh_dir("lammps_binary_1").string();
  run_lammps(dir, "");
  expect_binary_equals_text(dir);
}

#ifdef OSAO_MPIEXEC
TEST(LammpsBinaryDump, TwoRanksWriteTwoChunksAndTheFramesAreTheSame) {
  const std::string dir = test::fresh_dir("lammps_binary_2").string();
  run_lammps(dir, OSAO_MPIEXEC " --allow-run-as-root --oversubscribe -n 2");
  expect_binary_equals_text(dir);
  // Two ranks: two chunks in each frame's atoms (the count after the header's last field).
  std::ifstream in(dir + "/atom.bin", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t columns = bytes.find("id type xs ys zs") + 16;
  ASSERT_LT(columns + 4, bytes.size());
  EXPECT_EQ(int(bytes[columns]), 2) << "chunks in the first frame";
}
#endif

}  // namespace
}  // namespace osao
