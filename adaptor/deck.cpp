#include "deck.h"

#include <cctype>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace osao {

namespace {

bool is_name_char(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
}

}  // namespace

std::vector<Token> tokenize_deck(const std::string& text, const std::string& source) {
  if (text.size() > kMaxDeckBytes)
    throw DeckError(source + ": the deck is " + std::to_string(text.size()) + " bytes; at most " +
                    std::to_string(kMaxDeckBytes) + " are accepted");
  std::vector<Token> tokens;
  int line = 1, column = 1;
  size_t i = 0;
  auto where = [&](int l, int c) {
    return source + ":" + std::to_string(l) + ":" + std::to_string(c);
  };
  std::string current;
  size_t expanded = 0;  // bytes added by ${} so far: bounded like the deck itself
  int token_line = 0, token_column = 0;
  bool in_token = false, quoted = false;
  // A byte-order mark, as some editors write at the start: not part of the first keyword.
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) i = 3;
  auto finish = [&]() {
    if (current.size() > kMaxWordBytes)
      throw DeckError(
          where(token_line, token_column) + ": a word of " + std::to_string(current.size()) +
          " bytes; values and file names are at most " + std::to_string(kMaxWordBytes) + " bytes");
    if (in_token) tokens.push_back({current, where(token_line, token_column)});
    current.clear();
    in_token = false;
  };
  while (i < text.size()) {
    char c = text[i];
    if (c == '\0' || (static_cast<unsigned char>(c) < 32 && c != '\n' && c != '\t' && c != '\r'))
      throw DeckError(where(line, column) + ": a control character (byte " +
                      std::to_string(static_cast<unsigned char>(c)) +
                      ") in the deck; is this a text file?");
    if (quoted && c != '$') {  // ${NAME} is replaced inside quotes too
      if (c == '"') {
        quoted = false;
      } else if (c == '\n') {
        throw DeckError(where(token_line, token_column) +
                        ": a quote that is not closed on its line");
      } else {
        current += c;
      }
      ++i, ++column;
      continue;
    }
    if (c == '#') {  // a comment runs to the end of the line
      while (i < text.size() && text[i] != '\n') ++i, ++column;
      continue;
    }
    if (c == '&') {
      // A continuation: only blanks (or a comment) may follow on the line.
      size_t j = i + 1;
      while (j < text.size() && (text[j] == ' ' || text[j] == '\t' || text[j] == '\r')) ++j;
      if (j < text.size() && text[j] == '#')
        while (j < text.size() && text[j] != '\n') ++j;
      if (j < text.size() && text[j] != '\n')
        throw DeckError(where(line, column) +
                        ": '&' continues a line only at its end; put it last on the line");
      if (j >= text.size())
        throw DeckError(where(line, column) + ": the deck ends after '&', which continues a line");
      finish();
      i = j + 1, ++line, column = 1;
      continue;
    }
    if (c == '\n') {
      finish();
      tokens.push_back({"\n", where(line, column)});  // ends a setting
      ++i, ++line, column = 1;
      continue;
    }
    if (c == ' ' || c == '\t' || c == '\r') {
      finish();
      ++i, ++column;
      continue;
    }
    if (!in_token) in_token = true, token_line = line, token_column = column;
    if (c == '"') {
      quoted = true;
      ++i, ++column;
      continue;
    }
    if (c == '$' && i + 1 < text.size() && text[i + 1] == '{') {
      size_t j = i + 2;
      while (j < text.size() && is_name_char(text[j])) ++j;
      if (j >= text.size() || text[j] != '}' || j == i + 2)
        throw DeckError(where(line, column) +
                        ": '${' must be followed by a variable name and '}', like ${HOME}");
      std::string name = text.substr(i + 2, j - i - 2);
      const char* value = std::getenv(name.c_str());
      if (!value)
        throw DeckError(where(line, column) + ": environment variable " + name +
                        " is not set; export it or write the value itself");
      // The value is taken literally: no further ${} inside it, so no nesting or loops.
      current += value;
      expanded += std::strlen(value);
      if (expanded > kMaxDeckBytes)
        throw DeckError(where(line, column) + ": ${} values add up to more than " +
                        std::to_string(kMaxDeckBytes) + " bytes");
      column += int(j + 1 - i);
      i = j + 1;
      continue;
    }
    current += c;
    ++i, ++column;
  }
  if (quoted) throw DeckError(where(token_line, token_column) + ": a quote that is not closed");
  finish();
  return tokens;
}

std::vector<Token> read_deck(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DeckError("cannot read the deck '" + path + "': no such file or no permission");
  std::ostringstream text;
  text << in.rdbuf();
  return tokenize_deck(text.str(), path);
}

std::string pack_tokens(const std::vector<Token>& tokens) {
  std::string packed;
  for (const Token& t : tokens)
    for (const std::string* part : {&t.text, &t.where})
      packed += std::to_string(part->size()) + ':' + *part;
  return packed;
}

std::vector<Token> unpack_tokens(const std::string& packed) {
  std::vector<Token> tokens;
  std::string parts[2];
  for (size_t at = 0, k = 0; at < packed.size(); k ^= 1) {
    const size_t colon = packed.find(':', at);
    size_t n = 0;
    for (size_t i = at; i < colon && i < packed.size() && n <= packed.size(); ++i)
      n = std::isdigit(static_cast<unsigned char>(packed[i])) ? n * 10 + (packed[i] - '0') : ~0ul;
    if (colon == std::string::npos || colon == at || n > packed.size() - colon - 1)
      throw DeckError("the deck's tokens arrived damaged from rank 0 (a bug: please report it)");
    parts[k] = packed.substr(colon + 1, n);
    at = colon + 1 + n;
    if (k == 1) tokens.push_back({parts[0], parts[1]});
    if (k == 0 && at >= packed.size())
      throw DeckError("the deck's tokens arrived damaged from rank 0 (a bug: please report it)");
  }
  return tokens;
}

}  // namespace osao
