/* The fix osao line as osao deck text. No LAMMPS here, so that tests/fuzz can drive it.
 *
 *   every N, output PATTERN, the fix's own defaults (log host; dump image's colours by type and
 *   its box; for 2-D runs view 0 0 up 0 1 0 as dump image, and zoom box), `deck FILE` if given
 *   (osao reads the file in its place),
 *   then the other fix-line arguments, each one deck word
 *
 * so the fix line overrides the deck file, which overrides the fix's defaults. Each part is
 * named by a `#line` directive, so osao's messages say "at the fix line" or FILE:LINE:COLUMN. */
#ifndef LMP_FIX_OSAO_DECK_H
#define LMP_FIX_OSAO_DECK_H

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace osao_fix {

// A fix-line argument the deck text cannot carry, or a wrong `deck FILE`: the message says
// which and what to do.
struct FixLineError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The arguments after N PATTERN: the `deck FILE` file ("" if none) and the others, in order,
// with dump image's `amap LO HI ...` folded into `color_by Q MAP MIN MAX` (its `min max` as
// `auto`: osao takes the range from the first frame).
struct FixLine {
  std::string deck_file;
  std::vector<std::string> rest;
  std::vector<std::string> notes;    // what the fix says once about how it read the line
  // `opacity GROUP A` (a group name where the deck has a type): the fix's, per atom.
  std::vector<std::pair<std::string, float>> group_opacity;
};
FixLine split_fix_line(const std::vector<std::string> &args);

// The deck text of a fix line: osao renders every step the fix hands it (`schedule caller`); the
// fix keeps the schedule (N, set-ups, minimization).
struct FixDeck {
  std::string text;
};
// `partition` ("p0", "p1", ...; "" for a run of one partition) gives each partition of a
// `-partition` run its own files: the PATTERN and `output` values with it before the step, a
// `movie` FILE with it before the extension (partition_file).
FixDeck fix_deck(long long every, const std::string &pattern, bool two_d,
                 const std::string &deck_file, const std::vector<std::string> &rest,
                 const std::string &partition = "");

// "frames/neb.*.png" -> "frames/neb.p1.*.png" (a pattern: `*` is the step); "neb.mp4" ->
// "neb.p1.mp4" (a file).
std::string partition_file(const std::string &path, const std::string &partition, bool pattern);

// One argument as one deck word: quoted when it holds blanks, '#', '&' or a quote '. Throws
// FixLineError for a control character (a line break would start a new setting) or a '"'
// (the deck grammar has no escapes).
std::string deck_word(const std::string &arg);

}    // namespace osao_fix

#endif
