/* The fix osao line as osao deck text: see fix_deck.h. */
#include "fix_deck.h"


namespace osao_fix {

namespace {

// The argument for a message: control characters shown as '?', long ones cut.
std::string shown(const std::string &arg)
{
  std::string s = arg.size() > 60 ? arg.substr(0, 60) + "..." : arg;
  for (char &ch : s)
    if (static_cast<unsigned char>(ch) < 32 || ch == 127) ch = '?';
  return s;
}

}    // namespace

FixLine split_fix_line(const std::vector<std::string> &args)
{
  FixLine line;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] != "deck") {
      line.rest.push_back(args[i]);
      continue;
    }
    if (i + 1 >= args.size()) throw FixLineError("'deck' needs a file name");
    if (!line.deck_file.empty()) throw FixLineError("give 'deck' once");
    line.deck_file = args[++i];
    if (line.deck_file.empty()) throw FixLineError("'deck' needs a file name, not an empty word");
  }
  return line;
}

std::string deck_word(const std::string &arg)
{
  bool plain = !arg.empty();
  for (char ch : arg) {
    const unsigned char byte = static_cast<unsigned char>(ch);
    if ((byte < 32 && ch != '\t') || byte == 127)
      throw FixLineError("the fix-line value '" + shown(arg) +
                         "' holds a control character (byte " + std::to_string(byte) +
                         "); write each value on one line, without one");
    if (ch == '"')
      throw FixLineError("the fix-line value '" + shown(arg) +
                         "' holds a double quote, which an osao value cannot hold; remove it");
    if (ch == ' ' || ch == '\t' || ch == '#' || ch == '\'' || ch == '&') plain = false;
  }
  return plain ? arg : "\"" + arg + "\"";
}

FixDeck fix_deck(long long every, const std::string &pattern, bool two_d,
                 const std::string &deck_file, const std::vector<std::string> &rest)
{
  FixDeck deck;
  std::string defaults = "log none";
  // 2-D: from above as dump image, but the box fills the picture (dump image leaves it half).
  if (two_d) defaults += " view 0 0 up 0 1 0 zoom box";
  std::string line;
  for (const std::string &arg : rest) line += (line.empty() ? "" : " ") + deck_word(arg);
  // Each part named by a #line directive, so osao's messages say where the user wrote it.
  deck.text = "#line 0 \"the fix's N argument\"\nevery " + std::to_string(every) +
              "\n#line 0 \"the fix's PATTERN argument\"\noutput " + deck_word(pattern) +
              "\n#line 0 \"the fix's defaults\"\n" + defaults + "\n#line 0 \"the fix line\"\n" +
              (deck_file.empty() ? "" : "deck " + deck_word(deck_file) + "\n") + line + "\n";
  return deck;
}

}    // namespace osao_fix
