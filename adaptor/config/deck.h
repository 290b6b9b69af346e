// Input decks: `keyword value...` lines, `#` comments, `&` at the end of a line continues it,
// `${NAME}` is replaced from the environment, "double quotes" keep spaces in one value. Every
// token remembers where it came from, so errors can say file, line and column.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace osao {

struct Token {
  std::string text;
  std::string where;  // "run.deck:7:12", or "argument 3" on a command line
};

struct DeckError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Longest deck accepted, and the most ${} expansion adds: hostile input cannot exhaust memory.
constexpr size_t kMaxDeckBytes = 1 << 20;
// Longest word (a value, a file name: PATH_MAX), so that messages quoting it stay readable.
constexpr size_t kMaxWordBytes = 4096;

// Splits deck text into tokens; `source` names it in messages ("run.deck", "deck text"). A line
// `#line N "NAME"` (as in C) names the lines after it: the next is line N of NAME; with N = 0
// positions are NAME alone (a host's own words: "the fix line").
// Throws DeckError ("run.deck:3:9: environment variable SCRATCH is not set").
std::vector<Token> tokenize_deck(const std::string& text, const std::string& source);

// The text of a deck file. Only a regular file of at most kMaxDeckBytes is read; its type and
// size are checked before reading (a FIFO, a device or a directory is refused without waiting
// on it). Throws DeckError with the system's reason ("... 'run.deck': No such file or directory").
std::string read_deck_text(const std::string& path);

// Reads a deck file (read_deck_text) and tokenizes it.
std::vector<Token> read_deck(const std::string& path);

// A deck's settings, from its file or (deck_file null) its text: the tokens of each `deck FILE`
// line of the text in its place; a deck file's own `deck` line is refused (DeckError).
std::vector<Token> read_deck_settings(const char* deck_file, const char* deck_text);

// Tokens as bytes that travel between MPI ranks, and back: each text and place preceded by its
// length, so that no byte of a deck or a path can break the packing (unpack_tokens throws
// DeckError on bytes that pack_tokens did not write).
std::string pack_tokens(const std::vector<Token>& tokens);
std::vector<Token> unpack_tokens(const std::string& packed);

}  // namespace osao
