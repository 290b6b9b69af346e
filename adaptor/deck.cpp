#include "deck.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace osao {

namespace {

// What a file that is not a regular file is, for messages.
const char* file_kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

// Refuses what is not a regular file of at most kMaxDeckBytes.
void check_deck_file(const std::string& path, const struct stat& st) {
  if (!S_ISREG(st.st_mode))
    throw DeckError("the deck '" + path + "' is " + file_kind(st.st_mode) +
                    ", not a regular file; give the path of a deck file");
  if (st.st_size > off_t(kMaxDeckBytes))
    throw DeckError("the deck '" + path + "' is " + std::to_string(st.st_size) +
                    " bytes; at most " + std::to_string(kMaxDeckBytes) + " are accepted");
}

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

std::string read_deck_text(const std::string& path) {
  auto failed = [&](const char* doing) {
    return DeckError("cannot " + std::string(doing) + " the deck '" + path +
                     "': " + std::strerror(errno));
  };
  // stat first, so that a device is not even opened; then the type again on what was opened
  // (it may have been replaced in between), opened non-blocking so that a FIFO cannot hang it.
  struct stat st;
  if (stat(path.c_str(), &st) != 0) throw failed("read");
  check_deck_file(path, st);
  const int fd = open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) throw failed("read");
  std::string text;
  try {
    if (fstat(fd, &st) != 0) throw failed("read");
    check_deck_file(path, st);
    const int flags = fcntl(fd, F_GETFL);
    if (flags < 0 || fcntl(fd, F_SETFL, flags & ~O_NONBLOCK) != 0) throw failed("read");
    // Read to the end, but never more than the limit: the file may grow, or be a /proc file
    // that reports size 0.
    char buf[65536];
    for (;;) {
      const ssize_t n = read(fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) throw failed("read");
      if (n == 0) break;
      text.append(buf, size_t(n));
      if (text.size() > kMaxDeckBytes)
        throw DeckError("the deck '" + path + "' is more than " + std::to_string(kMaxDeckBytes) +
                        " bytes; at most that is accepted");
    }
  } catch (...) {
    close(fd);
    throw;
  }
  close(fd);
  return text;
}

std::vector<Token> read_deck(const std::string& path) {
  return tokenize_deck(read_deck_text(path), path);
}

std::vector<Token> argument_tokens(const std::vector<std::string>& words, int first_index) {
  std::vector<Token> tokens;
  for (size_t k = 0; k < words.size(); ++k)
    tokens.push_back({words[k], "argument " + std::to_string(first_index + int(k))});
  return tokens;
}

}  // namespace osao
