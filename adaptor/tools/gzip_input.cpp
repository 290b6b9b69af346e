#include "tools/gzip_input.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <climits>

namespace osao {

GzipBuf::~GzipBuf() {
  if (file_) gzclose_r(file_);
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

std::string_view GzipBuf::head() {
  if (gptr() == egptr()) underflow();
  return std::string_view(gptr(), size_t(egptr() - gptr()));
}

bool GzipBuf::open_descriptor(int fd) {
  file_ = gzdopen(fd, "rb");
  if (!file_) {
    const int e = errno;
    close(fd);
    errno = e ? e : ENOMEM;
    return false;
  }
  constexpr unsigned kBuffer = 1u << 18;  // zlib's own buffers: 256 KiB of input at a time
  gzbuffer(file_, kBuffer);
  buffer_.resize(kBuffer);
  return true;
}

GzipBuf::int_type GzipBuf::underflow() {
  if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
  if (!file_) return traits_type::eof();
  const int n = gzread(file_, buffer_.data(), unsigned(buffer_.size()));
  if (n <= 0) {
    int code = Z_OK;
    const char* what = gzerror(file_, &code);
    // A .gz cut short reads as its end with Z_BUF_ERROR: as much an error as a corrupt one.
    if (n < 0 || code == Z_BUF_ERROR) {
      // zlib names the file by its descriptor ("<fd:3>: unexpected end of file"): the message
      // names it already.
      std::string why = what ? what : "zlib error";
      if (why.rfind("<fd:", 0) == 0 && why.find(">: ") != std::string::npos)
        why.erase(0, why.find(">: ") + 3);
      error_ = "not a whole gzip file (" + why + ")";
    }
    return traits_type::eof();
  }
  setg(buffer_.data(), buffer_.data(), buffer_.data() + n);
  return traits_type::to_int_type(*gptr());
}

}  // namespace osao
