// Decks: comments, continuations, ${} substitution, quotes, and errors that say file, line,
// column and what to do.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>
#include <algorithm>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <thread>

#include "config/deck.h"
#include "config/settings.h"

namespace osao {
namespace {

std::string deck_error(const std::string& text, const std::string& source = "run.deck") {
  try {
    Settings s;
    apply_settings(tokenize_deck(text, source), s);
  } catch (const DeckError& e) {
    return e.what();
  } catch (const SettingsError& e) {
    return e.what();
  }
  return "";
}

Settings parse_deck(const std::string& text) {
  Settings s;
  apply_settings(tokenize_deck(text, "test.deck"), s);
  return s;
}

TEST(Deck, CommentsContinuationsQuotesAndEnvironment) {
  setenv("OSAO_TEST_DIR", "/tmp/osao deck", 1);
  Settings s = parse_deck(
      "# a comment line\n"
      "size 640 &   # continued\n"
      "     480\n"
      "zoom 2.5 view 70 10   # two settings on one line\n"
      "output \"${OSAO_TEST_DIR}/run.*.png\"\n"
      "\n"
      "every 50\n");
  EXPECT_EQ(s.width, 640);
  EXPECT_EQ(s.height, 480);
  EXPECT_EQ(s.view.zoom, 2.5);
  EXPECT_EQ(s.view.theta, 70);
  EXPECT_EQ(s.output, "/tmp/osao deck/run.*.png");
  EXPECT_EQ(s.every, 50);
  // A value with a terminal escape or a line break is refused as the deck's own bytes are.
  setenv("OSAO_TEST_ESCAPE", "a\x1b[2Jb", 1);
  try {
    parse_deck("output \"${OSAO_TEST_ESCAPE}/f.*.png\"\n");
    ADD_FAILURE() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("environment variable OSAO_TEST_ESCAPE holds a control "
                                         "character (byte 27)"),
              std::string::npos)
        << e.what();
  }
}

TEST(Deck, TokensKnowTheirLineAndColumn) {
  auto t = tokenize_deck("size 1 2\n  zoom 3\n", "a.deck");
  ASSERT_GE(t.size(), 6u);
  EXPECT_EQ(t[0].where, "a.deck:1:1");
  EXPECT_EQ(t[2].where, "a.deck:1:8");
  EXPECT_EQ(t[4].text, "zoom");
  EXPECT_EQ(t[4].where, "a.deck:2:3");
}

TEST(Deck, ErrorsSayWhereAndWhat) {
  EXPECT_EQ(deck_error("size 64 64\n\n# x\n\n\n\nzom 2\n"),
            "unknown keyword 'zom' at run.deck:7:1; did you mean 'zoom'?");
  EXPECT_EQ(deck_error("zoom abc\n"),
            "keyword 'zoom': the zoom factor must be a number, got "
            "'abc' at run.deck:1:6");
  // A value too many reads as a keyword: said as one, not as "did you mean" a far keyword.
  EXPECT_EQ(deck_error("size 640 480 480\n"),
            "unknown keyword '480': a number where a keyword is due (one value too many for the "
            "keyword before it, or a keyword missing before it) at run.deck:1:14");
  // A label's position left of the picture: outside [0, 1] (it was "takes top_left, ...").
  EXPECT_EQ(deck_error("label x at -0.1 0.5\n"),
            "keyword 'label': the label's left edge, a fraction of the width -0.1 is outside "
            "[0, 1] at run.deck:1:12");
  EXPECT_EQ(deck_error("size 640\nzoom 2\n"),
            "keyword 'size' needs the height in pixels after it at run.deck:1:6");
  EXPECT_EQ(deck_error("size 100000 100000\n"),
            "keyword 'size': the width in pixels 100000 is outside 1..16384 at run.deck:1:6");
  EXPECT_EQ(
      deck_error("ao fragmnt\n"),
      "keyword 'ao' takes vertex_cones, fragment_cones, fragment, vertex or off, got 'fragmnt' at "
      "run.deck:1:4; did you "
      "mean 'fragment'?");
  EXPECT_EQ(deck_error("color_by scalar virdis 0 1\n"),
            "keyword 'color_by' takes viridis, plasma, coolwarm or grey, got 'virdis' at "
            "run.deck:1:17; did you mean 'viridis'?");
  EXPECT_EQ(deck_error("color_by scalar viridis 1 1\n"),
            "keyword 'color_by': the range must have max > min at run.deck:1:27");
  // A backwards type range set no type, in silence (LAMMPS refuses it).
  EXPECT_EQ(deck_error("color 4*2 red\n"),
            "keyword 'color': atom type range '4*2' runs backwards; write 2*4 at run.deck:1:7");
  EXPECT_EQ(deck_error("every 0\n"),
            "keyword 'every': the interval in steps 0 is outside 1..1000000000000 at "
            "run.deck:1:7");
  EXPECT_NE(deck_error("output frames/img.png\n").find("exactly one '*'"), std::string::npos);
  EXPECT_EQ(deck_error("output frames/img.*\n"),
            "keyword 'output': no image format for 'frames/img.*' at run.deck:1:8; end it in "
            ".png, .jpg, .tif or .exr, or add `format png`");
  // `format` takes what `output` takes (it took png, jpg, tif and exr only, while `output
  // f.*.gif` was written).
  EXPECT_EQ(deck_error("output f.*.png\nformat pgn\n"),
            "keyword 'format': no image format 'pgn' at run.deck:2:8; write png, jpg, tif, exr or "
            "another extension OpenImageIO writes; did you mean 'png'?");
  EXPECT_EQ(deck_error("format p/g\n"),
            "keyword 'format' takes a file extension like png, jpg, tif or exr, got 'p/g' at "
            "run.deck:1:8");
  for (const char* ext : {"gif", "jpeg", ".bmp"}) {
    Settings s = parse_deck(std::string("output f.*.png format ") + ext + "\n");
    EXPECT_EQ(output_pattern(s), std::string("f.*.") + (ext[0] == '.' ? ext + 1 : ext));
  }
  unsetenv("OSAO_NOT_SET_ANYWHERE");
  EXPECT_EQ(deck_error("output ${OSAO_NOT_SET_ANYWHERE}/a.*.png\n"),
            "run.deck:1:8: environment variable OSAO_NOT_SET_ANYWHERE is not set; export it or "
            "write the value itself");
  EXPECT_EQ(deck_error("zoom 2 & view 1 2\n"),
            "run.deck:1:8: '&' continues a line only at its end; put it last on the line");
  EXPECT_EQ(deck_error("zoom 2 &"),
            "run.deck:1:8: the deck ends after '&', which continues a line");
  EXPECT_EQ(deck_error("output \"a.*.png\nzoom 2\n"),
            "run.deck:1:8: a quote that is not closed on its line");
  EXPECT_EQ(deck_error("zoom 2\x01\n"),
            "run.deck:1:7: a control character (byte 1) in the deck; is this a text file?");
  EXPECT_NE(deck_error(std::string(kMaxDeckBytes + 1, 'a')).find("at most 1048576"),
            std::string::npos);
}

TEST(Deck, FormatReplacesTheExtension) {
  Settings s = parse_deck("output run/img.*.png\nformat exr\n");
  EXPECT_EQ(output_pattern(s), "run/img.*.exr");
  s = parse_deck("format jpg output run/img.*\n");
  EXPECT_EQ(output_pattern(s), "run/img.*.jpg");
}

// Every keyword the parser knows, with values, so that none is left untested.
TEST(Deck, EveryKeywordParses) {
  const std::map<std::string, std::string> samples = {
      {"size", "320 200"},
      {"view", "60 30"},
      {"zoom", "1.5"},
      {"up", "0 1 0"},
      {"center", "s 0.5 0.5 0.5"},
      {"projection", "persp 40"},
      {"camera", "1 2 3 look_at 0 0 0 up 0 0 1 fov 30"},
      {"background", "white"},
      {"bgcolor", "black"},
      {"color", "1 red"},
      {"acolor", "2*3 \"#00ff00\""},
      {"radius", "1 0.6"},
      {"diameter", "2 1.2"},
      {"opacity", "2 0.5"},
      {"slice", "5 5 5 0 0 1 width 2"},
      {"adiam", "* 1.0"},
      {"box", "yes 0.01"},
      {"axes", "yes 0.8 0.02"},
      {"boxcolor", "gold"},
      {"output", "x/y.*.png"},
      {"depth", "no"},
      {"ao_channel", "no"},
      {"ao", "vertex"},
      {"ao_periodic", "yes"},
      {"bond_ao", "yes"},
      {"ao_gain", "2"},
      {"cone_levels", "4"},
      {"cone_start", "1"},
      {"cone_spread", "2"},
      {"cone_near", "0.5"},
      {"cones", "6"},
      {"cone_tilt", "50"},
      {"cone_weight", "0.5"},
      {"contact", "1.5"},
      {"contact_strength", "0.8"},
      {"voxel", "1.5"},
      {"strength", "1.5"},
      {"offset", "0.4"},
      {"volume", "16 16 16"},
      {"volume_gen", "gpu"},
      {"splat", "voxel"},
      {"shade", "color"},
      {"shiny", "0.4"},
      {"every", "10"},
      {"format", "png"},
      {"compression", "6"},
      {"on_error", "abort"},
      {"max_failures", "3"},
      {"queue", "1"},
      {"renderers", "per_node"},
      {"log", "none"},
      {"color_by", "scalar plasma -1 1"},
      {"views", "front 90 0 orbit 4"},
      {"movie", "run.mp4 fps 24"},
      {"schedule", "caller"},
      {"backcolor", "white"},
      {"ssao", "yes 4539 0.6"},
      {"element", "Cu Ni"},
      {"pad", "4"},
      {"atom", "yes"},
      {"bond", "atom 0.5"},
      {"bcolor", "1*2 red/blue"},
      {"bdiam", "2 0.3"},
      {"samples", "4"},
      {"fsaa", "yes"},
      {"label", "\"t = {time:%.2f}\" at bottom_right fontsize 20 fontcolor red"},
      {"legend", "no"},
      {"scalebar", "5 nm"},
      {"font", "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"},
      {"subbox", "no"}};
  // dump image keywords osao refuses, each with what to write instead.
  const std::vector<std::string> refused = {"amap",   "line",      "tri",        "body", "fix",
                                            "persp",  "framerate", "bitrate",    "gmap", "region",
                                            "thresh", "first",     "every/time", "sort", "unwrap"};
  for (const auto& k : setting_keywords()) {
    if (std::find(refused.begin(), refused.end(), k) != refused.end()) {
      EXPECT_NE(deck_error(k + " 1\n").find("(dump image) is not supported by osao: "),
                std::string::npos)
          << k;
      continue;
    }
    auto it = samples.find(k);
    ASSERT_NE(it, samples.end()) << "no sample values for keyword '" << k << "': add one";
    EXPECT_NO_THROW(parse_deck(k + " " + it->second + "\n")) << k;
  }
  // In a deck '#' starts a comment: hex colours are quoted, or written 0xrrggbb.
  EXPECT_EQ(parse_deck("color 1 0x0000ff\n").appearance.type_color[1][2], 1.0f);
  Settings s = parse_deck("color_by scalar plasma -1 1\n");
  EXPECT_TRUE(s.appearance.color_by_scalar);
  EXPECT_EQ(s.appearance.colormap, Colormap::plasma);
  EXPECT_EQ(s.appearance.scalar_min, -1);
  EXPECT_EQ(parse_deck("on_error abort").on_error, ErrorPolicy::abort);
  EXPECT_TRUE(parse_deck("bond_ao yes\n").bond_ao);
  EXPECT_FALSE(parse_deck("bond atom 0.3\n").bond_ao);
}

// Garbage never crashes the parser: it is a deck error or a settings error, nothing else.
TEST(Deck, RandomGarbageIsRejectedCleanly) {
  std::mt19937 rng(12345);
  const std::vector<std::string> words = {
      "size", "zoom", "view",   "&",       "#",     "${", "}",  "\"",      "*",      "1e999",
      "-0",   "nan",  "output", "a.*.png", "color", "2*", "\n", "${HOME}", "camera", "look_at"};
  for (int round = 0; round < 3000; ++round) {
    std::string text;
    int n = rng() % 20;
    for (int k = 0; k < n; ++k) {
      if (rng() % 4 == 0) {
        text += char(rng() % 256);
      } else {
        text += words[rng() % words.size()];
        text += rng() % 3 ? " " : "";
      }
    }
    try {
      Settings s;
      apply_settings(tokenize_deck(text, "fuzz"), s);
    } catch (const DeckError&) {
    } catch (const SettingsError&) {
    }
  }
}

// Each file of tests/decks/hostile starts with "# expect: MESSAGE": the whole error it must give.
TEST(Deck, HostileDecksGetTheirMessage) {
  int decks = 0;
  for (const auto& entry : std::filesystem::directory_iterator(OSAO_HOSTILE_DECKS)) {
    std::ifstream in(entry.path(), std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    const std::string deck = text.str(), tag = "# expect: ";
    ASSERT_EQ(deck.compare(0, tag.size(), tag), 0) << entry.path() << " has no expect line";
    const std::string expected = deck.substr(tag.size(), deck.find('\n') - tag.size());
    EXPECT_EQ(deck_error(deck, entry.path().filename().string()), expected) << entry.path();
    ++decks;
  }
  EXPECT_GE(decks, 25);
}

// The hostile decks too big to keep in the repository.
TEST(Deck, HugeDecksAreRefusedQuickly) {
  // A 1 MB line: one word, refused by its length (not compared with every keyword).
  EXPECT_EQ(deck_error(std::string(kMaxDeckBytes - 1, 'z') + "\n"),
            "run.deck:1:1: a word of 1048575 bytes; values and file names are at most 4096 bytes");
  EXPECT_EQ(deck_error("output \"" + std::string(5000, 'd') + "/a.*.png\"\n"),
            "run.deck:1:8: a word of 5008 bytes; values and file names are at most 4096 bytes");
  EXPECT_EQ(deck_error(std::string(kMaxDeckBytes + 1, '\n')),
            "run.deck: the deck is 1048577 bytes; at most 1048576 are accepted");
  // 100 000 settings on 100 000 lines: accepted, the last one wins.
  std::string many;
  for (int k = 0; k < 100000; ++k) many += "zoom " + std::to_string(1 + k % 7) + "\n";
  EXPECT_EQ(parse_deck(many).view.zoom, 1 + 99999 % 7);
  // ${} values are bounded in total, as the deck is.
  setenv("OSAO_TEST_4000", std::string(4000, 'v').c_str(), 1);
  std::string expansions;
  for (int k = 0; k < 300; ++k) expansions += "log ${OSAO_TEST_4000}\n";
  EXPECT_EQ(deck_error(expansions), "run.deck:263:5: ${} values add up to more than 1048576 bytes");
  // A value holding ${NAME} is taken literally: no nesting, no loop.
  setenv("OSAO_TEST_SELF", "${OSAO_TEST_SELF}", 1);
  EXPECT_EQ(tokenize_deck("log ${OSAO_TEST_SELF}", "a.deck")[1].text, "${OSAO_TEST_SELF}");
  std::string deep;
  for (int k = 0; k < 100000; ++k) deep += "${";
  EXPECT_EQ(deck_error("log " + deep + "\n"),
            "run.deck:1:5: '${' must be followed by a variable name and '}', like ${HOME}");
}

TEST(Deck, ByteOrderMarkAndOutputPathsAreTakenAsWritten) {
  EXPECT_EQ(parse_deck("\xEF\xBB\xBFsize 64 48\n").height, 48);
  // `..` is a path like any other; `%n` is not a format (nothing is printf-ed with it).
  Settings s = parse_deck("output ../frames/%n%s.*.png\n");
  EXPECT_EQ(output_name(output_pattern(s), 7), "../frames/%n%s.000000007.png");
}

std::string read_error(const std::string& path) {
  try {
    read_deck_text(path);
  } catch (const DeckError& e) {
    return e.what();
  }
  return "";
}

// The peak memory of this process so far, in MB.
long peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024;
}

TEST(DeckFile, OnlyARegularFileIsReadAndTheSystemSaysWhyNot) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("osao_deck_files_" + std::to_string(getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  std::ofstream(d / "ok.deck") << "zoom 2\n";
  EXPECT_EQ(read_deck_text((d / "ok.deck").string()), "zoom 2\n");
  EXPECT_EQ(read_error((d / "nope.deck").string()),
            "cannot read the deck '" + (d / "nope.deck").string() + "': No such file or directory");
  // A directory is not an empty deck.
  EXPECT_EQ(read_error(d.string()), "the deck '" + d.string() +
                                        "' is a directory, not a regular file; give the path of "
                                        "a deck file");
  // /dev/zero would grow without end.
  EXPECT_EQ(read_error("/dev/zero"),
            "the deck '/dev/zero' is a character device, not a regular file; give the path of a "
            "deck file");
  // A file that reports size 0 but has text (/proc) is read to its end.
  EXPECT_NE(read_deck_text("/proc/self/status").find("Pid:"), std::string::npos);
}

TEST(DeckFile, AFifoIsRefusedWithoutWaitingForAWriter) {
  const std::string fifo =
      (std::filesystem::temp_directory_path() / ("osao_deck_fifo_" + std::to_string(getpid())))
          .string();
  unlink(fifo.c_str());
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  // Should the open wait for a writer, one comes after 3 s, writes nothing and leaves: the
  // read then ends and the time shows the wait.
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (int i = 0; i < 300 && !done; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    while (!done) {
      const int fd = open(fifo.c_str(), O_WRONLY | O_NONBLOCK);  // succeeds once a reader waits
      if (fd >= 0) close(fd);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });
  const auto t0 = std::chrono::steady_clock::now();
  const std::string error = read_error(fifo);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  done = true;
  writer.join();
  unlink(fifo.c_str());
  EXPECT_EQ(error,
            "the deck '" + fifo +
                "' is a FIFO (named pipe), not a regular file; give the path of a deck file");
  EXPECT_LT(seconds, 2.0);
}

TEST(DeckFile, AHugeFileIsRefusedWithoutBeingRead) {
  const std::string big = (std::filesystem::temp_directory_path() /
                           ("osao_deck_big_" + std::to_string(getpid()) + ".deck"))
                              .string();
  // 1 GB of holes: no disk used, but read() would hand over 1 GB of zeros.
  {
    const int fd = open(big.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(ftruncate(fd, off_t(1) << 30), 0);
    close(fd);
  }
  const long before = peak_rss_mb();
  const std::string error = read_error(big);
  const long grown = peak_rss_mb() - before;
  unlink(big.c_str());
  EXPECT_EQ(error, "the deck '" + big + "' is 1073741824 bytes; at most 1048576 are accepted");
  EXPECT_LT(grown, 64) << "MB of memory: the file was read";
}

}  // namespace
}  // namespace osao
