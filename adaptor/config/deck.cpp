#include "deck.h"

#include "file_kind.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace osao {

namespace {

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

// One pass over deck text; each method takes one kind of thing at text_[i_].
class Tokenizer {
 public:
  Tokenizer(const std::string& text, const std::string& source) : text_(text), source_(source) {}
  std::vector<Token> run();

 private:
  std::string where(int line, int column) const {
    if (line_base_ < 0) return source_;  // `#line 0`: the source has no lines
    return source_ + ":" + std::to_string(line + line_base_) + ":" + std::to_string(column);
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw DeckError(where(line_, column_) + ": " + what);
  }
  void finish();
  void quoted(char c);
  void comment();
  void continuation();
  void expand();
  void end_of_line();

  const std::string& text_;
  std::string source_;
  std::vector<Token> tokens_;
  size_t i_ = 0;
  int line_ = 1, column_ = 1;
  int line_base_ = 0;  // added to line_ in positions (`#line`); -1: none
  std::string current_;
  size_t expanded_ = 0;  // bytes added by ${} so far: bounded like the deck itself
  int token_line_ = 0, token_column_ = 0;
  bool in_token_ = false, quoted_ = false;
};

void Tokenizer::finish() {
  if (current_.size() > kMaxWordBytes)
    throw DeckError(where(token_line_, token_column_) + ": a word of " +
                    std::to_string(current_.size()) + " bytes; values and file names are at most " +
                    std::to_string(kMaxWordBytes) + " bytes");
  if (in_token_) tokens_.push_back({current_, where(token_line_, token_column_)});
  current_.clear();
  in_token_ = false;
}

void Tokenizer::quoted(char c) {
  if (c == '"') {
    quoted_ = false;
  } else if (c == '\n') {
    throw DeckError(where(token_line_, token_column_) + ": a quote that is not closed on its line");
  } else {
    current_ += c;
  }
  ++i_, ++column_;
}

// A comment runs to the end of the line. `#line N "NAME"` at the start of a line (as C has it)
// says that the next line is line N of NAME, for messages; N = 0: NAME has no lines (a host's
// own words, such as "the fix line").
void Tokenizer::comment() {
  const size_t start = i_;
  while (i_ < text_.size() && text_[i_] != '\n') ++i_, ++column_;
  if (column_ - int(i_ - start) != 1 || text_.compare(start, 6, "#line ") != 0 ||
      !std::isdigit(static_cast<unsigned char>(text_[std::min(start + 6, i_ - 1)])))
    return;  // a plain comment
  const std::string directive = text_.substr(start + 6, i_ - start - 6);
  const size_t open = directive.find('"'), close = directive.rfind('"');
  char* end = nullptr;
  const long n = std::strtol(directive.c_str(), &end, 10);
  if (open == std::string::npos || close == open || end != directive.c_str() + open - 1 || n < 0 ||
      n > (1L << 30))
    fail("'#line' needs a line number and a quoted name: #line 1 \"run.deck\"");
  source_ = directive.substr(open + 1, close - open - 1);
  line_base_ = n == 0 ? -1 : int(n) - (line_ + 1);
}

// `&` continues a line: only blanks (or a comment) may follow it.
void Tokenizer::continuation() {
  size_t j = i_ + 1;
  while (j < text_.size() && (text_[j] == ' ' || text_[j] == '\t' || text_[j] == '\r')) ++j;
  if (j < text_.size() && text_[j] == '#')
    while (j < text_.size() && text_[j] != '\n') ++j;
  if (j < text_.size() && text_[j] != '\n')
    fail("'&' continues a line only at its end; put it last on the line");
  if (j >= text_.size()) fail("the deck ends after '&', which continues a line");
  finish();
  i_ = j + 1, ++line_, column_ = 1;
}

// ${NAME}: the value is taken literally, with no further ${} inside it (no nesting or loops).
void Tokenizer::expand() {
  size_t j = i_ + 2;
  while (j < text_.size() && is_name_char(text_[j])) ++j;
  if (j >= text_.size() || text_[j] != '}' || j == i_ + 2)
    fail("'${' must be followed by a variable name and '}', like ${HOME}");
  const std::string name = text_.substr(i_ + 2, j - i_ - 2);
  const char* value = std::getenv(name.c_str());
  if (!value)
    fail("environment variable " + name + " is not set; export it or write the value itself");
  // The same rule as for the deck's own bytes: a value would carry a terminal's escapes into
  // every message that quotes it, or a line break into a word.
  for (const char* c = value; *c; ++c)
    if (static_cast<unsigned char>(*c) < 32 || *c == 127)
      fail("environment variable " + name + " holds a control character (byte " +
           std::to_string(static_cast<unsigned char>(*c)) + "); set it to plain text");
  current_ += value;
  expanded_ += std::strlen(value);
  if (expanded_ > kMaxDeckBytes)
    fail("${} values add up to more than " + std::to_string(kMaxDeckBytes) + " bytes");
  column_ += int(j + 1 - i_);
  i_ = j + 1;
}

void Tokenizer::end_of_line() {
  finish();
  tokens_.push_back({"\n", where(line_, column_)});  // ends a setting
  ++i_, ++line_, column_ = 1;
}

std::vector<Token> Tokenizer::run() {
  // A byte-order mark, as some editors write at the start: not part of the first keyword.
  if (text_.compare(0, 3, "\xEF\xBB\xBF") == 0) i_ = 3;
  while (i_ < text_.size()) {
    const char c = text_[i_];
    if (c == '\0' || (static_cast<unsigned char>(c) < 32 && c != '\n' && c != '\t' && c != '\r'))
      fail("a control character (byte " + std::to_string(static_cast<unsigned char>(c)) +
           ") in the deck; is this a text file?");
    if (quoted_ && c != '$') {  // ${NAME} is replaced inside quotes too
      quoted(c);
    } else if (c == '#') {
      comment();
    } else if (c == '&') {
      continuation();
    } else if (c == '\n') {
      end_of_line();
    } else if (c == ' ' || c == '\t' || c == '\r') {
      finish();
      ++i_, ++column_;
    } else {
      if (!in_token_) in_token_ = true, token_line_ = line_, token_column_ = column_;
      if (c == '"') {
        quoted_ = true;
        ++i_, ++column_;
      } else if (c == '$' && i_ + 1 < text_.size() && text_[i_ + 1] == '{') {
        expand();
      } else {
        current_ += c;
        ++i_, ++column_;
      }
    }
  }
  if (quoted_) throw DeckError(where(token_line_, token_column_) + ": a quote that is not closed");
  finish();
  return std::move(tokens_);
}

}  // namespace

std::vector<Token> tokenize_deck(const std::string& text, const std::string& source) {
  if (text.size() > kMaxDeckBytes)
    throw DeckError(source + ": the deck is " + std::to_string(text.size()) + " bytes; at most " +
                    std::to_string(kMaxDeckBytes) + " are accepted");
  return Tokenizer(text, source).run();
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

std::vector<Token> read_deck_settings(const char* deck_file, const char* deck_text) {
  // A deck file's own `deck` line, whether the file was named first or by a line of the text.
  auto no_deck_line = [](const std::vector<Token>& file) {
    for (size_t i = 0; i < file.size(); ++i)
      if (file[i].text == "deck" && (i == 0 || file[i - 1].text == "\n"))
        throw DeckError("keyword 'deck' at " + file[i].where +
                        ": a deck file cannot read another; put its settings in this one");
    return file;
  };
  if (deck_file) return no_deck_line(read_deck(deck_file));
  std::vector<Token> given = tokenize_deck(deck_text, "deck text"), tokens;
  for (size_t i = 0; i < given.size(); ++i) {
    const bool starts_setting = i == 0 || given[i - 1].text == "\n";
    if (!starts_setting || given[i].text != "deck") {
      tokens.push_back(given[i]);
      continue;
    }
    if (i + 1 >= given.size() || given[i + 1].text == "\n" ||
        (i + 2 < given.size() && given[i + 2].text != "\n"))
      throw DeckError("keyword 'deck' at " + given[i].where +
                      ": give one file name after it: deck FILE");
    for (Token& t : no_deck_line(read_deck(given[++i].text))) tokens.push_back(std::move(t));
    tokens.push_back({"\n", given[i].where});
  }
  return tokens;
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
