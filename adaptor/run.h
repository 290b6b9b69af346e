// One run of the C API: the deck read on rank 0 and agreed by every rank, the frame pipeline,
// the image stream (rank 0), the error policy and the counters. Drives each frame: agree on
// the arguments, prepare, draw each view, composite, hand the picture to the stream. The C
// functions of api.cpp are its only callers.
#pragma once

#include <mpi.h>

#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "clock.h"
#include "image_stream.h"
#include "osao/osao.h"
#include "parallel.h"
#include "pipeline.h"
#include "settings.h"

namespace osao {

// An error with the status it maps to at the C boundary.
struct Failure {
  osao_status status;
  std::string message;
  bool rendered = true;  // false: skipped before rendering (counts not toward max_failures)
};

// "Did every rank succeed": each stage ends in one settle() on every rank, so a rank that fails
// never leaves the others waiting in a collective. Without MPI (or on one rank) no MPI call is
// made. Tests derive from it to make one rank fail at one stage.
class Ranks {
 public:
  // `comm`: MPI_COMM_NULL without MPI. Throws Failure for a communicator that is not valid.
  explicit Ranks(MPI_Comm comm = MPI_COMM_NULL);
  virtual ~Ranks() = default;

  // Returns if every rank's `status` for `stage` is OSAO_OK; else throws, on every rank, the
  // Failure of the lowest failing rank (its status, and `at` before its message).
  void settle(const char* stage, osao_status status, std::string why, const std::string& at = "",
              bool rendered = true);
  // settle's agreement: false, with the lowest failing rank's status and message, if one failed.
  virtual bool agree(const char* stage, bool ok, osao_status& status, std::string& why);
  // What the frame pipeline reduces through; null for one rank.
  virtual Collectives* collectives() { return mpi_.get(); }

  int rank() const { return rank_; }
  MpiCollectives* mpi() { return mpi_.get(); }
  bool broadcast(bool flag);                 // rank 0's flag, on every rank
  std::string broadcast(std::string bytes);  // rank 0's bytes, on every rank
  std::pair<int, int> node_rank_and_size();  // this rank among the ranks of its node
  // Milliseconds spent in settle (waiting for the slowest rank) since the last
  // call.
  double take_waited_ms() { return std::exchange(waited_ms_, 0.0); }

 private:
  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0;
  std::unique_ptr<MpiCollectives> mpi_;  // more than one rank
  double waited_ms_ = 0;
};

// What the last rendered step did (osao_last_report).
struct FrameReport {
  long long step = 0;
  osao_status status = OSAO_OK;
  bool dropped = false;
  size_t particles = 0;  // drawn, over all ranks
  std::string file;      // rank 0: where the frame goes (with a queue it may still be on its way)
};

using ErrorSink = void (*)(osao_status, const char*, void*);
using LineSink = void (*)(const char*, void*);

class Run {
 public:
  explicit Run(std::unique_ptr<Ranks> ranks);
  ~Run();

  // Reads the deck (a file, or else text: exactly one; `have_place`: the caller gave a place
  // for the context), checks every setting, makes the output
  // directory, the movie and the GL context; collective. Returns the status osao_initialize
  // returns: without a GL context under `on_error warn`, OSAO_OK with rendering off.
  osao_status initialize(const char* deck_file, const char* deck_text, bool have_place);
  // Whether `step` is rendered: the schedule and rendering being on.
  bool due(long long step) const {
    return enabled_ && (settings_.caller_schedule || step % settings_.every == 0);
  }
  // One step: OSAO_SKIPPED if not rendered, else the frame under the error policy. `argument`
  // is this rank's verdict on the caller's arrays (every rank agrees on it first).
  osao_status execute(long long step, double time, const ParticleView& particles, const Box* box,
                      const Failure& argument);
  // Waits until the frames in flight (the one left on the GPU first) are written; their errors
  // under the policy. Collective.
  osao_status flush();
  // Writes the frames in flight, ends the movie and writes the summary; OSAO_ERROR_IO if the
  // movie failed.
  osao_status finish();

  void on_error(ErrorSink sink, void* user) { error_sink_ = sink, error_user_ = user; }
  void on_line(LineSink sink, void* user) { line_sink_ = sink, line_user_ = user; }
  // An error of a call the C API refuses before it reaches the run: the last error, the
  // callback and the log, as the run's own.
  void report_now(osao_status status, const std::string& message) { report(status, message); }
  const std::string& last_error() const { return last_error_; }
  const FrameReport& report() const { return report_; }
  const std::string& last_frame() const { return last_frame_; }  // rank 0
  long long frames() const { return frames_; }
  long long failures() const { return failures_; }
  double seconds_inside() const { return seconds_inside_; }
  // The settings osao_setting tells: output, log, color_by, ao_periodic; null for others.
  const std::string* setting(const std::string& keyword) const;

 private:
  void start(const char* deck_file, const char* deck_text, bool have_place);
  void open_log();
  void open_outputs();
  void make_pipeline();
  osao_status render(long long step, double time, const ParticleView& particles, const Box* box,
                     const Failure& argument);
  osao_status failed(const Failure& f);
  bool render_frame(long long step, double time, const ParticleView& particles, const Box* box);
  void resume_output(const std::string& at);
  void draw_view(size_t k, const FrameFacts& base, const std::string& at);
  void hand_over(size_t k, FrameImage& image, FrameFacts& facts);
  osao_status finish_drawn();
  void drop_drawn();
  osao_status take_written(int in_flight);
  void progress(const FrameFacts& facts, const Written& written, const std::string& at);
  void report(osao_status status, const std::string& message);
  void say(osao_status status, const std::string& message);
  void log_line(const std::string& line);

  std::unique_ptr<Ranks> ranks_;
  Settings settings_;
  std::string pattern_, output_;  // the pattern with `format`; output_: "none" without one
  std::vector<NamedView> views_;  // the cameras of each frame
  size_t movie_view_ = 0;         // which of views_ the movie shows
  std::unique_ptr<FramePipeline> pipeline_;
  std::unique_ptr<ImageStream> stream_;  // rank 0
  std::unique_ptr<FrameWriter> writer_;  // rank 0; after stream_, so that it goes first
  FILE* log_ = nullptr;                  // progress lines; null for `log none`
  bool own_log_ = false;
  bool log_failed_ = false;  // said once

  bool enabled_ = true;          // false once rendering has switched itself off
  bool output_blocked_ = false;  // every rank: frames skipped unrendered until the probe passes
  bool unknown_types_said_ = false;
  int consecutive_failures_ = 0;
  long long frames_ = 0, failures_ = 0;
  double seconds_inside_ = 0;
  Clock::time_point started_ = Clock::now();
  Clock::time_point line_started_;  // this frame's, or since its previous view's line
  FrameReport report_;
  std::string last_frame_;
  // The frame whose pictures the last rendered step left on the GPU (`queue` > 0, every rank):
  // its step and each drawn view's facts so far; none while `views` is empty.
  struct Drawn {
    long long step = 0;
    std::vector<FrameFacts> views;
    bool on_cpu = true;  // every view of it shaded by the CPU on this rank: nothing on a GPU
  };
  Drawn drawn_;

  std::string last_error_;
  ErrorSink error_sink_ = nullptr;
  void* error_user_ = nullptr;
  LineSink line_sink_ = nullptr;
  void* line_user_ = nullptr;
};

// The tokens of a deck on every rank: rank 0 reads it (a file, or text named `deck text`) and
// reads the files its `deck FILE` lines name in their place, expanding ${NAME} from its own
// environment, which other nodes may not share; every rank then parses the very same words.
std::vector<Token> deck_tokens_for_all(Ranks& ranks, const char* deck_file, const char* deck_text);

// osao_initialize with the given ranks: where tests put a double that fails (api.cpp).
osao_status initialize_with(std::unique_ptr<Ranks> ranks, const char* deck_file,
                            const char* deck_text, osao_context** context);

}  // namespace osao
