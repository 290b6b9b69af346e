// A file read gzip'ed or not, told apart by its first bytes (gzip's magic number), so that a
// reader told apart by content (`dump custom/gz`'s .gz, or a plain dump of any name) needs
// nothing else. Reads hand over what has arrived: a frame that came down a pipe is read at once,
// not when 256 KiB more have come or the writer closed it (zlib's gzread waits for the whole
// request). What inflating found wrong (a corrupt or cut .gz) is error() at the end.
#pragma once

#include <zlib.h>

#include <atomic>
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
  // The first bytes, read but not taken, with what has come since the last call (waiting for
  // some where none has), up to 64 KiB: what a format is told by, without reading the file
  // twice (standard input cannot be), and from a pipe without waiting for more than it needs.
  std::string_view head_more();
  bool head_is_whole() const { return head_whole_; }  // the end, or 64 KiB: no more to come
  // The stop flag ended the wait for a pipe: what was read last is a frame cut short.
  bool stopped() const { return stopped_; }
  const std::string& error() const { return error_; }  // empty unless reading or inflating failed
  // While a pipe is waited for, a non-zero `*flag` (a signal handler's) ends the input there
  // (stopped()); for the process.
  static void stop_waiting_when(const std::atomic<int>* flag) { stop_ = flag; }

 protected:
  int_type underflow() override;

 private:
  bool open_descriptor(int fd);
  size_t produce(char* to, size_t room);  // at least one byte, 0 at the end
  size_t read_some(char* to, size_t room);
  bool fill_raw();

  int fd_ = -1;
  bool waits_ = false;  // a pipe, FIFO or terminal: polled, so that a signal can end the wait
  bool decided_ = false, gzip_ = false, stream_end_ = false, raw_end_ = false;
  bool head_whole_ = false, stopped_ = false;
  z_stream z_{};
  bool z_open_ = false;
  std::vector<char> raw_;     // gzip's input: compressed bytes
  std::vector<char> buffer_;  // what is handed over
  std::string error_;
  static const std::atomic<int>* stop_;
};

// An istream over a GzipBuf.
class GzipInput : public std::istream {
 public:
  GzipInput() : std::istream(&buf_) {}
  bool open(const std::string& path) { return buf_.open(path); }
  bool open_stdin() { return buf_.open_stdin(); }
  std::string_view head_more() { return buf_.head_more(); }
  bool head_is_whole() const { return buf_.head_is_whole(); }
  bool stopped() const { return buf_.stopped(); }
  const std::string& error() const { return buf_.error(); }

 private:
  GzipBuf buf_;
};

}  // namespace osao
