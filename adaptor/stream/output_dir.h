// An output directory as osao writes into it: opened once, and every file in it created
// relative to that descriptor, never through a symbolic link planted in it (O_NOFOLLOW), with
// temporaries that are always new files (O_EXCL). The one atomic writer of the library.
#pragma once

#include <signal.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

namespace osao {

// Signals that osao's own writes (frames, manifest, log) may raise in the writing thread, whose
// default ends the process, the simulation with it: past the file-size limit (RLIMIT_FSIZE,
// which batch systems set) the kernel sends SIGXFSZ; a progress line to a pipe whose reader has
// gone (`./md | head`) raises SIGPIPE. Held blocked around those writes, write() fails with
// EFBIG or EPIPE instead (the frame is skipped as on a full disk, the log stopped), and the
// signals those writes raised are taken back before the mask is restored (a SIGPIPE already
// pending before is the host's and is left to it).
class WriteSignalsHeld {
 public:
  WriteSignalsHeld() {
    sigemptyset(&held_);
    sigaddset(&held_, SIGXFSZ);
    sigaddset(&held_, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &held_, &old_);
    sigset_t pending;
    sigpending(&pending);
    sigemptyset(&ours_);
    sigaddset(&ours_, SIGXFSZ);
    if (!sigismember(&pending, SIGPIPE)) sigaddset(&ours_, SIGPIPE);
  }
  ~WriteSignalsHeld() {
    const timespec now{0, 0};
    while (sigtimedwait(&ours_, nullptr, &now) > 0) {
    }
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  WriteSignalsHeld(const WriteSignalsHeld&) = delete;
  WriteSignalsHeld& operator=(const WriteSignalsHeld&) = delete;

 private:
  sigset_t held_, ours_, old_;
};

// FNV-1a, 64 bits: a name's bytes to one word (temporary names, the manifest's listed frames).
inline uint64_t fnv1a(std::string_view bytes, uint64_t h = 1469598103934665603ULL) {
  for (const char c : bytes) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
  return h;
}

// The system's text for `error`, and for a process out of descriptors (EMFILE) its limit and
// what to do: the run cannot go on, and no other output would help.
std::string error_text(int error);

// The name of one file to be written holds a directory: that file cannot be written, but the
// output directory takes others (no full disk: no reason to block the output or to count it as
// a failed rendering; directories planted at frame names once switched rendering off).
struct NameTaken : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class OutputDir {
 public:
  // Creates `dir` (and its parents), opens it and checks that it takes a file; removes the
  // temporaries that a killed osao process left there. std::runtime_error says why not.
  // `existing`: only opens a directory that is there (the message is the OS error alone).
  // `movie`: the file name of a movie this run writes here, where a dead run's movie of that
  // name is not put (this run's would replace it: the whole movie of a killed run was lost).
  enum Mode { prepare, existing };
  explicit OutputDir(const std::filesystem::path& dir, Mode mode = prepare,
                     const std::string& movie = "");
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  // Writes `size` bytes as the file `name` (no '/'): under a temporary name, every write
  // checked, then renamed into place, so a reader never sees half a file. On failure nothing
  // is left and std::runtime_error names the file and the OS error. `before_rename`, if given,
  // runs once the bytes are written whole, before they replace `name`: if it throws, `name`
  // stays as it was and the exception goes on.
  void write_atomically(const std::string& name, const void* bytes, size_t size,
                        const std::function<void()>& before_rename = {}) const;
  // Appends `line` to `name` (created if missing) with one write; a short write is cut back, so
  // no half line stays. Refuses a symbolic link. std::runtime_error names the file.
  void append_line(const std::string& name, const std::string& line) const;
  // Whether the directory takes a file of `bytes` bytes now: opens it again by its path (it may
  // have vanished and come back), writes a probe file and removes it. "" if it does, else why.
  std::string refuses(size_t bytes);
  bool has(const std::string& name) const;
  // The size of the file `name` (not followed if a link), -1 if there is none.
  long long size_of(const std::string& name) const;
  // "" if `name` is a regular file or missing, else what it is ("a directory", ...).
  std::string not_a_file(const std::string& name) const;
  // Why the file `name` cannot be opened for appending (permissions, a read-only mount) or is at
  // the file-size limit, or "" (also when it is not there: it is then made).
  std::string unwritable(const std::string& name) const;
  // The contents of the regular file `name` ("" if missing); never through a symbolic link.
  // std::runtime_error names the file and the OS error.
  std::string read(const std::string& name) const;
  // The same, line by line, in chunks (a file of any size in a chunk and one line's memory):
  // `each(line, complete)` gets every line with its '\n'; `complete` is false for a last line
  // the file ends inside.
  void read_lines(const std::string& name,
                  const std::function<void(std::string_view line, bool complete)>& each) const;
  // Writes `name` again as write_atomically does, streamed: `edit(line, complete, out)` appends
  // to `out` what each of its lines becomes (itself, another line, nothing).
  void rewrite_lines(const std::string& name,
                     const std::function<void(std::string_view line, bool complete,
                                              std::string& out)>& edit) const;
  void remove(const std::string& name) const;
  // Holds `name` (a lock file, created if missing) for as long as the returned claim lives,
  // writing `owner` into it; any other claim of it, in this process or another, is refused:
  // Claimed with the holder's `owner` text (std::runtime_error if the file cannot be made). A
  // claim whose holder died is taken over.
  class Claim;
  struct Claimed : std::runtime_error {
    using std::runtime_error::runtime_error;
  };
  std::unique_ptr<Claim> claim(const std::string& name, const std::string& owner) const;
  // The temporary name of `name` for this thread: ".melt.0.osao-tmp.SPACE.PID.TID.png", with
  // a mark no user's file has (osao-tmp; SPACE: this host, boot and PID namespace), so that the
  // sweep of a later run removes only osao's own, of processes it can tell are gone; per thread, so
  // that contexts in several threads never share one.
  static std::string temporary_name(const std::string& name);
  static std::string temporary_name(const std::string& name, long pid, long tid,
                                    const char* tag = "");
  // A movie's temporary, tagged after the thread id (".run.osao-tmp.SPACE.PID.TID-movie.mp4"):
  // the one temporary the sweep keeps, since ffmpeg finishes a movie when the process feeding
  // it dies. An extension cannot say it (`f.*.gif` frames, `movie run.gif`).
  static std::string movie_temporary_name(const std::string& name);
  static std::string movie_temporary_name(const std::string& name, long pid, long tid);

  // `name` in this directory, for messages ("frames/melt.000000100.png").
  std::string path_of(const std::string& name) const;
  const std::filesystem::path& path() const { return path_; }
  // The directory removed if this run created it and it is empty (a stream taken back).
  void remove_if_made_and_empty() const;

 private:
  void remove_stale_temporaries(const std::string& movie) const;
  int probe_error(size_t bytes);  // refuses() as an errno
  std::unique_ptr<Claim> claim_with(int dir, const std::string& name,
                                    const std::string& owner) const;
  int reopen() const;
  // Why `name` could not be opened or used as a regular file (`error`: the open's errno, 0 when
  // what was opened is none): a link, or what it is (a socket's open fails with ENXIO as a
  // FIFO's without a reader does: said as the socket it is), else the system's reason.
  std::string why_not(const std::string& name, int error) const;
  std::filesystem::path path_;  // as given; "." for the current directory
  // path_ from the root, as the working directory was when it was opened: reopened from there
  // after the host may have changed it (LAMMPS `shell cd`, Python os.chdir).
  std::filesystem::path place_;
  bool made_ = false;  // created by this run (its last component)
  int fd_ = -1;
  // The directory was a symbolic link when it was opened (the user's: `output scratch/*.png`
  // with scratch a link), so reopening it follows it; else a link put there later is refused.
  bool linked_ = false;
};

class OutputDir::Claim {
 public:
  Claim(int dir, std::string name, int fd) : dir_(dir), name_(std::move(name)), fd_(fd) {}
  ~Claim();  // removes the lock file, then lets go of it
  Claim(const Claim&) = delete;
  Claim& operator=(const Claim&) = delete;

 private:
  int dir_;  // a descriptor of its own for the directory
  std::string name_;
  int fd_;
};

}  // namespace osao
