/* The fix osao line as osao deck text: see fix_deck.h. */
#include "fix_deck.h"

#include <algorithm>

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
                 const std::string &file_text, const std::vector<std::string> &rest)
{
  FixDeck deck;
  std::string defaults = "log none";
  if (two_d) defaults += " view 0 0 up 0 1 0";
  std::string file = file_text;
  if (!file.empty()) {
    if (file.back() != '\n') file += '\n';
    deck.file_lines = int(std::count(file.begin(), file.end(), '\n'));
    file += '\n';    // ends a '&' continuation on the file's last line
  }
  std::string line;
  for (const std::string &arg : rest) line += (line.empty() ? "" : " ") + deck_word(arg);
  deck.text = "every " + std::to_string(every) + "\noutput " + deck_word(pattern) + "\n" +
              defaults + "\n" + file + line + "\n";
  deck.file_first_line = 4;
  deck.fix_line = 4 + deck.file_lines + (file.empty() ? 0 : 1);
  return deck;
}

std::vector<std::string> deck_words(const std::string &text)
{
  std::vector<std::string> words;
  std::string word;
  bool in_word = false, quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    char ch = text[i];
    if (quoted) {
      if (ch == '"') quoted = false;
      else word += ch;
      continue;
    }
    if (ch == '"') {
      quoted = in_word = true;
    } else if (ch == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
      if (in_word) words.push_back(word), word.clear(), in_word = false;
    } else if (ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r') {
      if (in_word) words.push_back(word), word.clear(), in_word = false;
    } else {
      word += ch, in_word = true;
    }
  }
  if (in_word) words.push_back(word);
  words.erase(std::remove(words.begin(), words.end(), std::string("&")), words.end());
  return words;
}

}    // namespace osao_fix
