#include "tools/gzip_input.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>

namespace osao {

namespace {

constexpr size_t kBuffer = size_t(1) << 18;  // 256 KiB handed over, or read compressed, at a time
constexpr size_t kHeadBytes = size_t(1) << 16;  // every format is told within them

bool gzip_magic(const unsigned char* p) {
  return p[0] == 0x1f && p[1] == 0x8b;
}

}  // namespace

const std::atomic<int>* GzipBuf::stop_ = nullptr;

GzipBuf::~GzipBuf() {
  if (z_open_) inflateEnd(&z_);
  if (fd_ >= 0) close(fd_);
}

bool GzipBuf::open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  return fd >= 0 && open_descriptor(fd);
}

// A copy of the descriptor, so that closing the stream leaves the process's standard input.
bool GzipBuf::open_stdin() {
  const int fd = fcntl(STDIN_FILENO, F_DUPFD_CLOEXEC, 0);
  return fd >= 0 && open_descriptor(fd);
}

bool GzipBuf::open_descriptor(int fd) {
  struct stat st {};
  if (fstat(fd, &st) != 0) {
    const int e = errno;
    close(fd);
    errno = e;
    return false;
  }
  fd_ = fd;
  waits_ = !S_ISREG(st.st_mode);
  return true;
}

std::string_view GzipBuf::head_more() {
  if (fd_ < 0) return {};
  if (buffer_.empty()) buffer_.resize(kBuffer);
  if (gptr() != nullptr && gptr() != buffer_.data())  // read from already: what is left of it
    return std::string_view(gptr(), size_t(egptr() - gptr()));
  char* b = buffer_.data();
  size_t have = egptr() ? size_t(egptr() - b) : 0;
  if (!head_whole_) {
    const size_t n = produce(b + have, buffer_.size() - have);
    have += n;
    head_whole_ = n == 0 || have >= kHeadBytes;
  }
  setg(b, b, b + have);
  return std::string_view(b, have);
}

GzipBuf::int_type GzipBuf::underflow() {
  if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
  if (fd_ < 0) return traits_type::eof();
  if (buffer_.empty()) buffer_.resize(kBuffer);
  const size_t n = produce(buffer_.data(), buffer_.size());
  if (n == 0) return traits_type::eof();
  setg(buffer_.data(), buffer_.data(), buffer_.data() + n);
  return traits_type::to_int_type(*gptr());
}

// What has arrived, up to `room` bytes: from a pipe as soon as any has, where zlib's gzread
// waited until the whole request was met or the writer closed the pipe. Waiting on a pipe is
// polled, so that the stop flag (a Ctrl-C) ends it (stopped_). A regular file is read on: its
// reads do not wait, and the frame being read is finished.
size_t GzipBuf::read_some(char* to, size_t room) {
  for (;;) {
    if (waits_) {
      if (stop_ && stop_->load() != 0) return stopped_ = true, 0;
      pollfd p{fd_, POLLIN, 0};
      const int r = poll(&p, 1, 200);
      if (r == 0 || (r < 0 && errno == EINTR)) continue;
    }
    const ssize_t n = ::read(fd_, to, room);
    if (n >= 0) return size_t(n);
    if (errno == EINTR || errno == EAGAIN) continue;
    error_ = std::string("read failed: ") + std::strerror(errno);
    return 0;
  }
}

// More compressed bytes after those not yet inflated; false at the end (or a stop).
bool GzipBuf::fill_raw() {
  if (raw_end_) return false;
  if (raw_.empty()) raw_.resize(kBuffer);
  const size_t left = z_.avail_in;
  if (left > 0 && z_.next_in != reinterpret_cast<Bytef*>(raw_.data()))
    std::memmove(raw_.data(), z_.next_in, left);
  const size_t n = left < raw_.size() ? read_some(raw_.data() + left, raw_.size() - left) : 0;
  z_.next_in = reinterpret_cast<Bytef*>(raw_.data());
  z_.avail_in = uInt(left + n);
  if (n == 0) raw_end_ = true;
  return n > 0;
}

size_t GzipBuf::produce(char* to, size_t room) {
  if (!error_.empty()) return 0;
  if (!decided_) {  // told by the first two bytes
    while (z_.avail_in < 2 && fill_raw()) {
    }
    decided_ = true;
    gzip_ = z_.avail_in >= 2 && gzip_magic(z_.next_in);
    if (gzip_) {
      if (inflateInit2(&z_, 15 + 16) != Z_OK) {  // 16: a gzip header and trailer
        error_ = "cannot inflate (zlib: out of memory)";
        return 0;
      }
      z_open_ = true;
    }
  }
  if (!gzip_) {  // as it is: what was read to tell it first
    if (z_.avail_in > 0) {
      const size_t n = std::min(room, size_t(z_.avail_in));
      std::memcpy(to, z_.next_in, n);
      z_.next_in += n, z_.avail_in -= uInt(n);
      return n;
    }
    return raw_end_ ? 0 : read_some(to, room);
  }
  for (;;) {
    if (stream_end_) {
      // Another gzip member (gzip -c a b > ab, a file appended to) or the end; what follows
      // that is no gzip is left unread, as gzread leaves it.
      while (z_.avail_in < 2 && fill_raw()) {
      }
      if (z_.avail_in < 2 || !gzip_magic(z_.next_in)) return 0;
      inflateReset(&z_);
      stream_end_ = false;
    }
    if (z_.avail_in == 0 && !fill_raw()) {
      // A .gz cut short: as much an error as a corrupt one (unless a stop ended the wait).
      if (error_.empty() && !stopped_) error_ = "not a whole gzip file (unexpected end of file)";
      return 0;
    }
    z_.next_out = reinterpret_cast<Bytef*>(to);
    z_.avail_out = uInt(std::min(room, size_t(UINT32_MAX)));
    const uInt asked = z_.avail_out;
    const int r = inflate(&z_, Z_NO_FLUSH);
    const size_t made = asked - z_.avail_out;
    if (r == Z_STREAM_END) {
      stream_end_ = true;
    } else if (r != Z_OK && r != Z_BUF_ERROR) {
      error_ = std::string("not a whole gzip file (") + (z_.msg ? z_.msg : "corrupt data") + ")";
      return made;
    }
    if (made > 0) return made;
  }
}

}  // namespace osao
