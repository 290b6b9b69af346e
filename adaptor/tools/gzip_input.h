// A file read through zlib, gzip'ed or not: zlib reads a file without gzip's header as it is,
// so a reader told apart by content (`dump custom/gz`'s .gz, or a plain dump of any name) needs
// nothing else. What inflating found wrong (a corrupt or cut .gz) is error() at the end.
#pragma once

#include <zlib.h>

#include <istream>
#include <streambuf>
#include <string>
#include <string_view>
#include <vector>

namespace osao {

class GzipBuf : public std::streambuf {
 public:
  GzipBuf() = default;
  ~GzipBuf() override;
  GzipBuf(const GzipBuf&) = delete;
  GzipBuf& operator=(const GzipBuf&) = delete;
  bool open(const std::string& path);  // false with errno set
  bool open_stdin();                   // standard input, a pipe perhaps
  // The first bytes (up to 256 KiB), read but not taken: what a format is told by, without
  // reading the file twice (standard input cannot be).
  std::string_view head();
  const std::string& error() const { return error_; }  // empty unless inflating failed

 protected:
  int_type underflow() override;

 private:
  bool open_descriptor(int fd);
  gzFile file_ = nullptr;
  std::vector<char> buffer_;
  std::string error_;
};

// An istream over a GzipBuf.
class GzipInput : public std::istream {
 public:
  GzipInput() : std::istream(&buf_) {}
  bool open(const std::string& path) { return buf_.open(path); }
  bool open_stdin() { return buf_.open_stdin(); }
  std::string_view head() { return buf_.head(); }
  const std::string& error() const { return buf_.error(); }

 private:
  GzipBuf buf_;
};

}  // namespace osao
