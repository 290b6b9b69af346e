// The one frame path: what the run, the stream and the deck reading give a host (the fix's
// needs), and the holes of the hardening issue that live there.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "api_util.h"
#include "config/deck.h"
#include "osao/osao.h"
#include "osao/osao_query.h"
#include "stream/image_stream.h"
#include "test_util.h"

namespace {

namespace fs = std::filesystem;
using osao::test::Lattice;
using osao::test::start;

std::string text_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void on_line(const char* line, void* user) {
  static_cast<std::vector<std::string>*>(user)->push_back(line);
}

TEST(Deck, LineDirectivesNamePositionsLikeC) {
  auto t = osao::tokenize_deck(
      "size 1 1\n#line 0 \"the fix line\"\nzoom 2\n#line 7 \"run.deck\"\nview 1 2\n#line up\n",
      "deck text");
  ASSERT_GE(t.size(), 10u);
  EXPECT_EQ(t[0].where, "deck text:1:1");
  EXPECT_EQ(t[5].text, "zoom");
  EXPECT_EQ(t[5].where, "the fix line");
  EXPECT_EQ(t[9].text, "view");
  EXPECT_EQ(t[9].where, "run.deck:7:1");
  EXPECT_THROW(osao::tokenize_deck("#line 3 no quotes\n", "d"), osao::DeckError);
}

// A deck file cannot read another, whether it was named first or by a `deck` line of the text
// (the fix line, osao_initialize's deck text): read from the text, it was said as a `deck` line
// in the wrong place, "on the fix line or a deck's own line", which is where it stood.
TEST(Deck, ADeckFileReadingAnotherIsSaidSoFromAnyDoor) {
  const fs::path d = osao::test::fresh_dir("run_nested_deck");
  std::ofstream(d / "outer.deck") << "size 64 48\ndeck inner.deck\n";
  const std::string outer = (d / "outer.deck").string();
  for (const bool by_text : {false, true}) {
    const std::string text = "deck " + outer + "\nzoom 2\n";
    try {
      osao::read_deck_settings(by_text ? nullptr : outer.c_str(), by_text ? text.c_str() : nullptr);
      ADD_FAILURE() << by_text;
    } catch (const osao::DeckError& e) {
      EXPECT_EQ(std::string(e.what()), "keyword 'deck' at " + outer +
                                           ":2:1: a deck file cannot read another; put its "
                                           "settings in this one")
          << by_text;
    }
  }
}

TEST(Deck, PackedTokensCarryEveryByteAndRefuseDamage) {
  std::vector<osao::Token> tokens = {{"a\x1e\x1f:b", "dir/\x1e.deck:1:1"}, {"\n", ""}, {"", "x"}};
  const std::vector<osao::Token> back = osao::unpack_tokens(osao::pack_tokens(tokens));
  ASSERT_EQ(back.size(), tokens.size());
  for (size_t i = 0; i < tokens.size(); ++i) {
    EXPECT_EQ(back[i].text, tokens[i].text);
    EXPECT_EQ(back[i].where, tokens[i].where);
  }
  const std::string packed = osao::pack_tokens(tokens);
  for (size_t cut : {size_t(1), size_t(3), packed.size() - 1})
    EXPECT_THROW(osao::unpack_tokens(packed.substr(0, cut)), osao::DeckError) << cut;
  EXPECT_THROW(osao::unpack_tokens("99999999999999999999999:x"), osao::DeckError);
}

// The typed queries of osao_query.h give the settings as the deck left them, without text to
// parse; a NULL context gives "" and 0.
TEST(Run, TheQueriesGiveEachSettingItsType) {
  const fs::path d = osao::test::fresh_dir("run_queries");
  osao_context* c = start(
      "every 5 size 32 32 log none queue 0 view 30 60 ao_periodic yes\n"
      "adiam 3 1.5 radius 1 0.25 ssao no\noutput " +
      (d / "f.*.png").string() + "\n");
  ASSERT_TRUE(c);
  EXPECT_EQ(std::string(osao_setting_output(c)), (d / "f.*.png").string());
  EXPECT_EQ(osao_setting_every(c), 5);
  double theta = -1, phi = -1;
  ASSERT_EQ(osao_setting_view(c, &theta, &phi), OSAO_OK);
  EXPECT_EQ(theta, 30);
  EXPECT_EQ(phi, 60);
  EXPECT_EQ(osao_setting_view(c, nullptr, &phi), OSAO_ERROR_ARGUMENT);
  EXPECT_NE(osao_setting_ao_periodic(c), 0);
  EXPECT_EQ(osao_setting_type_radius(c, 1), 0.25f);
  EXPECT_EQ(osao_setting_type_radius(c, 2), 0);
  EXPECT_EQ(osao_setting_type_radius(c, 3), 0.75f);
  EXPECT_EQ(osao_setting_type_radius(c, 4), 0);
  EXPECT_EQ(osao_setting_type_radius(c, 0), 0);
  const char* where = nullptr;
  EXPECT_EQ(osao_setting_highest_type(c, &where), 3);
  EXPECT_EQ(std::string(where), "keyword 'adiam' at deck text:2:7");
  EXPECT_NE(std::string(osao_setting_notes(c)).find("ssao no"), std::string::npos);
  EXPECT_EQ(std::string(osao_setting_color_by(c)), "");
  osao_finalize(c);
  EXPECT_EQ(std::string(osao_setting_output(nullptr)), "");
  EXPECT_EQ(osao_setting_every(nullptr), 0);
  EXPECT_EQ(osao_setting_highest_type(nullptr, &where), 0);
  EXPECT_EQ(std::string(where), "");
}

// Issue 15: a deck path holding byte 0x1E looped forever in the packing that carries decks.
TEST(Run, ADeckPathWithRecordSeparatorBytesIsRead) {
  const fs::path d = osao::test::fresh_dir("run_rs_path");
  const fs::path deck = d / "odd\x1e\x1fname.deck";
  std::ofstream(deck) << "size 32 32 log none\noutput " << (d / "f.*.png").string() << "\n";
  osao_context* c = nullptr;
  ASSERT_EQ(osao_initialize(deck.c_str(), nullptr, OSAO_NO_MPI, &c), OSAO_OK)
      << osao_last_error(nullptr);
  osao_finalize(c);
}

TEST(Run, ADeckLineReadsADeckFileInItsPlaceWithItsOwnPositions) {
  const fs::path d = osao::test::fresh_dir("run_deck_line");
  std::ofstream(d / "more.deck") << "size 48 40\nzoom 1.5\nzom 2\n";
  osao_context* c = nullptr;
  const std::string text = "log none\noutput " + (d / "f.*.png").string() + "\ndeck " +
                           (d / "more.deck").string() + "\n";
  EXPECT_EQ(osao_initialize(nullptr, text.c_str(), OSAO_NO_MPI, &c), OSAO_ERROR_DECK);
  EXPECT_NE(std::string(osao_last_error(nullptr)).find("more.deck:3:1"), std::string::npos)
      << osao_last_error(nullptr);
}

TEST(Run, SettingsLogLinesAndTheFrameReportTellAHostWhatItNeeds) {
  const fs::path d = osao::test::fresh_dir("run_report");
  osao_context* c =
      start("every 2 size 48 40 log none queue 0 color_by scalar viridis 0 1\noutput " +
            (d / "f.*.png").string() + "\nformat jpg\n");
  ASSERT_TRUE(c);
  EXPECT_EQ(std::string(osao_setting_output(c)), (d / "f.*.jpg").string());
  EXPECT_EQ(std::string(osao_setting_log(c)), "none");
  EXPECT_EQ(std::string(osao_setting_color_by(c)), "scalar");
  std::vector<std::string> lines;
  ASSERT_EQ(osao_set_log_callback(c, on_line, &lines), OSAO_OK);
  Lattice atoms;
  std::vector<double> scalar(atoms.type.size(), 0.5);
  osao_particles p = atoms.view();
  p.scalar = scalar.data(), p.scalar_stride = sizeof(double);
  ASSERT_EQ(osao_execute(c, 0, 0.0, &p, &atoms.box), OSAO_OK);
  osao_frame_report r{};
  ASSERT_EQ(osao_last_report(c, &r), OSAO_OK);
  EXPECT_EQ(r.step, 0);
  EXPECT_FALSE(r.dropped);
  EXPECT_EQ(r.particles, atoms.type.size());
  EXPECT_EQ(std::string(r.file), (d / "f.000000000.jpg").string());
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].rfind("step 0: 216 particles, ms volume ", 0), 0u) << lines[0];
  // A dropped frame (no scalar) is in the report, though `warn` returns OSAO_OK.
  p.scalar = nullptr;
  EXPECT_EQ(osao_execute(c, 1, 0.0, &p, &atoms.box), OSAO_SKIPPED);
  ASSERT_EQ(osao_execute(c, 2, 0.0, &p, &atoms.box), OSAO_OK);
  ASSERT_EQ(osao_last_report(c, &r), OSAO_OK);
  EXPECT_EQ(r.step, 2);
  EXPECT_TRUE(r.dropped);
  EXPECT_EQ(r.status, OSAO_ERROR_ARGUMENT);
  EXPECT_EQ(r.frames, 1);
  EXPECT_EQ(r.failures, 1);
  osao_finalize(c);
}

// With a queue the report names a frame while it is still on its way: that name ignored `pad`
// (f.000000100.png while f.000100.png was written), though the written file's name is right.
TEST(Run, TheReportOfAFrameOnItsWayNamesItAsPadded) {
  const fs::path d = osao::test::fresh_dir("run_report_pad");
  osao_context* c = start("every 100 size 32 32 log none queue 2 pad 6\noutput " +
                          (d / "f.*.png").string() + "\n");
  ASSERT_TRUE(c);
  Lattice atoms;
  osao_particles p = atoms.view();
  ASSERT_EQ(osao_execute(c, 100, 0.0, &p, &atoms.box), OSAO_OK);
  osao_frame_report r{};
  ASSERT_EQ(osao_last_report(c, &r), OSAO_OK);
  const std::string named = r.file;
  EXPECT_EQ(named, (d / "f.000100.png").string());
  ASSERT_EQ(osao_flush(c), OSAO_OK);
  EXPECT_TRUE(fs::exists(named)) << named;
  ASSERT_EQ(osao_last_report(c, &r), OSAO_OK);
  EXPECT_EQ(std::string(r.file), named);
  osao_finalize(c);
}

// Issue 15: a NaN time wrote "time":nan, which no JSON parser reads.
TEST(Stream, ManifestLinesAreJsonForNonFiniteTimesAndOddBytes) {
  const fs::path d = osao::test::fresh_dir("run_json");
  osao_context* c = start("size 32 32 every 1 log none\noutput " + (d / "f.*.png").string() + "\n");
  ASSERT_TRUE(c);
  Lattice atoms;
  osao_particles p = atoms.view();
  ASSERT_EQ(osao_execute(c, 0, std::nan(""), &p, &atoms.box), OSAO_OK);
  ASSERT_EQ(osao_execute(c, 1, INFINITY, &p, &atoms.box), OSAO_OK);
  osao_finalize(c);
  const std::string manifest = text_of(d / "f.jsonl");
  EXPECT_EQ(manifest.find("nan"), std::string::npos) << manifest;
  EXPECT_EQ(manifest.find("inf"), std::string::npos) << manifest;
  EXPECT_NE(manifest.find("\"time\":null"), std::string::npos) << manifest;
  // Python's json module is the parser: every line must load.
  const std::string check =
      "python3 -c \"import json,sys; [json.loads(l) for l in open(sys.argv[1])]\" " +
      (d / "f.jsonl").string();
  EXPECT_EQ(std::system(check.c_str()), 0) << manifest;
  EXPECT_EQ(osao::json_string("a\\b\"\x01\xff\xc3\xa9"), "a\\\\b\\\"\\u0001\xEF\xBF\xBD\xc3\xa9");
}

// Issue 15: files in the output directory were opened through links planted there.
TEST(Stream, APlantedLinkIsNotFollowedAndItsTargetStaysUnchanged) {
  const fs::path d = osao::test::fresh_dir("run_symlink");
  const fs::path out = d / "out", target = d / "precious.txt";
  fs::create_directories(out);
  std::ofstream(target) << "keep me";
  // The link is planted by another, unprivileged user (nobody) where setpriv can do so.
  fs::permissions(out, fs::perms::all);
  const std::string plant = "setpriv --reuid=65534 --regid=65534 --clear-groups ln -s " +
                            target.string() + " " + (out / "f.jsonl").string() + " 2>/dev/null";
  if (std::system(plant.c_str()) != 0) fs::create_symlink(target, out / "f.jsonl");
  ASSERT_TRUE(fs::is_symlink(out / "f.jsonl"));
  osao_context* c = nullptr;
  const std::string deck = "size 32 32 log none\noutput " + (out / "f.*.png").string() + "\n";
  EXPECT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_ERROR_IO);
  EXPECT_NE(std::string(osao_last_error(nullptr)).find("symbolic link"), std::string::npos)
      << osao_last_error(nullptr);
  EXPECT_EQ(text_of(target), "keep me");
  // A link at a frame's temporary name is not written through either.
  fs::remove(out / "f.jsonl");
  const std::string temp = osao::OutputDir::temporary_name("f.000000000.png");
  fs::create_symlink(target, out / temp);
  c = start(deck);
  ASSERT_TRUE(c);
  Lattice atoms;
  osao_particles p = atoms.view();
  osao_execute(c, 0, 0.0, &p, &atoms.box);
  osao_finalize(c);
  EXPECT_EQ(text_of(target), "keep me");
  // Nor at the stream's lock file, its list of streams, or ffmpeg's log.
  fs::remove(out / temp);
  for (const std::string link : {".f.jsonl.lock", "streams.txt", "m.mp4.ffmpeg.log"}) {
    fs::remove(out / link);
    fs::create_symlink(target, out / link);
    const std::string with_movie = deck + "movie " + (out / "m.mp4").string() + " fps 10\n";
    EXPECT_EQ(osao_initialize(nullptr, with_movie.c_str(), OSAO_NO_MPI, &c), OSAO_ERROR_IO) << link;
    EXPECT_NE(std::string(osao_last_error(nullptr)).find("symbolic link"), std::string::npos)
        << link << ": " << osao_last_error(nullptr);
    EXPECT_EQ(text_of(target), "keep me") << link;
    fs::remove(out / link);
  }
  // Nor a hard link at the lock file or ffmpeg's log: the lock's holder text replaced the
  // other file's bytes, and the log was cut to nothing.
  for (const std::string link : {".f.jsonl.lock", "m.mp4.ffmpeg.log"}) {
    fs::create_hard_link(target, out / link);
    const std::string with_movie = deck + "movie " + (out / "m.mp4").string() + " fps 10\n";
    EXPECT_EQ(osao_initialize(nullptr, with_movie.c_str(), OSAO_NO_MPI, &c), OSAO_ERROR_IO) << link;
    EXPECT_NE(std::string(osao_last_error(nullptr)).find("hard link"), std::string::npos)
        << link << ": " << osao_last_error(nullptr);
    EXPECT_EQ(text_of(target), "keep me") << link;
    fs::remove(out / link);
  }
}

// Issue 15: a name whose temporary is over NAME_MAX passed initialize and failed every frame.
TEST(Stream, ANameTooLongForItsTemporaryIsRefusedAtInitialize) {
  const fs::path d = osao::test::fresh_dir("run_name_max");
  const std::string stem(230, 'n');  // 230 + ".000000000.png" fits; the temporary's mark does not
  osao_context* c = nullptr;
  const std::string deck = "log none\noutput " + (d / (stem + ".*.png")).string() + "\n";
  EXPECT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_ERROR_IO);
  EXPECT_NE(std::string(osao_last_error(nullptr)).find("shorten the pattern"), std::string::npos)
      << osao_last_error(nullptr);
}

// Issue 15: temporaries of a killed process stayed for ever. Only osao's own go, those of this
// host and PID namespace: a user's file named like an old temporary, and another node's
// temporary on a shared file system (whose pid means nothing here), stay.
TEST(Stream, TemporariesOfAProcessThatIsGoneAreRemovedAtInitialize) {
  const fs::path d = osao::test::fresh_dir("run_stale");
  // A pid that is not running: the largest the kernel gives, plus one.
  const std::string gone = osao::OutputDir::temporary_name("f.000000007.png", 4194305, 4194305);
  std::string elsewhere = gone;
  elsewhere.replace(elsewhere.find(".osao-tmp.") + 10, 1, "Z");  // another host's mark
  for (const std::string& name :
       {gone, elsewhere, std::string(".notes.txt"), std::string(".notes.tmp4000000.txt")})
    std::ofstream(d / name) << "some bytes";
  osao_context* c = start("size 32 32 log none\noutput " + (d / "f.*.png").string() + "\n");
  ASSERT_TRUE(c);
  osao_finalize(c);
  EXPECT_FALSE(fs::exists(d / gone));
  EXPECT_TRUE(fs::exists(d / elsewhere));
  EXPECT_TRUE(fs::exists(d / ".notes.txt"));
  EXPECT_TRUE(fs::exists(d / ".notes.tmp4000000.txt"));  // once deleted as a dead pid's
}

// A killed run's half-written frame of `f.*.PNG` (the extension is read without regard to
// case) was taken for a movie's temporary and renamed into the frame's place; the write probe
// of a killed run was renamed to `.osao-write-test.PID`. Both are removed.
TEST(Stream, AKilledRunsHalfFrameOfAnUpperCaseExtensionIsRemovedNotPutInPlace) {
  const fs::path d = osao::test::fresh_dir("run_stale_upper");
  const std::string frame = osao::OutputDir::temporary_name("f.000000005.PNG", 4194305, 4194305);
  const std::string probe = osao::OutputDir::temporary_name(".osao-write-test", 4194305, 4194306);
  for (const std::string& name : {frame, probe}) std::ofstream(d / name) << "half a frame";
  osao_context* c = start("size 32 32 log none\noutput " + (d / "f.*.PNG").string() + "\n");
  ASSERT_TRUE(c);
  osao_finalize(c);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(d)) left.push_back(e.path().filename().string());
  // Nor does the stream, which drew nothing, leave its own files.
  EXPECT_EQ(left, std::vector<std::string>{});
}

// A killed run's half-written frame of an extension outside the sweep's list of picture
// formats (`f.*.bmp`, `.gif`, `.webp`) was taken for a movie's temporary and renamed into the
// frame's own name, a broken frame that looked whole. Only a movie's temporary, tagged so in
// its name, is recovered (a movie of the frames' extension too); every other is removed.
class StaleFrame : public ::testing::TestWithParam<const char*> {};

TEST_P(StaleFrame, OfAnyExtensionIsRemovedNotPutInPlace) {
  const std::string ext = GetParam();
  const fs::path d = osao::test::fresh_dir("run_stale" + ext);
  const std::string frame = "f.000000005" + ext, movie = "m" + ext;
  std::ofstream(d / osao::OutputDir::temporary_name(frame, 4194305, 4194305)) << "half a frame";
  std::ofstream(d / osao::OutputDir::movie_temporary_name(movie, 4194305, 4194306)) << "a movie";
  osao_context* c = start("size 32 32 log none\noutput " + (d / ("f.*" + ext)).string() + "\n");
  ASSERT_TRUE(c);
  osao_finalize(c);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(d)) left.push_back(e.path().filename().string());
  // The stream drew nothing: it leaves none of its own files.
  EXPECT_EQ(left, std::vector<std::string>{movie});
  EXPECT_EQ(text_of(d / movie), "a movie");
}

INSTANTIATE_TEST_SUITE_P(Stream, StaleFrame, ::testing::Values(".bmp", ".gif", ".webp"));

// A manifest or a viewer page of the stream's names that osao did not write is left as it is
// and the stream refused (once its last line was cut as "a crash's", and the page replaced).
TEST(Stream, AManifestOrPageThatIsNotOsaosIsNeverChanged) {
  const fs::path d = osao::test::fresh_dir("run_foreign");
  const std::string deck = "size 32 32 log none\noutput " + (d / "f.*.png").string() + "\n";
  std::ofstream(d / "f.jsonl") << "my own notes\nwithout a newline at the end";
  osao_context* c = nullptr;
  EXPECT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_ERROR_IO);
  EXPECT_NE(std::string(osao_last_error(nullptr)).find("exists and is not one osao wrote"),
            std::string::npos)
      << osao_last_error(nullptr);
  EXPECT_EQ(text_of(d / "f.jsonl"), "my own notes\nwithout a newline at the end");
  fs::remove(d / "f.jsonl");
  std::ofstream(d / "viewer.html") << "<html>my page</html>";
  EXPECT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_ERROR_IO);
  EXPECT_NE(std::string(osao_last_error(nullptr)).find("viewer page"), std::string::npos)
      << osao_last_error(nullptr);
  EXPECT_EQ(text_of(d / "viewer.html"), "<html>my page</html>");
  fs::remove(d / "viewer.html");
  std::ofstream(d / "streams.txt") << "my shopping list\n";
  EXPECT_EQ(osao_initialize(nullptr, deck.c_str(), OSAO_NO_MPI, &c), OSAO_ERROR_IO);
  EXPECT_NE(std::string(osao_last_error(nullptr)).find("is not osao's list of streams"),
            std::string::npos)
      << osao_last_error(nullptr);
  EXPECT_EQ(text_of(d / "streams.txt"), "my shopping list\n");
  EXPECT_FALSE(fs::exists(d / "f.jsonl"));  // refused before the stream left anything
  fs::remove(d / "streams.txt");
  // osao's own page, list and manifest are taken up again by a second run.
  c = start(deck);
  ASSERT_TRUE(c);
  osao_finalize(c);
  c = start(deck);
  EXPECT_TRUE(c) << osao_last_error(nullptr);
  osao_finalize(c);
}

}  // namespace
