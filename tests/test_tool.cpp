// osao-render as a user runs it: files in, images out, and clear messages when something is
// wrong, never a crash.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "api_util.h"
#include "test_util.h"

namespace osao {
namespace {

namespace fs = std::filesystem;

struct ToolRun {
  int status;
  std::string output;  // stdout and stderr
};

// `input`: where standard input comes from (a redirection); a pipe into the tool goes in `env`
// ("cat f |") with `input` empty.
ToolRun run_tool(const std::string& env, const std::string& args,
                 const std::string& input = "</dev/null") {
  // One log per test: ctest -j runs them side by side.
  std::string log =
      test::output_path(std::string("tool.") +
                        ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".log");
  std::string command = env + " " OSAO_RENDER_TOOL " " + args + " > " + log + " 2>&1 " + input;
  int rc = std::system(command.c_str());
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, text.str()};
}

void write_dump(const fs::path& path, int frames, int first_step = 0) {
  std::ofstream f(path);
  for (int s = 0; s < frames; ++s) {
    f << "ITEM: TIMESTEP\n" << first_step + s * 100 << "\nITEM: NUMBER OF ATOMS\n27\n";
    f << "ITEM: BOX BOUNDS pp pp ff\n0 3\n0 3\n0 3\nITEM: ATOMS id type x y z\n";
    for (int i = 0; i < 27; ++i)
      f << i + 1 << " " << 1 + i % 2 << " " << 0.5 + i % 3 << " " << 0.5 + (i / 3) % 3 << " "
        << 0.5 + i / 9 + 0.01 * s << "\n";
  }
}

// A dump's cell tilted by many edges is drawn and said once, by thousands refused frame by frame,
// as a live run's (osao-render said nothing: a speck, or at 1e20 a black picture).
TEST(Tool, ADumpsCellTiltedByManyEdgesIsSaidOnceOrRefused) {
  fs::path d = test::fresh_dir("tool_tilt");
  for (const char* xy : {"40", "1e20"}) {
    const double t = std::atof(xy);
    std::ofstream f(d / "t.dump");
    for (int s = 0; s < 2; ++s) {
      f << "ITEM: TIMESTEP\n" << s << "\nITEM: NUMBER OF ATOMS\n2\n";
      f << "ITEM: BOX BOUNDS xy xz yz pp pp pp\n0 " << 4 + t << " " << xy << "\n0 4 0\n0 4 0\n";
      f << "ITEM: ATOMS id type x y z\n1 1 1 1 1\n2 1 2 2 2\n";
    }
    f.close();
    ToolRun r = run_tool(
        "", (d / "t.dump").string() + " size 64 48 output '" + (d / "o.*.png").string() + "'");
    EXPECT_EQ(r.status, 0) << r.output;
    auto count = [&](const std::string& what) {
      size_t n = 0;
      for (size_t at = r.output.find(what); at != std::string::npos;
           at = r.output.find(what, at + 1))
        ++n;
      return n;
    };
    if (t < 100) {
      EXPECT_EQ(count("the cell's tilt is more than 5 edges (xy 40 against an edge of 4)"), 1u)
          << r.output;
    } else {
      EXPECT_EQ(count("the cell's tilt is more than 10000 edges (xy 1e+20"), 2u) << r.output;
      EXPECT_EQ(count("the frame is not drawn"), 2u) << r.output;
    }
    fs::remove_all(d / "o.jsonl"), fs::remove(d / "t.dump");
    for (const auto& e : fs::directory_iterator(d)) fs::remove_all(e.path());
  }
}

TEST(Tool, RendersEveryFrameOfADump) {
  fs::path d = test::fresh_dir("tool_frames");
  write_dump(d / "a.dump", 3);
  ToolRun r = run_tool("", (d / "a.dump").string() + " size 96 64 ao vertex output '" +
                               (d / "out" / "img.*.png").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* name : {"img.000000000.png", "img.000000100.png", "img.000000200.png"}) {
    const test::Picture p = test::read_picture(d / "out" / name);
    ASSERT_GT(p.width, 0) << name << "\n" << r.output;
    EXPECT_EQ(p.width, 96);
    EXPECT_EQ(p.height, 64);
  }
  EXPECT_NE(r.output.find("step 200: 27 particles"), std::string::npos) << r.output;
}

// `every N` picks the frames whose step is a multiple of N (it was read and ignored).
TEST(Tool, EveryNDrawsTheStepsThatAreMultiplesOfN) {
  fs::path d = test::fresh_dir("tool_every");
  write_dump(d / "a.dump", 5);  // steps 0, 100, ..., 400
  ToolRun r = run_tool("", (d / "a.dump").string() + " size 32 32 every 200 output '" +
                               (d / "img.*.png").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  for (int step : {0, 100, 200, 300, 400}) {
    char name[32];
    std::snprintf(name, sizeof name, "img.%09d.png", step);
    EXPECT_EQ(fs::exists(d / name), step % 200 == 0) << name << "\n" << r.output;
  }
}

// A dump whose particles all lie in one plane (a 2-D run's: z = 0 in a box of any thickness) is
// drawn as fix osao draws a 2-D run, from above and framed by the box, unless `view` says
// otherwise; it was drawn as a small tilted sheet.
TEST(Tool, APlanarDumpIsDrawnAsA2DRunFromAbove) {
  fs::path d = test::fresh_dir("tool_planar");
  {
    std::ofstream f(d / "flat.dump");
    f << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n20\n";
    f << "ITEM: BOX BOUNDS pp pp pp\n0 10\n0 4\n-5 5\nITEM: ATOMS id type x y z\n";
    for (int i = 0; i < 20; ++i)
      f << i + 1 << " 1 " << 0.5 + i % 10 << " " << 1 + 2 * (i / 10) << " 0\n";
  }
  const std::string in = (d / "flat.dump").string() + " size 80 60 ao off output '";
  auto png = [](const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  };
  ToolRun r = run_tool("", in + (d / "auto.*.png").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("every particle lies in one plane (z = 0): drawn as a 2-D run"),
            std::string::npos)
      << r.output;
  ASSERT_EQ(run_tool("", in + (d / "top.*.png").string() + "' view 0 0 up 0 1 0 zoom box").status,
            0);
  ASSERT_EQ(run_tool("", in + (d / "side.*.png").string() + "' view 60 30").status, 0);
  const std::string automatic = png(d / "auto.000000000.png");
  ASSERT_FALSE(automatic.empty());
  EXPECT_EQ(automatic, png(d / "top.000000000.png"));
  EXPECT_NE(automatic, png(d / "side.000000000.png"));  // the user's view wins
  write_dump(d / "a.dump", 1);                          // not planar: no such note
  r = run_tool("",
               (d / "a.dump").string() + " size 32 32 output '" + (d / "a.*.png").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("one plane"), std::string::npos) << r.output;
}

// XYZ names that are all elements (ASE's extxyz: Cu, O) draw their types in the elements' colours
// and sizes, as .gro and .pdb do; labels (C1, C2) stay plain types.
TEST(Tool, XyzElementsAreDrawnAsElements) {
  fs::path d = test::fresh_dir("tool_xyz_elements");
  std::ofstream(d / "cu.xyz")
      << "3\nLattice=\"6 0 0 0 6 0 0 0 6\"\nCu 0 0 0\nCu 1.8 0 1\nO 0 1.8 2\n";
  std::ofstream(d / "lab.xyz") << "2\nplain\nC1 0 0 0\nC2 1 1 1\n";
  ToolRun r = run_tool(
      "", (d / "cu.xyz").string() + " size 32 32 output '" + (d / "cu.*.png").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("type 1 is Cu (drawn in its element's colour and size)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("type 2 is O (drawn"), std::string::npos) << r.output;
  r = run_tool(
      "", (d / "lab.xyz").string() + " size 32 32 output '" + (d / "lab.*.png").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("type 1 is"), std::string::npos) << r.output;
}

// A text dump's element column without a type column (`dump custom ... id element x y z`,
// dump_modify element Cu O) is drawn as the same dump by type with `element Cu O`, each
// element said. It was drawn all type 1.
TEST(Tool, ADumpsElementColumnIsDrawnAsItsElements) {
  fs::path d = test::fresh_dir("tool_dump_elements");
  for (const char* column : {"element", "type"}) {
    std::ofstream f(d / (std::string(column) + ".dump"));
    f << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n4\nITEM: BOX BOUNDS pp pp pp\n0 6\n0 6\n"
      << "0 6\nITEM: ATOMS id " << column << " x y z\n";
    const char* names[] = {"Cu", "O", "Cu", "O"};
    for (int i = 0; i < 4; ++i)
      f << i + 1 << " "
        << (column[0] == 'e' ? names[i]
            : i % 2          ? "2"
                             : "1")
        << " " << 1 + i << " " << 1 + (i % 2) * 2 << " " << 1 + i / 2 << "\n";
  }
  const std::string look = " size 64 64 ao off output '";
  ToolRun r = run_tool("", (d / "element.dump").string() + look + (d / "e.*.png").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("type 1 is Cu (drawn in its element's colour and size)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("type 2 is O (drawn"), std::string::npos) << r.output;
  r = run_tool("", (d / "type.dump").string() + look + (d / "t.*.png").string() + "' element Cu O");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto want = test::pixels(d / "t.000000000.png");
  ASSERT_FALSE(want.empty());
  EXPECT_TRUE(test::pixels(d / "e.000000000.png") == want);
}

// An XYZ name that is an element is drawn as its element wherever it first appears: in a later
// frame, in a later file (a name keeps its type file to file), from a pipe; a label among them
// stays a plain type. Only a first frame of all elements was, and a later name was a plain type.
// The pictures are those of the same atoms by number with `element Cu O Fe` (not in a plane: a
// pipe's first frame is not read ahead for the 2-D rule).
TEST(Tool, XyzNamesAreElementsWhereverTheyFirstAppear) {
  fs::path d = test::fresh_dir("tool_xyz_later_elements");
  const std::string cell = " Lattice=\"6 0 0 0 6 0 0 0 6\"\n";
  std::ofstream(d / "a.xyz") << "2\nTimestep: 0" << cell << "Cu 1 1 1\nCu 3 1 2\n"
                             << "2\nTimestep: 1" << cell << "Cu 1 1 1\nO 3 1.5 2\n";
  std::ofstream(d / "b.xyz") << "4\nTimestep: 2" << cell
                             << "Fe 1 1 1\nO 3 1 2\nX1 1 3 3\nCu 3 3 4\n";
  std::ofstream(d / "a1.xyz") << "2\nTimestep: 0" << cell << "1 1 1 1\n1 3 1 2\n"
                              << "2\nTimestep: 1" << cell << "1 1 1 1\n2 3 1.5 2\n";
  std::ofstream(d / "b1.xyz") << "4\nTimestep: 2" << cell << "3 1 1 1\n2 3 1 2\n4 1 3 3\n1 3 3 4\n";
  const std::string look = " size 64 64 view 0 0 ao off output '";
  ToolRun r = run_tool("", (d / "a.xyz").string() + " " + (d / "b.xyz").string() + look +
                               (d / "n.*.png").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* said : {"type 1 is Cu (drawn", "type 2 is O (drawn", "type 3 is Fe (drawn"})
    EXPECT_NE(r.output.find(said), std::string::npos) << said << "\n" << r.output;
  EXPECT_EQ(r.output.find("is X1"), std::string::npos) << r.output;
  ToolRun numbered = run_tool("", (d / "a1.xyz").string() + " " + (d / "b1.xyz").string() + look +
                                      (d / "t.*.png").string() + "' element Cu O Fe");
  ASSERT_EQ(numbered.status, 0) << numbered.output;
  ToolRun piped = run_tool("cat '" + (d / "a.xyz").string() + "' |",
                           "-" + look + (d / "p.*.png").string() + "'", "");
  ASSERT_EQ(piped.status, 0) << piped.output;
  for (const char* step : {"000000000", "000000001", "000000002"}) {
    const auto want = test::pixels(d / ("t." + std::string(step) + ".png"));
    ASSERT_FALSE(want.empty()) << step;
    EXPECT_EQ(test::pixels(d / ("n." + std::string(step) + ".png")), want) << step;
    if (std::string(step) != "000000002")
      EXPECT_EQ(test::pixels(d / ("p." + std::string(step) + ".png")), want) << "piped " << step;
  }
}

// Ctrl-C or TERM: the frame being drawn is finished, the stream closed as at the end (no hidden
// temporary file, no lock; the manifest lists the frames written), and the tool ends by the
// signal (143 for TERM). It was killed mid-write. TERM: a background job ignores SIGINT, and
// the tool leaves an ignored signal ignored. A signal passed on twice at once (timeout, srun)
// is one.
TEST(Tool, AnInterruptFinishesTheFrameAndClosesTheStream) {
  fs::path d = test::fresh_dir("tool_interrupt");
  write_dump(d / "long.dump", 3000);  // far more frames than are drawn before the signal
  const std::string cd = "cd '" + d.string() + "' && ";
  // Waits at most ~20 s for the first frame (a tool that exits first ends the wait).
  ToolRun r =
      run_tool(cd + "{ ",
               std::string("long.dump size 64 64 output 'f.*.png' & p=$!; n=0; ") +
                   "while [ ! -e f.000000000.png ] && kill -0 $p 2>/dev/null && [ $n -lt 400 ]; " +
                   "do sleep 0.05; n=$((n+1)); done; kill -TERM $p; kill -TERM $p; wait $p; " +
                   "echo \"rc=$?\"; }");
  EXPECT_NE(r.output.find("rc=143"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("stopped by signal 15; the frames written are whole"), std::string::npos)
      << r.output;
  size_t pictures = 0;
  for (const auto& e : fs::directory_iterator(d)) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find("osao-tmp"), std::string::npos) << name;
    EXPECT_EQ(name.find(".lock"), std::string::npos) << name;
    pictures += e.path().extension() == ".png";
  }
  EXPECT_GE(pictures, 1u);
  EXPECT_LT(pictures, 3000u);
  std::ifstream manifest(d / "f.jsonl");
  size_t lines = 0;
  for (std::string line; std::getline(manifest, line);)
    lines += line.find("\"step\"") != std::string::npos;
  EXPECT_EQ(lines, pictures);
}

// Found by a hostile review: `osao-render ... | head -1` was killed by SIGPIPE at the next
// progress line (exit 141), its movie left hidden as a temporary and the stream's lock behind.
// A reader that has gone is said once on stderr; the frames, the movie and the manifest go on.
TEST(Tool, AReaderOfTheProgressLinesThatHasGoneIsNotTheEnd) {
  fs::path d = test::fresh_dir("tool_closed_pipe");
  write_dump(d / "a.dump", 40);
  const fs::path script = d / "run.sh";
  std::ofstream(script) << "cd '" << d.string() << "' && " OSAO_RENDER_TOOL
                        << " a.dump size 64 64 output 'f.*.png' movie m.mp4 fps 10 2>err.txt"
                        << " | head -c 10 >/dev/null; echo \"rc=${PIPESTATUS[0]}\" >rc.txt\n";
  ASSERT_EQ(std::system(("bash '" + script.string() + "'").c_str()), 0);
  std::stringstream rc, err;
  rc << std::ifstream(d / "rc.txt").rdbuf();
  err << std::ifstream(d / "err.txt").rdbuf();
  EXPECT_EQ(rc.str(), "rc=0\n") << err.str();
  EXPECT_NE(err.str().find("cannot write the log screen: Broken pipe"), std::string::npos)
      << err.str();
  EXPECT_GT(fs::exists(d / "m.mp4") ? fs::file_size(d / "m.mp4") : 0, 1000u) << err.str();
  size_t pictures = 0;
  for (const auto& e : fs::directory_iterator(d)) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find("osao-tmp"), std::string::npos) << name;
    EXPECT_EQ(name.find(".lock"), std::string::npos) << name;
    pictures += e.path().extension() == ".png";
  }
  EXPECT_EQ(pictures, 40u) << err.str();
}

// `deck FILE` first among the keywords reads a deck's settings, which the command line's after
// it override (it was an unknown keyword); its errors name the deck's file and line.
TEST(Tool, ADeckFileGivesItsKeywordsAndTheCommandLineOverridesThem) {
  fs::path d = test::fresh_dir("tool_deck");
  write_dump(d / "a.dump", 1);
  std::ofstream(d / "r.deck") << "size 100 80   # a comment\nbackground white\n";
  std::ofstream(d / "bad.deck") << "size 100 80\nbogus 3\n";
  const std::string cd = "cd '" + d.string() + "' && ";
  ToolRun r = run_tool(cd, "a.dump deck r.deck output 'd.*.png'");
  ASSERT_EQ(r.status, 0) << r.output;
  test::Picture p = test::read_picture(d / "d.000000000.png");
  ASSERT_GT(p.width, 0) << r.output;
  EXPECT_EQ(p.width, 100);
  EXPECT_EQ(p.height, 80);
  r = run_tool(cd, "a.dump deck r.deck size 60 40 output 'e.*.png'");
  ASSERT_EQ(r.status, 0) << r.output;
  p = test::read_picture(d / "e.000000000.png");
  ASSERT_GT(p.width, 0) << r.output;
  EXPECT_EQ(p.width, 60);
  auto refused = [&](const std::string& args, const std::string& why) {
    const ToolRun r = run_tool(cd, args);
    EXPECT_EQ(r.status, 2) << args;
    EXPECT_NE(r.output.find(why), std::string::npos) << args << "\n" << r.output;
  };
  refused("a.dump deck bad.deck", "unknown keyword 'bogus' at bad.deck:2:1");
  refused("a.dump deck none.deck", "none.deck");
  refused("a.dump size 32 32 deck r.deck", "before the other keywords: deck FILE");
  std::ofstream(d / "nested.deck") << "size 40 40\ndeck r.deck\n";
  refused("a.dump deck nested.deck", "nested.deck:2:1: a deck file cannot read another");
  refused("deck r.deck a.dump", "give the files first");
}

TEST(Tool, ViewsAndAMovieFromADump) {
  fs::path d = test::fresh_dir("tool_views");
  write_dump(d / "a.dump", 3);
  const bool ffmpeg = std::system("ffmpeg -version >/dev/null 2>&1") == 0;
  ToolRun r = run_tool("", (d / "a.dump").string() + " size 96 64 views top 0 0 orbit 3 output '" +
                               (d / "img.*.png").string() + "'" +
                               (ffmpeg ? " movie " + (d / "m.mp4").string() + " fps 5" : ""));
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* view : {"top", "orbit00", "orbit01", "orbit02"})
    for (const char* step : {"000000000", "000000200"})
      EXPECT_TRUE(fs::exists(d / (std::string("img.") + view + "." + step + ".png")))
          << view << " " << step << "\n"
          << r.output;
  if (ffmpeg) EXPECT_GT(fs::file_size(d / "m.mp4"), 0u);
}

// A dump whose last frame is cut short, as a crashed or still running LAMMPS job leaves it:
// the error stops the replay, and the movie of the frames drawn before it is finished and kept
// (it was deleted with the stream: every frame rendered, no movie).
TEST(Tool, ADumpCutShortKeepsTheMovieOfTheFramesBeforeTheError) {
  if (std::system("ffmpeg -version >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "ffmpeg (Debian package ffmpeg) is not installed";
  fs::path d = test::fresh_dir("tool_cut_movie");
  write_dump(d / "a.dump", 3);
  fs::resize_file(d / "a.dump", fs::file_size(d / "a.dump") - 100);  // the third frame's end
  ToolRun r = run_tool("cd '" + d.string() + "' &&", "a.dump size 64 64 movie m.mp4 fps 24");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("a.dump:"), std::string::npos) << r.output;  // the error, as before
  EXPECT_NE(r.output.find("the movie m.mp4 holds the 2 frames drawn before the error"),
            std::string::npos)
      << r.output;
  ASSERT_TRUE(fs::exists(d / "m.mp4")) << r.output;
  // ffprobe counts the frames by decoding them.
  const std::string probe =
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=nb_read_frames -of csv=p=0 " +
      (d / "m.mp4").string();
  std::string frames;
  if (FILE* p = popen(probe.c_str(), "r")) {
    char buf[64];
    while (std::fgets(buf, sizeof buf, p)) frames += buf;
    pclose(p);
  }
  EXPECT_EQ(frames, "2\n");
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().find("osao-tmp"), std::string::npos) << e.path();
}

// Each input file is a stream of its own: one of whose steps none is drawn (`every`) left its
// stream behind when the next file's opened, an empty manifest and its line in streams.txt.
TEST(Tool, AFileWithNoFrameDrawnLeavesNoStreamWhenTheNextOpens) {
  fs::path d = test::fresh_dir("tool_none_drawn");
  write_dump(d / "a.dump", 2, 100);   // steps 100 and 200
  write_dump(d / "b.dump", 1, 1000);  // step 1000
  ToolRun r = run_tool("cd '" + d.string() + "' &&", "a.dump b.dump size 32 32 every 1000");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(d / "b.000001000.png")) << r.output;
  EXPECT_FALSE(fs::exists(d / "a.jsonl"));
  std::ifstream list(d / "streams.txt");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(list), {}), "b.jsonl\n");
}

TEST(Tool, AFileWhoseNameIsNotUtf8NeedsAnOutputPattern) {
  // Its frames would be named after it, and the manifest names frames in UTF-8 only.
  fs::path d = test::fresh_dir("tool_latin1_name");
  write_dump(d / "caf\xe9.dump", 1, 0);
  ToolRun r = run_tool("cd '" + d.string() + "' &&", "'caf\xe9.dump' size 32 32");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("its name is not UTF-8"), std::string::npos) << r.output;
  EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator()), 1);
  r = run_tool("cd '" + d.string() + "' &&", "'caf\xe9.dump' size 32 32 output 'cafe.*.png'");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(d / "cafe.000000000.png")) << r.output;
}

TEST(Tool, BadParticlesAreSkippedAndSaidPerFrame) {
  fs::path d = test::fresh_dir("tool_bad_particles");
  {
    std::ofstream f(d / "bad.dump");
    for (int s = 0; s < 2; ++s) {
      f << "ITEM: TIMESTEP\n" << s << "\nITEM: NUMBER OF ATOMS\n4\n";
      f << "ITEM: BOX BOUNDS pp pp ff\n0 3\n0 3\n0 3\nITEM: ATOMS id type x y z radius\n";
      f << "1 1 1 1 1 0.5\n2 1 nan 1 1 0.5\n3 2000 2 2 2 -1\n4 2000 2 1 2 0.5\n";
    }
    // And a frame without particles: an empty picture.
    f << "ITEM: TIMESTEP\n2\nITEM: NUMBER OF ATOMS\n0\nITEM: BOX BOUNDS pp pp ff\n0 3\n0 3\n0 "
         "3\nITEM: ATOMS id type x y z radius\n";
  }
  ToolRun r = run_tool(
      "", (d / "bad.dump").string() + " size 64 64 output '" + (d / "f.*.png").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(d / "f.000000001.png"));
  EXPECT_TRUE(fs::exists(d / "f.000000002.png"));
  const std::string said = (d / "bad.dump").string() +
                           " step 1: skipped 2 particles: 1 with a NaN, infinite or huge (>= "
                           "1e30) coordinate, 1 with a radius that is not positive";
  EXPECT_NE(r.output.find(said), std::string::npos) << r.output;
  // The unknown type: once, at step 0.
  EXPECT_NE(r.output.find("step 0: skipped 2 particles"), std::string::npos) << r.output;
  const std::string unknown = "1 particles have a type outside 1..1000";
  size_t first = r.output.find(unknown);
  EXPECT_NE(first, std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("type outside", first + unknown.size()), std::string::npos) << r.output;
}

TEST(Tool, MalformedFileNamesFileAndLine) {
  fs::path d = test::fresh_dir("tool_bad");
  {
    std::ofstream f(d / "bad.dump");
    f << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
         "ITEM: ATOMS id type x y z\n1 1 0.5 0.5\n";
  }
  ToolRun r =
      run_tool("", (d / "bad.dump").string() + " output '" + (d / "x.*.png").string() + "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("bad.dump:10:"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "x.000000000.png"));
}

TEST(Tool, AStarInTheFileNameIsNotASecondStep) {
  fs::path d = test::fresh_dir("tool_star");
  std::ofstream(d / "a*b.xyz") << "1\nframe\nC 0 0 0\n";
  ToolRun r = run_tool("cd '" + d.string() + "' &&", "'a*b.xyz' size 32 32");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(d / "a_b.000000000.png")) << r.output;
}

TEST(Tool, ARefusedFileLeavesNoStreamBehind) {
  fs::path d = test::fresh_dir("tool_refused");
  std::ofstream(d / "notes.txt") << "these are not particles\n";
  ToolRun r =
      run_tool("", (d / "notes.txt").string() + " output '" + (d / "f.*.png").string() + "'");
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_FALSE(fs::exists(d / "f.jsonl")) << r.output;
  EXPECT_FALSE(fs::exists(d / "viewer.html"));
  EXPECT_FALSE(fs::exists(d / "streams.txt"));
  // A stream that draws no frame (no step a multiple of `every`) takes back the directory it
  // made for them too (it stayed, empty).
  write_dump(d / "a.dump", 2, /*first_step=*/1);  // steps 1 and 101
  ToolRun none = run_tool(
      "", (d / "a.dump").string() + " every 7 output '" + (d / "made" / "f.*.png").string() + "'");
  EXPECT_EQ(none.status, 0) << none.output;
  EXPECT_FALSE(fs::exists(d / "made")) << none.output;
}

// '-' reads standard input: a pipe, which cannot be opened again or rewound, so the format and
// gzip are told from the bytes read once. The frames are stdin.*.png, the same pictures as the
// file's own.
TEST(Tool, StandardInputIsReadFromAPipe) {
  fs::path d = test::fresh_dir("tool_stdin");
  write_dump(d / "a.dump", 2);
  const std::string cd = "cd '" + d.string() + "' && ";
  ASSERT_EQ(run_tool(cd, "a.dump size 48 48").status, 0);
  ToolRun r = run_tool(cd + "gzip -c a.dump |", "- size 48 48", "");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* step : {"000000000", "000000100"}) {
    const auto read = [](const fs::path& p) {
      std::ifstream in(p, std::ios::binary);
      return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    };
    const fs::path piped = d / ("stdin." + std::string(step) + ".png");
    ASSERT_TRUE(fs::exists(piped)) << r.output;
    EXPECT_EQ(read(piped), read(d / ("a." + std::string(step) + ".png"))) << step;
  }
  EXPECT_TRUE(fs::exists(d / "stdin.jsonl"));
  std::ofstream(d / "b.xyz") << "2\nplain\nC 0 0 0\nO 1 1 1\n";
  r = run_tool(cd + "cat b.xyz |", "- size 32 32 output 'x.*.png'", "");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(d / "x.000000000.png")) << r.output;
  r = run_tool(cd + "echo junk |", "- - size 32 32", "");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("'-' (standard input) is given twice"), std::string::npos) << r.output;
  // A named pipe (mkfifo; the shell's <(...) is one) is read once, as standard input is: it was
  // refused as "not a readable file".
  // The writer gives up after 20 s should the tool never open the pipe (no hang on a failure).
  r = run_tool(cd + "mkfifo fifo && { timeout 20 sh -c 'gzip -c a.dump > fifo' & } &&",
               "fifo size 48 48");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(d / "fifo.000000100.png")) << r.output;
  r = run_tool(cd, "/dev/zero size 32 32");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("a named pipe, or '-' for standard input"), std::string::npos)
      << r.output;
}

// The shell's process substitution `<(...)` hands the tool a descriptor's name (bash's
// /dev/fd/63): without `output` its frames are stdin.*.png, as standard input's; they were
// 63.*.png. So are any descriptor's (/dev/fd/N of a file) and /dev/stdin; two of them without
// `output` are refused as two files of one name are.
// A frame that has come down a pipe is drawn then, while the writer goes on (it was drawn when
// 256 KiB more had come or the writer closed the pipe: zlib's read waits for its whole request);
// a Ctrl-C or kill (SIGINT is ignored in a background job: TERM here) while the pipe is waited
// on stops at once (it waited for the writer too). The process
// keeps its name through the restart that turns on huge pages (it was "exe": pkill osao-render
// missed it).
TEST(Tool, AFrameFromAPipeIsDrawnWhenItComesAndACtrlCEndsTheWait) {
  // Each input is sent whole, the writer then holding the pipe open for 30 s; each wait below
  // gives up after 20 s at most. `drawn`: the first picture; `cut`: one that must not be drawn.
  struct Case {
    const char* name;
    std::string text;
    const char *drawn, *cut;
  };
  const std::string atom =
      "ATOM      1  C   MOL A   1       1.000   1.000   1.000  1.00  0.00           C\n";
  const std::vector<Case> cases = {
      {"dump", "", "p.000000000.png", nullptr},  // write_dump's
      // 22 bytes: it waited for 96 bytes, or the writer's end.
      {"tiny_xyz", "1\nTimestep: 0\nC 1 1 1\n", "p.000000000.png", nullptr},
      // A model and a part of the next, which the signal cuts: a PDB model ends at the file's
      // end, so the part was drawn as a frame.
      {"cut_pdb", "MODEL        1\n" + atom + atom + "ENDMDL\nMODEL        2\n" + atom,
       "p.000000001.png", "p.000000002.png"},
  };
  for (const Case& c : cases) {
    fs::path d = test::fresh_dir(std::string("tool_pipe_wait_") + c.name);
    if (c.text.empty())
      write_dump(d / "input", 1);
    else
      std::ofstream(d / "input") << c.text;
    const std::string cd = "cd '" + d.string() + "' && ";
    const std::string drawn = c.drawn;
    ToolRun r = run_tool(
        cd + "mkfifo in && { { cat input; exec sleep 30; } > in & w=$!; ",
        "in size 48 48 output 'p.*.png' & p=$!; n=0; while [ ! -e " + drawn +
            " ] && [ $n -lt 400 ]; do sleep 0.05; n=$((n+1)); done; [ -e " + drawn +
            " ] && echo drawn; echo \"name=$(cat /proc/$p/comm)\"; kill -TERM $p; n=0; " +
            "while kill -0 $p 2>/dev/null && [ $n -lt 400 ]; do sleep 0.05; n=$((n+1)); done; " +
            "echo \"waited=$n\"; wait $p; echo \"rc=$?\"; kill $w; }");
    EXPECT_NE(r.output.find("drawn"), std::string::npos) << c.name << "\n" << r.output;
    EXPECT_NE(r.output.find("name=osao-render"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("rc=143"), std::string::npos) << c.name << "\n" << r.output;
    const size_t at = r.output.find("waited=");
    ASSERT_NE(at, std::string::npos) << r.output;
    EXPECT_LT(std::atoi(r.output.c_str() + at + 7), 40) << "a signal took over 2 s\n" << r.output;
    EXPECT_EQ(r.output.find("error"), std::string::npos) << r.output;  // a part frame is no error
    if (c.cut) EXPECT_FALSE(fs::exists(d / c.cut)) << c.name << ": a frame cut short was drawn";
  }
}

// A data file whose header comes down a pipe in parts is read as one (its title, a PDB record
// word, with what had come of its header, read as a PDB: "no frames").
TEST(Tool, ADataFileWhoseHeaderComesInPartsIsADataFile) {
  fs::path d = test::fresh_dir("tool_pipe_data");
  std::ofstream(d / "d.data")
      << "REMARK  water box; atom_style atomic\n\n2 atoms\n1 atom types\n\n0 4 xlo xhi\n"
         "0 4 ylo yhi\n0 4 zlo zhi\n\nAtoms # atomic\n\n1 1 1 1 1\n2 1 2 2 2\n";
  const std::string cd = "cd '" + d.string() + "' && ";
  ToolRun r = run_tool(cd + "{ head -c 40 d.data; sleep 1; tail -c +41 d.data; } |",
                       "- size 32 32 output 'd.*.png'", "");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(d / "d.000000000.png")) << r.output;
}

// `log` says where the progress lines and the summary go, as in a live run: osao-render
// printed them on stdout whatever it said (`log none` too; a log file was never made).
TEST(Tool, TheLogSaysWhereTheProgressLinesGo) {
  fs::path d = test::fresh_dir("tool_log");
  write_dump(d / "a.dump", 2);
  const std::string cd = "cd '" + d.string() + "' && ";
  ToolRun r = run_tool(cd, "a.dump size 32 32 log none");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("step 100:"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("drawn of"), std::string::npos) << r.output;
  r = run_tool(cd, "a.dump size 32 32 log run.log");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("step 100:"), std::string::npos) << r.output;
  std::ifstream in(d / "run.log");
  const std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(log.find("step 100: 27 particles"), std::string::npos) << log;
  EXPECT_NE(log.find("2 frames drawn of 2 read"), std::string::npos) << log;
  r = run_tool(cd, "a.dump size 32 32 log /dev/full");  // the frames go on without it
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("cannot write the log /dev/full"), std::string::npos) << r.output;
  r = run_tool(cd, "a.dump size 32 32 log a.jsonl");
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("is the stream's own a.jsonl"), std::string::npos) << r.output;
  // Nor an input, which it would append to (the dump got the progress lines).
  const auto size = fs::file_size(d / "a.dump");
  r = run_tool(cd, "a.dump size 32 32 log ./a.dump");
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("is the input file 'a.dump'"), std::string::npos) << r.output;
  EXPECT_EQ(fs::file_size(d / "a.dump"), size);
}

TEST(Tool, AProcessSubstitutionsFramesAreNamedAsStandardInputs) {
  if (std::system("command -v bash > /dev/null 2>&1") != 0) GTEST_SKIP() << "no bash";
  fs::path d = test::fresh_dir("tool_process_substitution");
  write_dump(d / "a.dump", 2);
  const std::string cd = "cd '" + d.string() + "' && ";
  ASSERT_EQ(run_tool(cd, "a.dump size 48 48").status, 0);
  const auto read = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  // bash -c 'TOOL <(...) ARGS': the tool is $0, the keywords "$@".
  ToolRun r = run_tool(cd + "bash -c '\"$0\" <(gzip -c a.dump) \"$@\"'", "size 48 48");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* step : {"000000000", "000000100"}) {
    const fs::path piped = d / ("stdin." + std::string(step) + ".png");
    ASSERT_TRUE(fs::exists(piped)) << r.output;
    EXPECT_EQ(read(piped), read(d / ("a." + std::string(step) + ".png"))) << step;
  }
  EXPECT_TRUE(fs::exists(d / "stdin.jsonl"));
  for (const auto& e : fs::directory_iterator(d)) {
    const std::string name = e.path().filename().string();
    EXPECT_FALSE(name[0] >= '0' && name[0] <= '9') << name << " written\n" << r.output;
  }
  fs::remove(d / "stdin.000000000.png");
  r = run_tool(cd, "/dev/fd/7 size 48 48", "7< a.dump");  // a file by its descriptor
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(d / "stdin.000000000.png")) << r.output;
  EXPECT_FALSE(fs::exists(d / "7.000000000.png")) << r.output;
  r = run_tool(cd + "bash -c '\"$0\" <(cat a.dump) <(cat a.dump) \"$@\"'", "size 48 48");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("would both write stdin.*.png"), std::string::npos) << r.output;
}

// A file refused at its first frame, from a pipe or a binary dump cut short, leaves no manifest,
// page or frame behind.
TEST(Tool, ARefusedPipeOrBinaryDumpLeavesNoStreamBehind) {
  fs::path d = test::fresh_dir("tool_refused_binary");
  ToolRun r = run_tool("printf 'not\\033]0;title\\007 particles\\n' |",
                       "- output '" + (d / "f.*.png").string() + "'", "");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("standard input:1: expected 'ITEM: TIMESTEP'"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("got 'not\\x1b]0;title\\x07 particles'"), std::string::npos) << r.output;
  std::string bytes(8, '\0');  // step 0, then 2 atoms and no more of the header
  bytes += std::string("\x02\0\0\0\0\0\0\0", 8) + std::string(28, '\0');
  bytes += std::string(48, '\0');
  std::ofstream(d / "cut.bin", std::ios::binary) << bytes;
  r = run_tool("", (d / "cut.bin").string() + " output '" + (d / "g.*.png").string() + "'");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("cut.bin: frame 1 (its header at byte 0), byte 92: the file ends where "
                          "the values per atom should be"),
            std::string::npos)
      << r.output;
  for (const char* left : {"f.jsonl", "g.jsonl", "viewer.html", "streams.txt"})
    EXPECT_FALSE(fs::exists(d / left)) << left;
  EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator()), 1);  // cut.bin
}

using test::kSanitized;

// Under `ulimit -v 3000000` `size 4096 4096 samples 16` ended in std::bad_alloc mid-draw: the
// library refused such decks at set-up, osao-render did not. Now both weigh the pictures with
// one check (config/memory_budget.h), before anything is drawn or written.
TEST(Tool, PicturesThatCannotFitAreRefusedBeforeRendering) {
  if (kSanitized) GTEST_SKIP() << "an address-space limit under AddressSanitizer";
  fs::path d = test::fresh_dir("tool_memory");
  write_dump(d / "a.dump", 1);
  ToolRun r = run_tool("ulimit -v 3000000;", (d / "a.dump").string() +
                                                 " size 4096 4096 samples 16 output '" +
                                                 (d / "f.*.png").string() + "'");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("size 4096 4096 with samples 16 holds about"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("lower size or samples"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "f.jsonl"));
}

// Out of descriptors (`ulimit -n`; prlimit sets it after the shell redirected the output) at
// any point of the set-up: the run said "Too many open
// files" and left its manifest, list and page (or its lock file) behind. Now it says to raise
// the limit, and the stream takes back what it made; with enough descriptors it runs.
TEST(Tool, OutOfDescriptorsAtSetUpLeavesNothingAndSaysToRaiseTheLimit) {
  if (kSanitized) GTEST_SKIP() << "a descriptor limit under the sanitizers' runtimes";
  const bool movie = std::system("ffmpeg -version >/dev/null 2>&1") == 0;
  fs::path d = test::fresh_dir("tool_nofile");
  write_dump(d / "a.dump", 1);
  // With a device named (OSAO_EGL_DEVICE) the driver's shortage showed as "EGL lists no
  // devices" (found by bench/gpu.sh, which names one for every test). A device named by the
  // environment stays named; NVIDIA's driver opens more descriptors than Mesa's.
  const char* named = std::getenv("OSAO_EGL_DEVICE");
  for (const std::string device :
       {std::string(), "OSAO_EGL_DEVICE=" + std::string(named ? named : "0") + " "}) {
    bool ran = false;
    for (int n = 5; n <= 64 && !ran; ++n) {
      const fs::path out = d / ("out" + std::to_string(n) + (device.empty() ? "" : "d"));
      ToolRun r =
          run_tool(device + "prlimit --nofile=" + std::to_string(n) + " --",
                   (d / "a.dump").string() + " size 32 32 output '" + (out / "f.*.png").string() +
                       "'" + (movie ? " movie " + (out / "m.mp4").string() + " fps 10" : ""));
      ran = r.status == 0;
      if (ran) {
        EXPECT_TRUE(fs::exists(out / "f.000000000.png")) << device << n << ": " << r.output;
        continue;
      }
      EXPECT_NE(r.output.find("(ulimit -n); raise that limit"), std::string::npos)
          << device << n << ": " << r.output;
      if (fs::exists(out))
        for (const auto& left : fs::directory_iterator(out))
          ADD_FAILURE() << device << n << ": " << left.path();
    }
    EXPECT_TRUE(ran) << device << "no run with up to 64 descriptors";
  }
}

TEST(Tool, AFileSizeLimitSkipsFramesAndTheProcessLives) {
  // Under `ulimit -f` (RLIMIT_FSIZE, as batch systems set it) a frame past the limit once ended
  // the process with SIGXFSZ; now it is a write error, as a full disk is.
  fs::path d = test::fresh_dir("tool_fsize");
  write_dump(d / "a.dump", 2);
  ToolRun r =
      run_tool("ulimit -f 64;", (d / "a.dump").string() + " size 640 480 compression 0 output '" +
                                    (d / "f.*.png").string() + "'");
  EXPECT_NE(r.status, -1) << "killed by a signal: " << r.output;
  EXPECT_NE(r.output.find("File too large"), std::string::npos) << r.output;
  for (const auto& f : fs::directory_iterator(d))
    EXPECT_EQ(f.path().filename().string().find("osao-tmp"), std::string::npos) << f.path();
}

TEST(Tool, BadKeywordIsRefusedBeforeRendering) {
  fs::path d = test::fresh_dir("tool_keyword");
  write_dump(d / "a.dump", 1);
  ToolRun r = run_tool("", (d / "a.dump").string() + " zom 2");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("did you mean 'zoom'"), std::string::npos) << r.output;
  // A file that is not there is said so.
  ToolRun missing = run_tool("", (d / "nosuch.dump").string());
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.output.find("nosuch.dump' does not exist"), std::string::npos)
      << missing.output;
  // A mistyped option is one (it was said as a file that does not exist).
  ToolRun option = run_tool("", "--topolgy a.gro " + (d / "a.dump").string());
  EXPECT_EQ(option.status, 2);
  EXPECT_NE(option.output.find("unknown option --topolgy; did you mean --topology?"),
            std::string::npos)
      << option.output;
}

// Issue 15: an argument too long for a file name threw std::filesystem_error out of main.
TEST(Tool, AnArgumentTooLongForAFileNameIsAnErrorNotACrash) {
  ToolRun r = run_tool("", std::string(5000, 'a'));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("is not a readable file"), std::string::npos) << r.output.substr(0, 200);
}

// osao-render leaves a stream like a live run: a manifest listing every frame, and the page.
TEST(Tool, AReplayedDumpGetsAManifestAndTheViewerPage) {
  fs::path d = test::fresh_dir("tool_manifest");
  write_dump(d / "a.dump", 2);
  ToolRun r = run_tool("", (d / "a.dump").string() + " size 32 32 output '" +
                               (d / "out" / "f.*.png").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(test::manifest_files(d / "out"),
            (std::vector<std::string>{"f.000000000.png", "f.000000100.png"}));
  EXPECT_TRUE(fs::exists(d / "out" / "viewer.html"));
  // Each frame's stage times, by name, as fix osao's manifest has them.
  std::ifstream manifest(d / "out" / "f.jsonl");
  int lines = 0;
  for (std::string line; std::getline(manifest, line); ++lines)
    for (const char* part : {"\"parts\":{\"pack\":", "\"mips\":", "\"cull\":", "\"raster\":"})
      EXPECT_NE(line.find(part), std::string::npos) << part << " in " << line;
  EXPECT_EQ(lines, 2);
}

TEST(Tool, MissingEglDriverIsAClearErrorNotACrash) {
  fs::path d = test::fresh_dir("tool_egl");
  write_dump(d / "a.dump", 1);
  // glvnd finds no vendor library: no EGL display can be opened. With a device named
  // (OSAO_EGL_DEVICE, as bench/gpu.sh runs the tests) the message still says what to install.
  const std::string no_vendor = "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent/vendor.json";
  for (const std::string& env : {no_vendor, "OSAO_EGL_DEVICE=0 " + no_vendor}) {
    ToolRun r =
        run_tool(env, (d / "a.dump").string() + " output '" + (d / "x.*.png").string() + "'");
    EXPECT_EQ(r.status, 1) << env << "\n" << r.output;
    EXPECT_NE(r.output.find("libegl-mesa0"), std::string::npos) << env << "\n" << r.output;
    if (env != no_vendor)
      EXPECT_NE(r.output.find("OSAO_EGL_DEVICE asks for EGL device 0"), std::string::npos)
          << r.output;
    EXPECT_FALSE(fs::exists(d / "x.000000000.png"));
  }
}

// color_by COLUMN reads that column of the dump: by x, grey from 0.5 to 2.5, seen from above
// with x to the right, the spheres go from black on the left to white on the right.
TEST(Tool, ColorByADumpColumn) {
  fs::path d = test::fresh_dir("tool_color_by");
  write_dump(d / "a.dump", 1);
  ToolRun r = run_tool("", (d / "a.dump").string() +
                               " size 90 90 view 0 0 up 0 1 0 box no ao off background blue "
                               "shade color color_by x grey 0.5 2.5 output '" +
                               (d / "f.*.png").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  auto px = test::pixels(d / "f.000000000.png");
  ASSERT_EQ(px.size(), 90u * 90u * 3u);
  // The mean red of the sphere pixels (not the blue background) in each third of their span.
  int lo = 90, hi = -1;
  auto sphere = [&](int i) { return px[i * 3 + 2] != 255 || px[i * 3] != 0; };
  for (int i = 0; i < 90 * 90; ++i)
    if (sphere(i)) lo = std::min(lo, i % 90), hi = std::max(hi, i % 90);
  ASSERT_LT(lo, hi) << "no spheres drawn";
  double sum[3] = {0, 0, 0}, n[3] = {0, 0, 0};
  for (int i = 0; i < 90 * 90; ++i) {
    if (!sphere(i)) continue;
    int third = std::min(2, 3 * (i % 90 - lo) / (hi - lo + 1));
    sum[third] += px[i * 3], n[third] += 1;
  }
  for (int k = 0; k < 3; ++k) ASSERT_GT(n[k], 0) << k;
  EXPECT_LT(sum[0] / n[0], 60);
  EXPECT_GT(sum[1] / n[1], sum[0] / n[0] + 50);
  EXPECT_GT(sum[2] / n[2], sum[1] / n[1] + 50);
  EXPECT_GT(sum[2] / n[2], 170);  // near the map's white end (a halved scale reached its middle)

  // `auto`: the range from the first frame, said once; the same picture as its numbers given.
  ToolRun automatic =
      run_tool("", (d / "a.dump").string() +
                       " size 90 90 view 0 0 up 0 1 0 box no ao off background blue "
                       "shade color color_by x grey auto output '" +
                       (d / "auto.*.png").string() + "'");
  ASSERT_EQ(automatic.status, 0) << automatic.output;
  EXPECT_NE(automatic.output.find("step 0: color_by x auto: range "), std::string::npos)
      << automatic.output;
  EXPECT_FALSE(test::pixels(d / "auto.000000000.png").empty());

  ToolRun missing = run_tool("", (d / "a.dump").string() + " color_by c_pe viridis 0 1 output '" +
                                     (d / "g.*.png").string() + "'");
  EXPECT_NE(missing.status, 0);
  EXPECT_NE(
      missing.output.find("`color_by c_pe` needs a column 'c_pe', and this dump has id type x "
                          "y z; dump it, or colour by one of those"),
      std::string::npos)
      << missing.output;
}

}  // namespace
}  // namespace osao

namespace osao {
namespace {

// A chain of 6 atoms as a LAMMPS data file with its bonds, and the same atoms as a dump in
// another order (id column) and without ids.
void write_chain(const fs::path& d) {
  std::ofstream data(d / "chain.data");
  data << "chain\n\n6 atoms\n5 bonds\n2 atom types\n\n0 8 xlo xhi\n0 4 ylo yhi\n0 4 zlo zhi\n\n"
          "Atoms # bond\n\n";
  for (int i = 0; i < 6; ++i)
    data << i + 1 << " 1 " << 1 + i % 2 << " " << 1 + 1.2 * i << " " << 2 + 0.5 * (i % 2) << " 2\n";
  data << "\nBonds\n\n";
  for (int i = 0; i < 5; ++i) data << i + 1 << " 1 " << i + 1 << " " << i + 2 << "\n";
  data.close();
  std::ofstream dump(d / "chain.dump"), bare(d / "bare.dump");
  for (std::ofstream* f : {&dump, &bare})
    *f << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n6\nITEM: BOX BOUNDS pp pp pp\n0 8\n0 4\n0 "
          "4\nITEM: ATOMS "
       << (f == &dump ? "id " : "") << "type x y z\n";
  for (int i : {3, 0, 5, 1, 4, 2}) {  // not in ID order
    dump << i + 1 << " ";
    for (std::ofstream* f : {&dump, &bare})
      *f << 1 + i % 2 << " " << 1 + 1.2 * i << " " << 2 + 0.5 * (i % 2) << " 2\n";
  }
}

// A data file may list atoms outside the cell; LAMMPS's read_data wraps them into it along the
// periodic axes (image flags or not), and its dump of that step has them there. They were drawn
// where the file gave them, outside the box's outline. Orthogonal and tilted cells: the picture
// of the data file is that of the dump of the wrapped atoms.
TEST(Tool, ADataFilesAtomsOutsideTheCellAreDrawnWhereLammpsPutsThem) {
  fs::path d = test::fresh_dir("tool_data_wrap");
  struct Cell {
    const char* name;
    double xy, xz, yz;
  };
  const double inside[5][3] = {{1, 1, 1}, {9, 2, 3}, {5, 7, 0.5}, {2.5, 4, 5.5}, {7, 6, 3}};
  const int moved[5][3] = {{-1, 0, 0}, {1, 1, 0}, {0, 0, -1}, {1, -1, 2}, {0, 0, 0}};
  for (const Cell& c : {Cell{"ortho", 0, 0, 0}, Cell{"tri", 2, -1, 1.5}}) {
    const std::string name = c.name;
    std::ofstream data(d / (name + ".data")), dump(d / (name + ".dump"));
    data << "LAMMPS data file\n\n5 atoms\n2 atom types\n\n0 10 xlo xhi\n0 8 ylo yhi\n"
            "0 6 zlo zhi\n";
    if (c.xy || c.xz || c.yz) data << c.xy << " " << c.xz << " " << c.yz << " xy xz yz\n";
    data << "\nAtoms # atomic\n\n";
    dump << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n5\n";
    if (c.xy || c.xz || c.yz)
      dump << "ITEM: BOX BOUNDS xy xz yz pp pp pp\n-1 12 2\n0 9.5 -1\n0 6 1.5\n";
    else
      dump << "ITEM: BOX BOUNDS pp pp pp\n0 10\n0 8\n0 6\n";
    dump << "ITEM: ATOMS id type x y z\n";
    for (int i = 0; i < 5; ++i) {
      const double* p = inside[i];
      const int* n = moved[i];  // by a, b and c: (10, 0, 0), (xy, 8, 0), (xz, yz, 6)
      data << i + 1 << " " << 1 + i % 2 << " " << p[0] + 10 * n[0] + c.xy * n[1] + c.xz * n[2]
           << " " << p[1] + 8 * n[1] + c.yz * n[2] << " " << p[2] + 6 * n[2]
           << (i % 2 ? " 0 0 0\n" : "\n");
      dump << i + 1 << " " << 1 + i % 2 << " " << p[0] << " " << p[1] << " " << p[2] << "\n";
    }
    data.close(), dump.close();
    for (const char* kind : {".data", ".dump"}) {
      ToolRun r = run_tool("", (d / (name + kind)).string() + " size 96 80 output '" +
                                   (d / (name + kind + ".*.png")).string() + "'");
      ASSERT_EQ(r.status, 0) << r.output;
    }
    const auto from_data = test::pixels(d / (name + ".data.000000000.png"));
    ASSERT_FALSE(from_data.empty());
    EXPECT_EQ(from_data, test::pixels(d / (name + ".dump.000000000.png"))) << name;
  }
}

TEST(Tool, ADumpTakesTheBondsOfADataFileByItsAtomsIds) {
  fs::path d = test::fresh_dir("tool_bonds");
  write_chain(d);
  const std::string look = " size 120 60 view 0 0 ao off bond atom 0.3";
  ASSERT_EQ(run_tool("", (d / "chain.data").string() + look + " output '" +
                             (d / "data.*.png").string() + "'")
                .status,
            0);
  ToolRun r =
      run_tool("", (d / "chain.dump").string() + " --topology " + (d / "chain.data").string() +
                       look + " output '" + (d / "dump.*.png").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  ToolRun none =
      run_tool("", (d / "bare.dump").string() + " --topology " + (d / "chain.data").string() +
                       look + " output '" + (d / "bare.*.png").string() + "'");
  ASSERT_EQ(none.status, 0) << none.output;
  EXPECT_NE(none.output.find("has no id column: the bonds of"), std::string::npos) << none.output;
  const auto data = test::pixels(d / "data.000000000.png");
  const auto dump = test::pixels(d / "dump.000000000.png");
  const auto bare = test::pixels(d / "bare.000000000.png");
  ASSERT_FALSE(data.empty());
  EXPECT_EQ(dump, data);  // the same atoms and bonds, whatever the dump's order
  EXPECT_NE(bare, data);  // without ids, no bonds
}

// A PDB file's CONECT records are drawn as bonds, its first alternate locations alone (each
// said once); a file without them says it has no bonds, and a label's {time} with no time in
// the file says so once. osao-render said "has no bonds" of a file with CONECT records, drew
// both conformers and drew {time} as '?' without a word.
TEST(Tool, APdbFilesConectRecordsAreItsBonds) {
  fs::path d = test::fresh_dir("tool_conect");
  const std::string tail = "       1.000   2.000   3.000  1.00  0.00           C\n";
  const auto at = [&](int serial, const char* name, double x) {
    char line[96];
    std::snprintf(line, sizeof line,
                  "HETATM%5d %-4s LIG A   1    %8.3f%8.3f%8.3f  1.00  0.00           C\n", serial,
                  name, x, 0.0, 0.0);
    return std::string(line);
  };
  {
    std::ofstream f(d / "lig.pdb");
    f << "MODEL        1\n"
      << at(1, " C1 ", 0) << at(2, " C2 ", 1.5) << at(3, " C3 ", 3)
      << "ATOM      4  CA AALA B   3       6.000   0.000   0.000  0.50  0.00           C\n"
      << "ATOM      5  CA BALA B   3       6.200   0.300   0.000  0.50  0.00           C\n"
      << "ENDMDL\nCONECT    1    2\nCONECT    2    1    3\nCONECT    3    2\nEND\n";
    std::ofstream g(d / "plain.pdb");
    g << at(1, " C1 ", 0) << at(2, " C2 ", 1.5) << "END\n";
  }
  const std::string look = " size 120 60 ao off bond atom 0.3 label 't={time}'";
  ToolRun r = run_tool(
      "", (d / "lig.pdb").string() + look + " output '" + (d / "lig.*.png").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("4 particles, 2 bonds"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 atom record is an alternate location"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("has no bonds"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the label's {time} is drawn '?': the frame has no time"),
            std::string::npos)
      << r.output;
  ToolRun none = run_tool(
      "", (d / "plain.pdb").string() + look + " output '" + (d / "plain.*.png").string() + "'");
  ASSERT_EQ(none.status, 0) << none.output;
  EXPECT_NE(none.output.find("plain.pdb has no bonds (no CONECT records)"), std::string::npos)
      << none.output;
}

}  // namespace
}  // namespace osao
