// A movie made as the run goes: frames piped as raw RGB to Debian's ffmpeg, which encodes them.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

#include "frame.h"

namespace osao {

class Movie {
 public:
  // Starts ffmpeg writing `file` at `fps` from width x height frames. Throws std::runtime_error
  // when ffmpeg is not on PATH (naming the Debian package) or cannot be started.
  Movie(const std::string& file, int fps, int width, int height);
  ~Movie();
  Movie(const Movie&) = delete;
  Movie& operator=(const Movie&) = delete;

  // Sends one frame. False once ffmpeg has gone: error() then says how it ended, with the end
  // of what it wrote to stderr. Never raises SIGPIPE.
  bool add(const FrameImage& image);
  // Ends the stream and waits for ffmpeg; false (and error()) if it failed.
  bool finish();

  bool alive() const { return pid_ > 0 && !reaped_ && error_.empty(); }
  // True if `file` held a movie (or anything) before, which this one replaces: said once, as
  // dump movie does not say it.
  bool replaced() const { return replaced_; }
  const std::string& error() const { return error_; }
  pid_t pid() const { return pid_; }
  // The frames the movie holds once finish() has put it in place; 0 until then.
  long long frames_in_place() const { return temp_.empty() ? frames_ : 0; }

 private:
  // Closes the pipe, waits for ffmpeg and records in error_ how it failed, if it did.
  void reap(const char* when);
  // Why ffmpeg ended so, where the system tells (a file-size limit, a full disk), or "".
  std::string why_it_failed(int status) const;

  std::string file_, log_;  // log_: ffmpeg's stderr, kept next to the movie when it fails
  // file_ from the root, as the working directory was at set-up: the movie is put in place at
  // the end, after the host may have changed it (LAMMPS `shell cd`, Python os.chdir).
  std::string place_;
  int log_fd_ = -1;  // ffmpeg's stderr, a file in memory until then
  int width_, height_;
  int pipe_ = -1;
  pid_t pid_ = -1;
  bool reaped_ = false;
  std::string error_;
  std::vector<uint8_t> rgb_;
  bool replaced_ = false;
  std::string temp_;      // what ffmpeg writes, renamed onto place_ by finish; "" once in place
  long long frames_ = 0;  // frames handed to ffmpeg
};

}  // namespace osao
