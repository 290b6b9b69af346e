#include "output_dir.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace osao {

namespace fs = std::filesystem;

void prepare_output_directory(const fs::path& dir) {
  std::error_code ec;
  if (!dir.empty()) fs::create_directories(dir, ec);
  if (ec)
    throw std::runtime_error("cannot create the output directory '" + dir.string() +
                             "': " + ec.message());
  std::string why = output_refuses(dir, 1);
  if (!why.empty())
    throw std::runtime_error("the output directory '" + dir.string() + "' is not writable (" + why +
                             "); choose another `output`");
}

std::string output_refuses(const fs::path& dir, size_t bytes) {
  // Not the frames' own names: a probe must never be taken for a frame.
  const fs::path probe = (dir.empty() ? fs::path(".") : dir) / ".osao-write-test";
  int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return std::strerror(errno);
  static const std::vector<char> zeros(1 << 16);
  int error = 0;
  for (size_t done = 0; done < bytes && !error;) {
    ssize_t n = ::write(fd, zeros.data(), std::min(zeros.size(), bytes - done));
    if (n > 0)
      done += size_t(n);
    else if (n == 0 || errno != EINTR)
      error = n == 0 ? ENOSPC : errno;
  }
  if (::close(fd) != 0 && !error) error = errno;
  ::unlink(probe.c_str());
  return error ? std::strerror(error) : "";
}

void append_line(const std::string& path, const std::string& line) {
  auto fail = [&](int error) {
    throw std::runtime_error("cannot append to '" + path + "': " + std::strerror(error));
  };
  int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) fail(errno);
  struct stat before {};
  int error = ::fstat(fd, &before) == 0 ? 0 : errno;
  if (!error) {
    ssize_t n = ::write(fd, line.data(), line.size());
    if (n != ssize_t(line.size())) {
      error = n < 0 ? errno : ENOSPC;  // a short write: the disk filled up in the middle
      if (::ftruncate(fd, before.st_size) != 0) error = errno;
    }
  }
  if (::close(fd) != 0 && !error) {
    error = errno;  // a network file system may say so only now
    if (::truncate(path.c_str(), before.st_size) != 0) error = errno;
  }
  if (error) fail(error);
}

}  // namespace osao
