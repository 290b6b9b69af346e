// libFuzzer target: bytes as a fix osao line through its conversion to deck text (fix_deck.h),
// then the tokenizer and the keyword parser. The first byte holds flags (bit 0: a 2-D run);
// the next part is PATTERN,
// the others are the fix-line arguments after it. Besides crashes, hangs and exceptions other
// than the refusals, it checks that no value can break out of its word: whenever the whole
// text tokenizes, its last line holds exactly the fix-line arguments, one token each.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "config/deck.h"
#include "config/settings.h"
#include "fix_deck.h"

namespace {

std::vector<std::string> split(const std::string& bytes) {
  std::vector<std::string> parts(1);
  for (char ch : bytes) {
    if (ch == '\0')
      parts.emplace_back();
    else
      parts.back() += ch;
  }
  return parts;
}

// The tokens of the fix line, as the deck text holds them, must be the arguments themselves.
void check_fix_line(const std::vector<osao::Token>& tokens, const std::vector<std::string>& rest) {
  if (tokens.size() < rest.size() + 2) __builtin_trap();
  const size_t first = tokens.size() - 1 - rest.size();
  if (tokens.back().text != "\n" || tokens[first - 1].text != "\n") __builtin_trap();
  for (size_t k = 0; k < rest.size(); ++k)
    if (tokens[first + k].text != rest[k]) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint8_t flags = data[0];
  std::vector<std::string> parts =
      split(std::string(reinterpret_cast<const char*>(data) + 1, size - 1));
  const std::string pattern = parts.front();
  const std::vector<std::string> args(parts.begin() + 1, parts.end());
  osao_fix::FixDeck deck;
  osao_fix::FixLine line;
  try {
    line = osao_fix::split_fix_line(args);
    deck = osao_fix::fix_deck(1 + flags / 4, pattern, flags & 1, line.deck_file, line.rest);
  } catch (const osao_fix::FixLineError&) {
    return 0;
  }
  bool expands = false;  // ${NAME} in a value is replaced, as everywhere in a deck
  for (const std::string& a : line.rest) expands |= a.find('$') != std::string::npos;
  try {
    const std::vector<osao::Token> tokens = osao::tokenize_deck(deck.text, "deck text");
    if (!expands) check_fix_line(tokens, line.rest);
    osao::Settings settings;
    osao::apply_settings(tokens, settings);
  } catch (const osao::DeckError&) {
  } catch (const osao::SettingsError&) {
  }
  return 0;
}
