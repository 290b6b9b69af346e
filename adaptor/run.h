// One run of the C API: the deck read on rank 0 and agreed by every rank, the frame pipeline,
// the image stream (rank 0), the error policy and the counters. Drives each frame: agree on
// the arguments, prepare, draw each view, composite, hand the picture to the stream. The C
// functions of api.cpp are its only callers.
#pragma once

#include <mpi.h>

#include <cstdio>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "clock.h"
#include "config/settings.h"
#include "frame/annotations.h"
#include "frame/parallel.h"
#include "frame/pipeline.h"
#include "frame/ranks.h"
#include "osao/osao.h"
#include "stream/frame_writer.h"
#include "stream/image_stream.h"

namespace osao {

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
  // movie failed. Once: a run that ended already returns its status again.
  osao_status finish();
  // MPI_Finalize has begun (api.cpp) while the run is open: it finishes now, collectively, while
  // MPI still works, where `gl_thread` (its GL context is current here) and it is not inside one
  // of its own calls; else the frame left on the GPU is dropped and the rest waits for finish().
  // Either way its MPI objects are freed and no later step is rendered.
  void end_at_mpi_finalize(bool gl_thread);
  // The process exits without osao_finalize (a C host returning from main, exit()): called from
  // the thread of its GL context, outside any osao call, without MPI. Ends the run as finish()
  // and closes the stream; the host's callbacks are not called (what they use may be gone).
  void end_at_exit();
  bool on_mpi() const { return ranks_->on_mpi(); }

  void on_error(ErrorSink sink, void* user) { error_sink_ = sink, error_user_ = user; }
  void on_line(LineSink sink, void* user) { line_sink_ = sink, line_user_ = user; }
  // An error of a call the C API refuses before it reaches the run: the last error, the
  // callback and the log, as the run's own.
  void report_now(osao_status status, const std::string& message) { report(status, message); }
  // The same for a call refused while another is in progress (from a callback): the last error
  // alone, not the callback again, which could call back in without end.
  void refuse_quietly(const std::string& message) { last_error_ = message; }
  const std::string& last_error() const { return last_error_; }
  const FrameReport& report() const { return report_; }
  const std::string& last_frame() const { return last_frame_; }  // rank 0
  long long frames() const { return frames_; }
  long long failures() const { return failures_; }
  double seconds_inside() const { return seconds_inside_; }
  // The settings as the whole deck left them (osao_query.h); `output`: the pattern with `format`
  // applied, or "none"; `notes`: how `dump image` keywords were read, a line each.
  const Settings& settings() const { return settings_; }
  const std::string& output() const { return output_; }
  const std::string& notes() const { return notes_; }
  // The labels' {v_NAME} names, space-separated, and their values for the next frames.
  const std::string& label_values() const { return label_values_; }
  // Whether a label says {v_NAME}.
  bool uses_value(const std::string& name) const { return label_names_.count(name) > 0; }
  void set_value(const std::string& name, double value) {
    if (annotations_) annotations_->set_value(name, value);
  }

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
  void hand_over(size_t k, FrameImage* image, FrameFacts& facts, const std::string& at);
  bool add_transparent(size_t k, FrameImage& image, FrameFacts& facts);
  void settle_transparency(const std::string& at);
  osao_status finish_drawn();
  void drop_drawn();
  osao_status take_written(int in_flight);
  void progress(const FrameFacts& facts, const Written& written, const std::string& at);
  void report(osao_status status, const std::string& message);
  void say(osao_status status, const std::string& message);
  void log_line(const std::string& line);
  void log_write_failed(int error);
  void to_error_sink(osao_status status, const char* message);
  void to_line_sink(const char* line);

  std::unique_ptr<Ranks> ranks_;
  Settings settings_;
  std::string pattern_, output_;       // the pattern with `format`; output_: "none" without one
  std::string notes_;                  // Settings::notes, a line each
  std::set<std::string> label_names_;  // the labels' {v_NAME} names
  std::string label_values_;           // the same, space-separated (osao_setting_label_values)
  std::vector<NamedView> views_;       // the cameras of each frame
  size_t movie_view_ = 0;              // which of views_ the movie shows
  std::unique_ptr<FramePipeline> pipeline_;
  std::unique_ptr<Annotations> annotations_;  // labels, legend, scale bar
  TransparentDepths transparent_depths_;      // a view's, reused
  TransparentSums transparent_sums_;          // a view's, reused
  Failure transparent_failure_{OSAO_OK, ""};  // add_transparent's, until settle_transparency
  std::unique_ptr<ImageStream> stream_;       // rank 0
  // Every rank: the step left on the GPU (`queue` > 0), and on rank 0 the frames on their way to
  // the stream. After stream_, so that it goes first.
  std::unique_ptr<FrameWriter> writer_;
  FILE* log_ = nullptr;  // progress lines; null for `log none`
  bool own_log_ = false;
  bool log_failed_ = false;  // said once
  std::string movie_lost_;   // how the movie stopped, for the summary; "" while it goes on

  bool enabled_ = true;  // false once rendering has switched itself off
  bool busy_ = false;    // inside execute or flush
  bool ended_ = false;   // finish() has run
  osao_status ended_status_ = OSAO_OK;
  bool output_blocked_ = false;  // every rank: frames skipped unrendered until the probe passes
  osao::LeftOut left_out_;       // each frame's left-out particles, some said once
  int consecutive_failures_ = 0;
  long long frames_ = 0, failures_ = 0;
  double seconds_inside_ = 0;
  Clock::time_point started_ = Clock::now();
  Clock::time_point line_started_;  // this frame's, or since its previous view's line
  FrameReport report_;
  std::string last_frame_;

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
