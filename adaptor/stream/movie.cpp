#include "movie.h"

#include "file_kind.h"
#include "output_dir.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

extern char** environ;

namespace osao {

namespace {

// The ffmpeg a shell would run, or "".
std::string find_on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    std::string candidate = (dir.empty() ? "." : dir) + "/" + program;
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return "";
}

// The last lines of ffmpeg's messages, on one line.
std::string tail(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  if (text.size() > 600) text = "..." + text.substr(text.size() - 600);
  for (char& ch : text)
    if (ch == '\n' || ch == '\r') ch = ' ';
  return text;
}

std::string extension_of(const std::string& file) {
  std::string ext = std::filesystem::path(file).extension().string();
  for (char& ch : ext) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  return ext;
}

bool h264_container(const std::string& file) {
  const std::string ext = extension_of(file);
  return ext == ".mp4" || ext == ".mov" || ext == ".m4v" || ext == ".mkv";
}

// ffmpeg's muxer for the name's extension: ffmpeg writes to a descriptor, whose name says none.
std::string muxer_of(const std::string& file) {
  const std::string ext = extension_of(file);
  if (ext == ".mkv") return "matroska";
  if (ext == ".m4v") return "mp4";
  if (ext == ".mpg" || ext == ".mpeg") return "mpeg";
  if (ext == ".ogv") return "ogg";
  return ext.empty() ? "mp4" : ext.substr(1);  // mp4, mov, avi, webm, gif, ... as ffmpeg names them
}

// How long ffmpeg may take none of a frame before it is taken as stopped or hung (SIGSTOP, a
// stalled disk) and the movie is dropped: 5 s, and a second more per 10 MB of frame, since
// ffmpeg reads nothing while it encodes the previous frame.
int stall_limit_ms(size_t frame_bytes) {
  return 5000 + int(std::min<size_t>(frame_bytes / 10000000, 600)) * 1000;
}

// What is at the movie's name or its log's, which a finished movie or a failed ffmpeg's messages
// replace (renamed into place, never written through): a symbolic link, anything but a regular
// file, and for the log a hard link are refused, as at every other output. True if a file is
// there.
bool check_replaceable(const std::string& path, const char* what, bool hard_links) {
  struct stat there {};
  if (::lstat(path.c_str(), &there) != 0) return false;
  if (S_ISLNK(there.st_mode))
    throw std::runtime_error(std::string(what) + " " + path +
                             " is a symbolic link, which osao does not follow; remove it");
  if (!S_ISREG(there.st_mode))
    throw std::runtime_error(std::string(what) + " " + path + " is " + file_kind(there.st_mode) +
                             ", not a regular file; remove it or choose another name");
  if (!hard_links && there.st_nlink > 1)
    throw std::runtime_error(std::string(what) + " " + path +
                             " is a hard link to another file, which osao would overwrite; "
                             "remove it or choose another name");
  return there.st_size > 0;
}

// A new file for ffmpeg beside the movie, with osao's temporary name `temp` (O_EXCL: a second
// stream of this thread writing the same movie finds it taken), never through a link, read
// and written.
int open_fresh(const std::string& temp, const char* what) {
  const int fd = ::open(temp.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd >= 0) return fd;
  if (errno == EEXIST)
    throw std::runtime_error(std::string(what) + " " + temp +
                             " exists: another stream of this process writes the same movie; "
                             "give each its own");
  throw std::runtime_error(std::string("cannot open ") + what + " " + temp + ": " +
                           error_text(errno));
}

// `file` from the root, as the working directory is now; as given where that cannot be told.
std::string absolute(const std::string& file) {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::absolute(file, ec);
  return ec ? file : p.string();
}

// `movie`: the movie's own temporary, which a later run's sweep recovers (OutputDir).
std::string temporary_beside(const std::string& file, bool movie) {
  const std::filesystem::path p(file);
  const std::string name = p.filename().string();
  return (p.parent_path() /
          (movie ? OutputDir::movie_temporary_name(name) : OutputDir::temporary_name(name)))
      .string();
}

}  // namespace

Movie::Movie(const std::string& file, int fps, int width, int height)
    : file_(file),
      log_(file + ".ffmpeg.log"),
      place_(absolute(file)),
      width_(width),
      height_(height) {
  const std::string ffmpeg = find_on_path("ffmpeg");
  if (ffmpeg.empty())
    throw std::runtime_error("`movie " + file +
                             "` needs ffmpeg, which is not on PATH: install the Debian package "
                             "ffmpeg (apt-get install ffmpeg)");
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  const std::string rate = std::to_string(fps);
  std::vector<std::string> args = {ffmpeg, "-nostdin", "-hide_banner", "-loglevel", "error", "-y",
                                   "-f",   "rawvideo", "-pix_fmt",     "rgb24",     "-s",    size,
                                   "-r",   rate,       "-i",           "pipe:0"};
  if (h264_container(file)) {
    // Players expect 4:2:0 H.264, which needs even sizes: pad odd ones by a pixel. The frames'
    // sRGB made Y'CbCr with BT.709's matrix in limited range, and the stream tagged so: players
    // take untagged HD as BT.709, and ffmpeg's default matrix is BT.601's (up to 40/255 off).
    for (const char* a :
         {"-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2,scale=out_color_matrix=bt709:out_range=tv",
          "-pix_fmt", "yuv420p", "-colorspace", "bt709", "-color_primaries", "bt709", "-color_trc",
          "bt709", "-color_range", "tv"})
      args.push_back(a);
  }
  // The same bytes from the same frames, wherever the run goes: a fixed number of encoder
  // threads (ffmpeg's default is one per CPU it may use, and x264's frames depend on it: under
  // mpirun a 1-rank run is bound to one core, a 4-rank run on 2 cores to none, so the same
  // pictures gave another movie), and no random ids (Matroska's, WebM's) or version tags.
  for (const char* a : {"-threads", "4", "-fflags", "+bitexact"}) args.push_back(a);
  // The movie as the descriptor checked below (fd 3 in ffmpeg): ffmpeg reopens it through
  // /proc, a file it can seek in, as MP4 needs; no name of the user's is opened by ffmpeg.
  for (const std::string& a :
       {std::string("-f"), muxer_of(file), std::string("file:/proc/self/fd/3")})
    args.push_back(a);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  // A socket pair rather than a pipe: send() with MSG_NOSIGNAL reports a dead ffmpeg as EPIPE
  // instead of raising SIGPIPE, which would end the simulation.
  int fds[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0)
    throw std::runtime_error(std::string("movie: cannot make a pipe for ffmpeg: ") +
                             error_text(errno));
  shutdown(fds[0], SHUT_RD);
  int movie = -1, log = -1;
  try {
    // ffmpeg writes a temporary beside the movie, renamed onto it only when ffmpeg has
    // finished a movie of at least one frame: a failed set-up, a run without frames, a
    // format ffmpeg refuses or a second run writing the same movie never cuts the one there.
    replaced_ = check_replaceable(file, "the movie", /*hard_links=*/true);
    check_replaceable(log_, "movie: ffmpeg's log", /*hard_links=*/false);
    temp_ = temporary_beside(place_, /*movie=*/true);
    movie = open_fresh(temp_, "the movie's temporary");
    // ffmpeg's messages (a few lines: -loglevel error) go to a file in memory: written to the
    // log's name only when ffmpeg fails (reap), so that a run killed with SIGKILL leaves no
    // empty log behind, a FIFO or link put at that name mid-run is never read or written, and
    // a full disk, which is often why ffmpeg failed, does not take them too.
    log = memfd_create("osao-ffmpeg-log", MFD_CLOEXEC);
    if (log < 0) {  // a kernel without memfd: a file without a name beside the movie
      const std::string log_temp = temporary_beside(log_, /*movie=*/false);
      log = open_fresh(log_temp, "movie: ffmpeg's log");
      ::unlink(log_temp.c_str());
    }
  } catch (...) {
    close(fds[0]), close(fds[1]);
    if (movie >= 0) close(movie), ::unlink(temp_.c_str());  // ours: made just now
    throw;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 0);
  posix_spawn_file_actions_adddup2(&actions, log, 1);  // not the caller's stdout: a pipe of
  posix_spawn_file_actions_adddup2(&actions, log, 2);  // its own would wait on ffmpeg too
  posix_spawn_file_actions_adddup2(&actions, movie, 3);
  // ffmpeg in a process group of its own: a Ctrl-C at the terminal is the host's to handle
  // (osao-render finishes its frame and then the movie); ffmpeg, sent it too, would end the
  // movie early and fail the next frame's write. It still ends when its input closes.
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attributes, 0);
  int rc = posix_spawn(&pid_, ffmpeg.c_str(), &actions, &attributes, argv.data(), environ);
  posix_spawnattr_destroy(&attributes);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]), close(movie);
  log_fd_ = log;
  if (rc != 0) {
    close(fds[0]), close(log);
    ::unlink(temp_.c_str());
    pid_ = -1;
    throw std::runtime_error("movie: cannot start " + ffmpeg + ": " + error_text(rc));
  }
  pipe_ = fds[0];
}

Movie::~Movie() {
  if (!reaped_) reap("at the end");
  if (log_fd_ >= 0) ::close(log_fd_);
  if (!temp_.empty()) ::unlink(temp_.c_str());  // not finished: the movie there stays
}

bool Movie::add(const FrameImage& image) {
  if (!alive()) return false;
  rgb_.resize(size_t(width_) * height_ * 3);
  for (size_t p = 0, n = size_t(width_) * height_; p < n; ++p)
    for (int ch = 0; ch < 3; ++ch) rgb_[3 * p + ch] = image.rgba[4 * p + ch];
  // Non-blocking sends and a bounded wait between them: a stopped ffmpeg must not hold the
  // simulation.
  using Clock = std::chrono::steady_clock;
  const int limit_ms = stall_limit_ms(rgb_.size());
  auto last_progress = Clock::now();
  for (size_t sent = 0; sent < rgb_.size();) {
    ssize_t n = send(pipe_, rgb_.data() + sent, rgb_.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      sent += size_t(n);
      last_progress = Clock::now();
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      const auto waited =
          std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - last_progress)
              .count();
      if (waited < limit_ms) {
        pollfd p{pipe_, POLLOUT, 0};
        poll(&p, 1, int(std::min<long long>(limit_ms - waited, 1000)));
        continue;
      }
      kill(pid_, SIGKILL);  // also ends a stopped process
      reap("while taking frames");
      error_ = "movie " + file_ + ": ffmpeg took no data for " + std::to_string(limit_ms / 1000) +
               " s (stopped or hung), and osao ended it";
      return false;
    }
    const int error = n < 0 ? errno : EPIPE;
    reap("while taking frames");
    if (error_.empty())
      error_ = "movie " + file_ + ": ffmpeg stopped taking frames (" + std::strerror(error) + ")";
    return false;
  }
  ++frames_;
  return true;
}

bool Movie::finish() {
  if (!reaped_) reap("at the end");
  if (!error_.empty() || frames_ == 0 || temp_.empty()) return error_.empty();
  if (::rename(temp_.c_str(), place_.c_str()) != 0)
    error_ = "movie " + file_ + ": cannot put it in place: " + std::strerror(errno);
  else
    temp_.clear();
  return error_.empty();
}

void Movie::reap(const char* when) {
  reaped_ = true;
  if (pipe_ >= 0) close(pipe_), pipe_ = -1;
  if (pid_ <= 0) return;
  int status = 0;
  // WUNTRACED: an ffmpeg stopped (SIGSTOP) while it finishes the movie would never exit; one
  // that takes more than four times the stall limit to finish (a stuck network file system)
  // neither: each is ended instead.
  const int limit_ms = 4 * stall_limit_ms(rgb_.size());
  const auto start = std::chrono::steady_clock::now();
  pid_t done = 0;
  while ((done = waitpid(pid_, &status, WUNTRACED | WNOHANG)) == 0 ||
         (done < 0 && errno == EINTR)) {
    if (std::chrono::steady_clock::now() - start > std::chrono::milliseconds(limit_ms)) break;
    poll(nullptr, 0, 10);
  }
  std::string how;
  if (done == 0) {
    how = "did not finish within " + std::to_string(limit_ms / 1000) + " s and was ended by osao";
    kill(pid_, SIGKILL);
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) continue;
  } else if (WIFSTOPPED(status)) {
    how = "was stopped by signal " + std::to_string(WSTOPSIG(status)) + " and ended by osao";
    kill(pid_, SIGKILL);
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) continue;
  } else if (WIFSIGNALED(status))
    how = "was killed by signal " + std::to_string(WTERMSIG(status));
  else if (WIFEXITED(status) && WEXITSTATUS(status) != 0)
    how = "exited with status " + std::to_string(WEXITSTATUS(status));
  if (how.empty()) return;
  const std::string cause = why_it_failed(status);
  // Its messages, the last 64 KiB, from the file in memory; kept at the log's name.
  std::string said(1 << 16, '\0');
  struct stat st {};
  const off_t size = ::fstat(log_fd_, &st) == 0 ? st.st_size : 0;
  const ssize_t n =
      ::pread(log_fd_, said.data(), said.size(), std::max<off_t>(0, size - (1 << 16)));
  said.resize(n > 0 ? size_t(n) : 0);
  std::string kept;
  try {
    // Beside the movie, where it was at set-up; none when ffmpeg said nothing.
    if (!said.empty()) {
      OutputDir(std::filesystem::path(place_).parent_path(), OutputDir::existing)
          .write_atomically(std::filesystem::path(log_).filename().string(), said.data(),
                            said.size());
      kept = " (ffmpeg's messages: " + log_ + ")";
    }
  } catch (const std::exception&) {
    // the messages are in the error itself
  }
  said = tail(said);
  // ffmpeg names its output as it was given it, the descriptor of the movie's temporary.
  for (size_t at; (at = said.find("file:/proc/self/fd/3")) != std::string::npos;)
    said.replace(at, 20, file_);
  error_ = "movie " + file_ + ": ffmpeg " + how + " " + when + cause +
           (said.empty() ? "" : ": " + said) + kept;
}

// What ended ffmpeg, where the system can tell: the file-size limit (SIGXFSZ, RLIMIT_FSIZE) or
// a full disk under the movie; "" otherwise. With what to do.
std::string Movie::why_it_failed(int status) const {
  const std::string dir = std::filesystem::path(place_).parent_path().string();
  if (WIFSIGNALED(status) && WTERMSIG(status) == SIGXFSZ) {
    rlimit r{};
    getrlimit(RLIMIT_FSIZE, &r);
    const std::string limit = r.rlim_cur == RLIM_INFINITY
                                  ? std::string("")
                                  : " of " + std::to_string(r.rlim_cur / 1024) + " KiB";
    return " (SIGXFSZ: the movie reached the file size limit" + limit +
           ", ulimit -f; raise it or write a shorter movie)";
  }
  struct statvfs v {};
  if (::statvfs(dir.c_str(), &v) != 0) return "";
  const unsigned long long free = (unsigned long long)v.f_bavail * v.f_frsize;
  // Less than a frame's pixels left: that is why its writes failed.
  if (free >= std::max<unsigned long long>(rgb_.size(), 1 << 16)) return "";
  return " (No space left on device: " + std::to_string(free / 1024) + " KiB free in " + dir +
         "; make room there or put the movie on another disk)";
}

}  // namespace osao
