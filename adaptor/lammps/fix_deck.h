/* The fix osao line as osao deck text. No LAMMPS here, so that tests/fuzz can drive it.
 *
 *   line 1: every N
 *   line 2: output PATTERN
 *   line 3: the fix's own defaults (log none; for 2-D runs view 0 0 up 0 1 0, as dump image)
 *   then:   the text of `deck FILE`, if given, and one empty line (a '&' at the file's end
 *           cannot continue into the fix line)
 *   last:   the other fix-line arguments, each one deck word
 *
 * so the fix line overrides the deck file, which overrides the fix's defaults. */
#ifndef LMP_FIX_OSAO_DECK_H
#define LMP_FIX_OSAO_DECK_H

#include <stdexcept>
#include <string>
#include <vector>

namespace osao_fix {

// A fix-line argument the deck text cannot carry, or a wrong `deck FILE`: the message says
// which and what to do.
struct FixLineError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The arguments after N PATTERN: the `deck FILE` file ("" if none) and the others, in order.
struct FixLine {
  std::string deck_file;
  std::vector<std::string> rest;
};
FixLine split_fix_line(const std::vector<std::string> &args);

// The deck text and the lines its parts start at, to put error positions back where the user
// wrote them.
struct FixDeck {
  std::string text;
  int file_first_line = 4, file_lines = 0, fix_line = 4;
};
FixDeck fix_deck(long long every, const std::string &pattern, bool two_d,
                 const std::string &file_text, const std::vector<std::string> &rest);

// One argument as one deck word: quoted when it holds blanks, '#', '&' or a quote '. Throws
// FixLineError for a control character (a line break would start a new setting) or a '"'
// (the deck grammar has no escapes).
std::string deck_word(const std::string &arg);

// A light reading of deck text (words, quotes, '#' comments, '&' continuations): enough to
// find the last value of a few keywords. osao itself checks everything.
std::vector<std::string> deck_words(const std::string &text);

}    // namespace osao_fix

#endif
