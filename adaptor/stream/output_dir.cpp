#include "output_dir.h"

#include "file_kind.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <vector>

namespace osao {

namespace fs = std::filesystem;

namespace {

constexpr int kCreate = O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC;

// Writes all of `size` bytes; 0 or the errno of the failure (a short write: a full disk).
int write_all(int fd, const void* bytes, size_t size) {
  WriteSignalsHeld held;
  for (size_t done = 0; done < size;) {
    ssize_t n = ::write(fd, static_cast<const char*>(bytes) + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return n < 0 ? errno : ENOSPC;
    done += size_t(n);
  }
  return 0;
}

int open_directory(const fs::path& dir) {
  return ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
}

constexpr const char* kTemporaryMark = ".osao-tmp.";
// After a movie temporary's thread id; '-', which no extension starts with.
constexpr const char* kMovieTag = "-movie";

// This host, boot and PID namespace, as a temporary name carries them: a process id means
// something only there (another node on a shared file system, another container, has its own).
// The whole host name, the boot's id and the namespace's inode, hashed (FNV-1a, 64 bits) to one
// word: no two hosts' names fold together, and every host's first namespace has the same inode.
const std::string& process_space() {
  static const std::string space = [] {
    char host[256] = "";
    gethostname(host, sizeof host - 1);
    std::string boot;
    std::ifstream("/proc/sys/kernel/random/boot_id") >> boot;
    struct stat ns {};
    const unsigned long long inode = ::stat("/proc/self/ns/pid", &ns) == 0 ? ns.st_ino : 0;
    const std::string all = std::string(host) + '\n' + boot + '\n' + std::to_string(inode);
    char word[17];
    std::snprintf(word, sizeof word, "%016llx", static_cast<unsigned long long>(fnv1a(all)));
    return std::string(word);
  }();
  return space;
}

// The pid in one of osao's temporary names of this host and PID namespace, or 0: any other
// name (a user's ".notes.tmp4000000.txt", another node's temporary) is never osao's to sweep.
pid_t temporary_pid(const std::string& name) {
  const size_t at = name.find(kTemporaryMark);
  if (name.size() < 2 || name[0] != '.' || at == std::string::npos) return 0;
  const std::string own = kTemporaryMark + process_space() + ".";
  if (name.compare(at, own.size(), own) != 0) return 0;
  size_t end = at + own.size();
  long long pid = 0;
  while (end < name.size() && name[end] >= '0' && name[end] <= '9' && pid < (1LL << 31))
    pid = pid * 10 + (name[end++] - '0');
  if (end == at + own.size() || end >= name.size() || name[end] != '.') return 0;
  return pid < (1LL << 31) ? pid_t(pid) : 0;
}

}  // namespace

std::string error_text(int error) {
  rlimit files{};
  if ((error != EMFILE && error != ENFILE) || ::getrlimit(RLIMIT_NOFILE, &files) != 0)
    return std::strerror(error);
  if (error == ENFILE)
    return std::string(std::strerror(error)) + ": the system's table of open files is full";
  return std::string(std::strerror(error)) + ": this process may open " +
         std::to_string(files.rlim_cur) + " (ulimit -n); raise that limit";
}

OutputDir::OutputDir(const fs::path& dir, Mode mode, const std::string& movie)
    : path_(dir.empty() ? fs::path(".") : dir) {
  std::error_code cwd;  // a working directory that is gone: the path as given
  place_ = fs::absolute(path_, cwd);
  if (cwd) place_ = path_;
  if (mode == existing) {
    fd_ = open_directory(path_);
    if (fd_ < 0) throw std::runtime_error(error_text(errno));
    return;
  }
  std::error_code ec;
  made_ = fs::create_directories(path_, ec);
  struct stat there {};
  if (ec && ::stat(path_.c_str(), &there) == 0 && !S_ISDIR(there.st_mode))
    throw std::runtime_error("cannot create the output directory '" + dir.string() + "': it is " +
                             file_kind(there.st_mode) +
                             ", not a directory; remove it or choose another `output`");
  if (ec)
    throw std::runtime_error("cannot create the output directory '" + dir.string() +
                             "': " + ec.message());
  struct stat st {};
  linked_ = ::lstat(path_.c_str(), &st) == 0 && S_ISLNK(st.st_mode);
  fd_ = open_directory(path_);
  if (fd_ < 0)
    throw std::runtime_error("cannot open the output directory '" + path_.string() +
                             "': " + error_text(errno));
  remove_stale_temporaries(movie);
  const int error = probe_error(1);
  if (error == EMFILE || error == ENFILE)  // another output would not help
    throw std::runtime_error("cannot write in the output directory '" + dir.string() +
                             "': " + error_text(error));
  if (error)
    throw std::runtime_error("the output directory '" + dir.string() + "' is not writable (" +
                             error_text(error) + "); choose another `output`");
}

OutputDir::~OutputDir() {
  if (fd_ >= 0) ::close(fd_);
}

std::string OutputDir::temporary_name(const std::string& name) {
  return temporary_name(name, getpid(), long(gettid()));
}

std::string OutputDir::temporary_name(const std::string& name, long pid, long tid,
                                      const char* tag) {
  const fs::path p(name);
  return "." + p.stem().string() + kTemporaryMark + process_space() + "." + std::to_string(pid) +
         "." + std::to_string(tid) + tag + p.extension().string();
}

std::string OutputDir::movie_temporary_name(const std::string& name) {
  return movie_temporary_name(name, getpid(), long(gettid()));
}

std::string OutputDir::movie_temporary_name(const std::string& name, long pid, long tid) {
  return temporary_name(name, pid, tid, kMovieTag);
}

std::string OutputDir::path_of(const std::string& name) const {
  return path_ == "." ? name : (path_ / name).string();
}

void OutputDir::write_atomically(const std::string& name, const void* bytes, size_t size,
                                 const std::function<void()>& before_rename) const {
  const std::string temp = temporary_name(name);
  int fd = ::openat(fd_, temp.c_str(), kCreate, 0644);
  if (fd < 0 && errno == EEXIST) {  // left by an earlier process with this pid
    ::unlinkat(fd_, temp.c_str(), 0);
    fd = ::openat(fd_, temp.c_str(), kCreate, 0644);
  }
  int error = fd < 0 ? errno : write_all(fd, bytes, size);
  // Network file systems may report a full disk or quota only at close.
  if (fd >= 0 && ::close(fd) != 0 && !error) error = errno;
  if (!error && before_rename) {
    try {
      before_rename();
    } catch (...) {
      ::unlinkat(fd_, temp.c_str(), 0);
      throw;
    }
  }
  if (!error && ::renameat(fd_, temp.c_str(), fd_, name.c_str()) != 0) error = errno;
  if (error && fd >= 0) ::unlinkat(fd_, temp.c_str(), 0);
  if (error == EISDIR)
    throw NameTaken("cannot write '" + path_of(name) +
                    "': a directory is in its place; this file is not written (remove the "
                    "directory), the others go on");
  if (error) throw std::runtime_error("cannot write '" + path_of(name) + "': " + error_text(error));
}

void OutputDir::append_line(const std::string& name, const std::string& line) const {
  int fd = ::openat(fd_, name.c_str(),
                    O_WRONLY | O_APPEND | O_CREAT | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC,
                    0644);  // O_NONBLOCK: a FIFO put in the manifest's place is ENXIO, not a hang
  int error = fd < 0 ? errno : 0;
  struct stat before {};
  if (!error && ::fstat(fd, &before) != 0) error = errno;
  if (!error && !S_ISREG(before.st_mode)) error = EINVAL;
  if (!error) {
    WriteSignalsHeld held;
    ssize_t n = ::write(fd, line.data(), line.size());
    if (n >= 0 && n < ssize_t(line.size())) {  // a short write: the rest says why (EFBIG, ENOSPC)
      const ssize_t more = ::write(fd, line.data() + n, line.size() - size_t(n));
      n = more < 0 ? -1 : n + more;
    }
    if (n != ssize_t(line.size())) {
      error = n < 0 ? errno : ENOSPC;
      if (::ftruncate(fd, before.st_size) != 0) error = errno;
    }
  }
  if (fd >= 0 && ::close(fd) != 0 && !error) {
    error = errno;  // a network file system may say so only now
    int again = ::openat(fd_, name.c_str(), O_WRONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (again >= 0 && ::ftruncate(again, before.st_size) != 0) error = errno;
    if (again >= 0) ::close(again);
  }
  if (error)
    throw std::runtime_error("cannot append to '" + path_of(name) + "': " + why_not(name, error));
}

std::string OutputDir::why_not(const std::string& name, int error) const {
  if (error == ELOOP) return "it is a symbolic link, which osao does not follow; remove it";
  struct stat st {};
  if ((error == 0 || error == ENXIO || error == EINVAL) &&
      ::fstatat(fd_, name.c_str(), &st, AT_SYMLINK_NOFOLLOW) == 0 && !S_ISREG(st.st_mode))
    return std::string("it is ") + file_kind(st.st_mode) + ", not a regular file; remove it";
  return error_text(error);
}

std::string OutputDir::refuses(size_t bytes) {
  const int error = probe_error(bytes);
  if (error == ELOOP) return "it is a symbolic link now, which osao does not follow";
  return error ? error_text(error) : "";
}

// The directory by its path again (it may have vanished and come back): its last component
// never through a symbolic link put there since (a directory replaced by a link mid-run was
// followed, and the frames went where the link pointed).
int OutputDir::reopen() const {
  const fs::path leaf = place_.filename();
  if (linked_ || leaf.empty() || leaf == "." || leaf == "..") return open_directory(place_);
  const fs::path parent = place_.parent_path();
  const int up = open_directory(parent.empty() ? fs::path(".") : parent);
  if (up < 0) return -1;
  const int fd = ::openat(up, leaf.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  int error = errno;
  struct stat st {};  // a link is ENOTDIR with O_DIRECTORY: said as the link it is
  if (fd < 0 && ::fstatat(up, leaf.c_str(), &st, AT_SYMLINK_NOFOLLOW) == 0 && S_ISLNK(st.st_mode))
    error = ELOOP;
  ::close(up);
  errno = error;
  return fd;
}

int OutputDir::probe_error(size_t bytes) {
  const int fresh = reopen();
  if (fresh < 0) return errno;
  ::close(fd_);
  fd_ = fresh;
  // Not the frames' own names: a probe must never be taken for a frame.
  const std::string probe = temporary_name(".osao-write-test");
  int fd = ::openat(fd_, probe.c_str(), kCreate, 0600);
  if (fd < 0 && errno == EEXIST) {
    ::unlinkat(fd_, probe.c_str(), 0);
    fd = ::openat(fd_, probe.c_str(), kCreate, 0600);
  }
  if (fd < 0) return errno;
  static const std::vector<char> zeros(1 << 16);
  int error = 0;
  for (size_t done = 0; done < bytes && !error; done += zeros.size())
    error = write_all(fd, zeros.data(), std::min(zeros.size(), bytes - done));
  if (::close(fd) != 0 && !error) error = errno;
  ::unlinkat(fd_, probe.c_str(), 0);
  return error;
}

bool OutputDir::has(const std::string& name) const {
  struct stat st {};
  return ::fstatat(fd_, name.c_str(), &st, AT_SYMLINK_NOFOLLOW) == 0;
}

long long OutputDir::size_of(const std::string& name) const {
  struct stat st {};
  return ::fstatat(fd_, name.c_str(), &st, AT_SYMLINK_NOFOLLOW) == 0 ? st.st_size : -1;
}

std::string OutputDir::not_a_file(const std::string& name) const {
  struct stat st {};
  if (::fstatat(fd_, name.c_str(), &st, AT_SYMLINK_NOFOLLOW) != 0 || S_ISREG(st.st_mode)) return "";
  return S_ISLNK(st.st_mode) ? "a symbolic link, which osao does not follow"
                             : file_kind(st.st_mode);
}

std::string OutputDir::unwritable(const std::string& name) const {
  const int fd =
      ::openat(fd_, name.c_str(), O_WRONLY | O_APPEND | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return errno == ENOENT ? "" : error_text(errno);
  // At the file-size limit (RLIMIT_FSIZE) no line fits: 4 KiB is more than a line takes.
  struct stat st {};
  rlimit limit{};
  const bool full = ::fstat(fd, &st) == 0 && ::getrlimit(RLIMIT_FSIZE, &limit) == 0 &&
                    limit.rlim_cur != RLIM_INFINITY && rlim_t(st.st_size) + 4096 > limit.rlim_cur;
  ::close(fd);
  return full ? std::string(std::strerror(EFBIG)) + ", at the file-size limit of " +
                    std::to_string(limit.rlim_cur) + " bytes (ulimit -f)"
              : "";
}

void OutputDir::read_lines(
    const std::string& name,
    const std::function<void(std::string_view line, bool complete)>& each) const {
  const int fd = ::openat(fd_, name.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0 && errno == ENOENT) return;
  int error = fd < 0 ? errno : 0;
  struct stat st {};
  if (!error && ::fstat(fd, &st) != 0) error = errno;
  if (!error && !S_ISREG(st.st_mode)) error = S_ISDIR(st.st_mode) ? EISDIR : EINVAL;
  std::string line;  // a line the chunk ends inside, kept for the next
  std::vector<char> buf(size_t(1) << 16);
  try {
    for (ssize_t n = 0; !error && (n = ::read(fd, buf.data(), buf.size())) != 0;) {
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        error = errno;
        break;
      }
      std::string_view chunk(buf.data(), size_t(n));
      for (size_t end; (end = chunk.find('\n')) != std::string_view::npos;
           chunk.remove_prefix(end + 1)) {
        if (line.empty()) {
          each(chunk.substr(0, end + 1), true);
        } else {
          line.append(chunk.data(), end + 1);
          each(line, true);
          line.clear();
        }
      }
      line.append(chunk.data(), chunk.size());
    }
    if (!error && !line.empty()) each(line, false);
  } catch (...) {  // thrown by `each`
    if (fd >= 0) ::close(fd);
    throw;
  }
  if (fd >= 0) ::close(fd);
  if (error)
    throw std::runtime_error("cannot read '" + path_of(name) + "': " + why_not(name, error));
}

std::string OutputDir::read(const std::string& name) const {
  std::string text;
  read_lines(name, [&](std::string_view line, bool) { text.append(line); });
  return text;
}

void OutputDir::rewrite_lines(
    const std::string& name,
    const std::function<void(std::string_view line, bool complete, std::string& out)>& edit) const {
  const std::string temp = temporary_name(name);
  int fd = ::openat(fd_, temp.c_str(), kCreate, 0644);
  if (fd < 0 && errno == EEXIST) {  // left by an earlier process with this pid
    ::unlinkat(fd_, temp.c_str(), 0);
    fd = ::openat(fd_, temp.c_str(), kCreate, 0644);
  }
  int error = fd < 0 ? errno : 0;
  std::string out;
  try {
    read_lines(name, [&](std::string_view line, bool complete) {
      edit(line, complete, out);
      if (!error && out.size() >= (size_t(1) << 16))
        error = write_all(fd, out.data(), out.size()), out.clear();
    });
  } catch (...) {
    if (fd >= 0) ::close(fd), ::unlinkat(fd_, temp.c_str(), 0);
    throw;
  }
  if (!error && fd >= 0) error = write_all(fd, out.data(), out.size());
  // Network file systems may report a full disk or quota only at close.
  if (fd >= 0 && ::close(fd) != 0 && !error) error = errno;
  if (!error && ::renameat(fd_, temp.c_str(), fd_, name.c_str()) != 0) error = errno;
  if (error) {
    if (fd >= 0) ::unlinkat(fd_, temp.c_str(), 0);
    throw std::runtime_error("cannot write '" + path_of(name) + "': " + error_text(error));
  }
}

void OutputDir::remove(const std::string& name) const {
  ::unlinkat(fd_, name.c_str(), 0);
}

// flock: the lock belongs to the open file, so it conflicts between two opens in one process as
// between processes, and ends with its holder, however that ends. Taken on a read-only
// descriptor: a file open for writing would keep the file system from a read-only remount.
std::unique_ptr<OutputDir::Claim> OutputDir::claim(const std::string& name,
                                                   const std::string& owner) const {
  // The claim's own descriptor of the directory, taken first: without it the lock file could
  // not be removed (out of descriptors, it once stayed).
  const int dir = ::fcntl(fd_, F_DUPFD_CLOEXEC, 0);
  if (dir < 0)
    throw std::runtime_error("cannot create the lock file '" + path_of(name) +
                             "': " + error_text(errno));
  try {
    return claim_with(dir, name, owner);
  } catch (...) {
    ::close(dir);
    throw;
  }
}

std::unique_ptr<OutputDir::Claim> OutputDir::claim_with(int dir, const std::string& name,
                                                        const std::string& owner) const {
  for (int attempt = 0; attempt < 16; ++attempt) {
    const int fd =
        ::openat(fd_, name.c_str(), O_RDONLY | O_CREAT | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC, 0644);
    if (fd < 0)  // a socket there is ENXIO
      throw std::runtime_error("cannot create the lock file '" + path_of(name) +
                               "': " + why_not(name, errno));
    struct stat kind {};
    if (::fstat(fd, &kind) != 0 || !S_ISREG(kind.st_mode)) {  // a FIFO there: never waited on
      ::close(fd);
      throw std::runtime_error("cannot use the lock file '" + path_of(name) +
                               "': " + why_not(name, 0));
    }
    if (kind.st_nlink > 1) {  // a hard link: the holder's text would overwrite the other file
      ::close(fd);
      throw std::runtime_error("the lock file '" + path_of(name) +
                               "' is a hard link to another file, which osao would overwrite; "
                               "remove it");
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      char held[512];
      const ssize_t n = ::pread(fd, held, sizeof held, 0);
      ::close(fd);
      if (error != EWOULDBLOCK)
        throw std::runtime_error("cannot lock '" + path_of(name) + "': " + error_text(error));
      throw Claimed(n > 0 ? std::string(held, size_t(n)) : "another live osao context");
    }
    // The last holder removes the file before it lets go: if it did so after our open, the lock
    // is on a file that is gone, and we start again.
    struct stat mine {
    }, there{};
    if (::fstat(fd, &mine) == 0 && ::fstatat(fd_, name.c_str(), &there, AT_SYMLINK_NOFOLLOW) == 0 &&
        mine.st_ino == there.st_ino && mine.st_dev == there.st_dev) {
      // The holder's description is for messages only: a failure to write it changes nothing.
      const int text =
          ::openat(fd_, name.c_str(), O_WRONLY | O_TRUNC | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
      if (text >= 0) {
        write_all(text, owner.data(), owner.size());
        ::close(text);
      }
      return std::make_unique<Claim>(dir, name, fd);
    }
    ::close(fd);
  }
  throw std::runtime_error("cannot lock '" + path_of(name) + "': it is replaced again and again");
}

OutputDir::Claim::~Claim() {
  struct stat mine {
  }, there{};
  if (dir_ >= 0 && ::fstat(fd_, &mine) == 0 &&
      ::fstatat(dir_, name_.c_str(), &there, AT_SYMLINK_NOFOLLOW) == 0 &&
      mine.st_ino == there.st_ino && mine.st_dev == there.st_dev)
    ::unlinkat(dir_, name_.c_str(), 0);
  ::close(fd_);
  if (dir_ >= 0) ::close(dir_);
}

void OutputDir::remove_if_made_and_empty() const {
  if (made_) ::rmdir(place_.c_str());  // fails, leaving it, if anything is in it
}

void OutputDir::remove_stale_temporaries(const std::string& own_movie) const {
  const int fd = ::fcntl(fd_, F_DUPFD_CLOEXEC, 0);  // not inherited by ffmpeg
  DIR* dir = fd >= 0 ? ::fdopendir(fd) : nullptr;
  if (!dir) {
    if (fd >= 0) ::close(fd);
    return;
  }
  std::vector<std::string> stale;
  while (const dirent* e = ::readdir(dir)) {
    const pid_t pid = temporary_pid(e->d_name);
    // Only regular files of a process that is gone: a live run's temporaries stay.
    if (pid > 0 && pid != getpid() && ::kill(pid, 0) != 0 && errno == ESRCH && e->d_type == DT_REG)
      stale.push_back(e->d_name);
  }
  ::closedir(dir);
  const size_t tag = std::strlen(kMovieTag);
  for (const auto& name : stale) {
    // A frame, page, list or probe half written is of no use. A movie is: ffmpeg finishes it
    // when the process that fed it dies, so it is put in its name's place (if free, and not the
    // movie this run writes), else kept beside. Only a movie's temporary has the tag after its
    // thread id.
    size_t tid = name.find('.', name.find(kTemporaryMark) + std::strlen(kTemporaryMark) + 17);
    while (++tid < name.size() && name[tid] >= '0' && name[tid] <= '9') continue;
    if (name.compare(std::min(tid, name.size()), tag, kMovieTag) == 0) {
      const std::string ext = name.substr(tid + tag);
      const std::string movie = name.substr(1, name.find(kTemporaryMark) - 1) + ext;
      const std::string pid = std::to_string(temporary_pid(name));
      struct stat st {};
      const bool free =
          movie != own_movie && ::fstatat(fd_, movie.c_str(), &st, AT_SYMLINK_NOFOLLOW) != 0;
      const std::string kept =
          free ? movie : fs::path(movie).stem().string() + ".recovered-" + pid + ext;
      if (::renameat(fd_, name.c_str(), fd_, kept.c_str()) == 0) continue;
    }
    ::unlinkat(fd_, name.c_str(), 0);
  }
}

}  // namespace osao
