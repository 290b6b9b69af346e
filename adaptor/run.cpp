// The run's frames (Run::execute, flush, finish) and its messages. The set-up is in
// run_setup.cpp.
#include "run.h"

#include <stdio_ext.h>

#include "supersample.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <utility>
#include <vector>

namespace osao {

namespace {
// Marks a run busy while one of its calls is on the stack (end_at_mpi_finalize's re-entry).
struct Busy {
  explicit Busy(bool& flag) : flag_(flag), was_(std::exchange(flag, true)) {}
  ~Busy() { flag_ = was_; }
  bool& flag_;
  const bool was_;
};
}  // namespace

// ---- frames -------------------------------------------------------------------------------

osao_status Run::execute(long long step, double time, const ParticleView& particles, const Box* box,
                         const Failure& argument) {
  // A negative step is refused (render's argument check) whatever `every` says.
  if (!due(step) && !(step < 0 && enabled_)) return OSAO_SKIPPED;
  const Busy busy(busy_);
  const auto t0 = Clock::now();
  line_started_ = t0;
  ranks_->take_waited_ms();
  // The last rendered frame, left on the GPU, goes to the writer now. Frames written behind the
  // simulation since the last rendered step: their errors come now. With `queue` frames in
  // flight (the one on the GPU among them) the step waits for the oldest, so that this one has
  // room.
  osao_status status = finish_drawn();
  if (settings_.queue > 0) {
    const osao_status written = take_written(settings_.queue - 1);
    if (status == OSAO_OK) status = written;
  }
  if (status == OSAO_OK && enabled_) status = render(step, time, particles, box, argument);
  seconds_inside_ += seconds_since(t0);
  return status;
}

osao_status Run::render(long long step, double time, const ParticleView& particles, const Box* box,
                        const Failure& argument) {
  report_ = FrameReport();
  report_.step = step;
  Failure failure{OSAO_OK, ""};
  bool finished = false;  // handed to the writer within this step
  try {
    const std::string at = "step " + std::to_string(step) + ": ";
    Failure given = argument;
    if (given.status == OSAO_OK && settings_.appearance.color_by_scalar && !particles.scalar &&
        particles.count > 0)
      given = {OSAO_ERROR_ARGUMENT, "the deck says `color_by " + settings_.color_by +
                                        "` but osao_particles.scalar is NULL"};
    ranks_->settle("arguments", given.status, given.message, at);
    finished = render_frame(step, time, particles, box);
  } catch (const Failure& f) {
    failure = f;
  } catch (const std::exception& e) {
    failure = {OSAO_ERROR_INTERNAL, std::string("internal error: ") + e.what()};
  }
  report_.status = failure.status;
  report_.dropped = failure.status != OSAO_OK;
  if (failure.status != OSAO_OK) {
    drop_drawn();  // the views of this frame already drawn
    return failed(failure);
  }
  // Without a queue the frame is written by now: its outcome belongs to this step.
  if (settings_.queue == 0) return take_written(0);
  return finished ? finish_drawn() : OSAO_OK;
}

// The error policy for a frame that failed: reported and counted; under `abort` its status
// goes back, under `warn` the simulation goes on and a run of failures switches rendering off.
// Frames skipped unrendered while the output is blocked cost nothing and do not count.
osao_status Run::failed(const Failure& f) {
  report(f.status, f.message);
  ++failures_;
  if (settings_.on_error == ErrorPolicy::abort) return f.status;
  if (f.rendered && ++consecutive_failures_ >= settings_.max_failures) {
    enabled_ = false;
    report(f.status, "rendering switched off after " + std::to_string(consecutive_failures_) +
                         " failed frames in a row (max_failures); the simulation goes on");
  }
  return OSAO_OK;
}

// One rendered frame: for each view a picture, handed to the writer (its file, manifest line and
// progress line follow when it is written). Under MPI every stage ends in an agreement; all
// ranks throw the failing rank's Failure. Returns whether the frame is to be finished within this
// step (below).
bool Run::render_frame(long long step, double time, const ParticleView& particles, const Box* box) {
  const std::string at = "step " + std::to_string(step) + ": ";
  if (output_blocked_) resume_output(at);
  if (annotations_) annotations_->hold_values(step);
  FrameFacts facts;
  facts.step = step, facts.time = time;
  const Attempt prepared = attempt(Blame::particles, particles.count, [&] {
    pipeline_->prepare(particles, box, ranks_->collectives());
  });
  if (prepared.other_rank) {
    // Another rank failed inside the pipeline: agree on its message.
    ranks_->settle("prepare", OSAO_OK, "", at);
    throw Failure{OSAO_ERROR_MPI, at};
  }
  ranks_->settle("prepare", prepared.status, prepared.why, at);
  // Every rank holds the global counts: each calls its callback, rank 0 writes the line.
  facts.counts = pipeline_->counts();
  if (!pipeline_->scalar_range_found().empty() && ranks_->rank() == 0)
    log_line(at + pipeline_->scalar_range_found());
  facts.particles = facts.counts.drawn;
  report_.particles = facts.particles;
  const std::string left_out = left_out_.message(facts.counts, settings_.appearance.colormap, box);
  if (!left_out.empty()) say(OSAO_OK, at + left_out);
  // The volume does not depend on the camera: it is paid once, in the first view's line.
  facts.volume_ms = pipeline_->times().volume();
  writer_->hold(step);
  for (size_t k = 0; k < views_.size(); ++k, facts.volume_ms = 0) draw_view(k, facts, at);
  // With a queue the pictures are left on the GPU: handed over at the next rendered step, flush
  // or finalize (finish_drawn), so that the GPU draws while the simulation goes on. Pictures the
  // CPU shaded (a software rasterizer's) are finished already: handed over within this step
  // (render), so that the writer encodes them beside the simulation's steps, not beside the
  // next frame's passes, whose threads wait for each other (bench/RESULTS.md), and each reaches
  // the disk a frame sooner. Rank 0 decides: the hand-over is collective.
  const bool finish_now = settings_.queue > 0 && ranks_->broadcast(pipeline_->pending_ready());
  if (settings_.queue == 0) writer_->end_step(step);
  if (stream_ && settings_.write_images && settings_.queue > 0)
    report_.file = output_name(pattern_, step, views_.back().name, settings_.pad);
  return finish_now;
}

// While the output directory cannot take a frame, a cheap probe stands in for the costly
// rendering; frames resume as soon as it succeeds (space freed, directory back or writable).
void Run::resume_output(const std::string& at) {
  // The stream is the writer's while frames are in flight (their failures are counted there).
  if (settings_.queue > 0) take_written(0);
  std::string why = ranks_->rank() == 0 ? stream_->probe() : "";
  ranks_->settle("probe", why.empty() ? OSAO_OK : OSAO_ERROR_IO, why, at, /*rendered=*/false);
  output_blocked_ = false;
  if (ranks_->rank() == 0)
    log_line(at + "the output directory takes frames again; rendering resumes");
}

// One view: drawn, then (`queue 0`) composited and handed to the writer at once, or (`queue` K)
// left on the GPU, its facts held by the writer for finish_drawn.
void Run::draw_view(size_t k, const FrameFacts& base, const std::string& at) {
  const NamedView& camera = views_[k];
  const bool later = settings_.queue > 0;
  FrameImage* image = nullptr;
  const Attempt drawn = attempt(Blame::driver, 0, [&] {
    if (!pipeline_->renders()) return;  // its rendering rank draws its particles
    // The pipeline's image is reused view to view; compositing overwrites it on rank 0.
    if (later)
      pipeline_->draw_later(camera.view);
    else
      image = const_cast<FrameImage*>(&pipeline_->draw(camera.view));
  });
  ranks_->settle("draw", drawn.status, drawn.why, at);
  const FrameTimes& times = pipeline_->times();
  const StageTimes& t = times.gpu;
  FrameFacts facts = base;
  facts.view = camera.name;
  facts.draw_ms = t.total();
  facts.parts = times.parts(base.volume_ms > 0);
  facts.pixel_size = pipeline_->pixel_size();
  if (!later) {
    hand_over(k, image, facts, at);
    return;
  }
  // What the simulation paid for the view so far; the fetch adds to it.
  facts.wait_ms = ranks_->take_waited_ms();
  facts.frame_ms = ms_since(line_started_);
  line_started_ = Clock::now();
  writer_->hold_view(std::move(facts));
}

// A view's picture to rank 0's writer: composited under MPI (collective), with what the
// simulation paid for it up to here. The next view's line starts here. On every rank: `image`
// null where another rank draws. What fails after the compositing fails on rank 0 alone (its
// copy of the picture, its labels): settled, so that every rank drops the frame and counts it.
void Run::hand_over(size_t k, FrameImage* image, FrameFacts& facts, const std::string& at) {
  const Attempt handed = attempt(Blame::driver, 0, [&] {
    if (!image) return;
    if (MpiCollectives* mpi = ranks_->compositor()) {
      mpi->composite(*image, settings_.ambient_channel);
      facts.composite_ms = mpi->composite_ms;
    }
    // A failed transparent pass: the view is not written; every rank hears of it next
    // (settle_transparency), the ranks that draw none too.
    if (pipeline_->transparent() && !add_transparent(k, *image, facts)) return;
    resolve_samples(*image, sample_factor(settings_));  // after compositing: alike on any ranks
    annotations_->draw(*image, facts.step, facts.time, pipeline_->appearance(), facts.pixel_size);
    for (const std::string& n : annotations_->take_notes()) say(OSAO_OK, at + n);
    facts.wait_ms += ranks_->take_waited_ms();
    // With a queue the write follows behind the simulation.
    facts.frame_ms = std::max(0.0, facts.frame_ms) + ms_since(line_started_);
    line_started_ = Clock::now();
    writer_->add(*image, facts, k == movie_view_);  // written on rank 0
  });
  ranks_->settle("hand over", handed.status, handed.why, at);
  settle_transparency(at);
}

// The transparent spheres of view k over its opaque picture (composited under MPI: every rank
// tests its spheres against rank 0's depth, their span and layers are combined on every rank,
// and their sums meet on rank 0), before the samples are resolved (collective over the compositing
// ranks). False, the failure kept for settle_transparency, when a rank's pass failed.
bool Run::add_transparent(size_t k, FrameImage& image, FrameFacts& facts) {
  MpiCollectives* mpi = ranks_->compositor();  // the ranks that composite
  if (mpi) mpi->broadcast_depth(image.depth);
  // Each pass agreed among the compositing ranks (as the compositing itself) before the
  // collective that follows it.
  const auto pass = [&](const auto& work) {
    const Attempt done = attempt(Blame::driver, 0, work);
    osao_status status = done.status;
    std::string why = done.why;
    if (mpi ? !mpi->agree(status == OSAO_OK, status, why) : status != OSAO_OK) {
      transparent_failure_ = {status == OSAO_OK ? OSAO_ERROR_MPI : status, why};
      return false;
    }
    return true;
  };
  const ViewSettings& view = views_[k].view;
  // Every fragment is weighed by its pixel's depths over all ranks: the same weights on any.
  for (const DepthsPass depths : {DepthsPass::span, DepthsPass::layers}) {
    if (!pass(
            [&] { pipeline_->transparent_depths(depths, view, image.depth, transparent_depths_); }))
      return false;
    if (mpi) mpi->combine_depths(depths, transparent_depths_.planes);
  }
  if (!pass([&] {
        pipeline_->transparent_sums(view, image.depth, transparent_depths_, transparent_sums_);
      }))
    return false;
  if (mpi) mpi->sum_onto_root(transparent_sums_.planes);
  if (!mpi || mpi->rank == 0) blend_transparent(transparent_sums_, image);
  facts.draw_ms += pipeline_->transparent_ms();
  facts.parts.push_back({"transparent", pipeline_->transparent_ms()});
  return true;
}

// After each view's hand-over, on every rank (those that draw nothing too, under `renderers
// per_node`): whether the transparent pass failed on a rendering rank. Throws its Failure.
void Run::settle_transparency(const std::string& at) {
  if (!pipeline_->transparent()) return;
  const Failure f = std::exchange(transparent_failure_, Failure{OSAO_OK, ""});
  ranks_->settle("transparency", f.status, f.message, at);
}

// The frame that the last rendered step left on the GPU (`queue` K): each view fetched, waiting
// for the GPU if it is still drawing, composited under MPI and handed to the writer in view
// order, then its step. Called on every rank at the same points (the next rendered step, flush,
// finalize), so the compositing stays collective. The time spent here is the frame's: its
// read_back part and its frame time grow by it. A read-back that fails on any rank fails the
// frame with its own step, under the error policy; the views before it are written.
osao_status Run::finish_drawn() {
  if (!writer_ || !writer_->holds()) return OSAO_OK;
  FrameWriter::Held drawn = writer_->take_held();
  const std::string at = "step " + std::to_string(drawn.step) + ": ";
  line_started_ = Clock::now();
  ranks_->take_waited_ms();
  Failure failure{OSAO_OK, ""};
  size_t handed = 0;
  try {
    for (FrameFacts& facts : drawn.views) {
      FrameImage* image = nullptr;
      const Attempt fetched = attempt(Blame::driver, 0, [&] {
        if (pipeline_->renders()) image = const_cast<FrameImage*>(&pipeline_->fetch());
      });
      ranks_->settle("read back", fetched.status, fetched.why, at);
      if (image) {  // else another rank draws its particles
        const double fetch_ms = pipeline_->fetch_ms();
        facts.draw_ms += fetch_ms;
        for (auto& [name, ms] : facts.parts)
          if (std::strcmp(name, "read_back") == 0) ms += fetch_ms;
      }
      hand_over(handed++, image, facts, at);
    }
  } catch (const Failure& f) {
    failure = f;
  } catch (const std::exception& e) {
    failure = {OSAO_ERROR_INTERNAL, at + "internal error: " + e.what()};
  }
  if (failure.status != OSAO_OK) pipeline_->drop_pending();
  if (handed > 0) writer_->end_step(drawn.step);  // waits while `queue` are in flight
  if (failure.status == OSAO_OK) return OSAO_OK;
  if (report_.step == drawn.step) report_.status = failure.status, report_.dropped = true;
  return failed(failure);
}

void Run::drop_drawn() {
  if (writer_) writer_->drop_step();
  if (!writer_ || !writer_->holds()) return;
  writer_->drop_held();
  pipeline_->drop_pending();
}

osao_status Run::flush() {
  if (ended_) return OSAO_OK;  // written when the run ended
  const Busy busy(busy_);
  const osao_status drawn = finish_drawn();
  const osao_status written = take_written(0);
  return drawn != OSAO_OK ? drawn : written;
}

// What the writer finished, once at most `in_flight` frames are on their way: a progress line for
// each view written, and for each frame that could not be written a failure with its step. Every
// rank agrees on them (one agreement; on failure one broadcast), so that all count them and block
// the output alike.
osao_status Run::take_written(int in_flight) {
  std::vector<std::string> errors;
  bool blocked = false, counted = false, wrote = false;
  if (writer_) {
    for (StepWritten& done : writer_->collect(in_flight)) {
      const std::string at = "step " + std::to_string(done.step) + ": ";
      for (const auto& [facts, written] : done.views) progress(facts, written, at);
      if (done.error.empty()) {
        ++frames_;
        wrote = true;
        continue;
      }
      if (report_.step == done.step) report_.status = OSAO_ERROR_IO, report_.dropped = true;
      errors.push_back(at + done.error);
      blocked |= done.blocked;
      counted |= done.counted;
    }
  }
  // Rank 0 alone saw the frames written: every rank ends its run of failures with it, so that all
  // count the same failures in a row and switch rendering off at the same frame (max_failures).
  // The count is the same on every rank, so all ask only while a run is open.
  if (consecutive_failures_ > 0 && ranks_->broadcast(wrote)) consecutive_failures_ = 0;
  osao_status status = errors.empty() ? OSAO_OK : OSAO_ERROR_IO;
  std::string why = errors.empty() ? "" : errors.front();
  if (ranks_->agree("write", errors.empty(), status, why)) return OSAO_OK;
  // The rendered step's report too (a frame written within its step, `queue 0`, that failed).
  if (ranks_->broadcast(report_.dropped)) report_.status = OSAO_ERROR_IO, report_.dropped = true;
  std::string packed;
  for (const auto& e : errors) packed += e + '\0';
  packed = ranks_->broadcast(packed);
  if (ranks_->broadcast(blocked)) output_blocked_ = true;
  // Frames whose own names hold a directory only: said, not counted toward max_failures.
  counted = ranks_->broadcast(counted);
  osao_status first = OSAO_OK;
  for (size_t at = 0, end; (end = packed.find('\0', at)) != std::string::npos; at = end + 1) {
    std::string message = packed.substr(at, end - at);
    if (output_blocked_)
      message +=
          "; the frame is dropped, and the next ones are skipped, without rendering, until the "
          "output directory takes a frame again";
    const osao_status s = failed(Failure{status, message, counted});
    if (first == OSAO_OK) first = s;
  }
  return first;
}

// Rank 0: a view that was written, in the log (and the movie's warning, if it stopped).
void Run::progress(const FrameFacts& facts, const Written& written, const std::string& at) {
  if (!written.warning.empty()) {
    report(OSAO_ERROR_IO, at + written.warning);
    movie_lost_ = "the movie " + settings_.movie + " stopped at step " +
                  std::to_string(facts.step) + " (said there)";
  }
  if (!written.file.empty()) last_frame_ = written.file;
  if (!written.file.empty() && facts.step == report_.step) report_.file = written.file;
  if (!log_ && !line_sink_) return;
  // The stages add up to the frame ("rest": what none of them covers); the write comes on top,
  // in the step with `queue 0`, behind the simulation otherwise.
  char line[256], bonds[32] = "";
  if (facts.counts.halves)  // each bond drawn is two halves, one at each atom
    std::snprintf(bonds, sizeof bonds, "%zu bonds, ", facts.counts.halves / 2);
  std::snprintf(line, sizeof line,
                "step %lld: %zu particles, %sms volume %.1f draw %.1f composite %.1f wait %.1f "
                "rest %.1f frame %.1f write %.1f -> ",
                facts.step, facts.particles, bonds, facts.volume_ms, facts.draw_ms,
                facts.composite_ms, facts.wait_ms, facts.rest_ms(), facts.frame_ms,
                written.write_ms);
  log_line(line + (settings_.write_images ? written.file : settings_.movie));
}

osao_status Run::finish() {
  if (ended_) return ended_status_;
  // Every frame in flight is written before the summary counts them.
  osao_status status = flush();
  ended_ = true;
  writer_.reset();
  const std::string movie = stream_ ? stream_->finish() : "";
  if (!movie.empty()) {
    status = OSAO_ERROR_IO;
    report(status, movie);
    movie_lost_ = "the movie " + settings_.movie + " failed at the end (said above)";
  }
  if (ranks_->rank() == 0) {
    const double wall = seconds_since(started_);
    char line[200];
    std::snprintf(line, sizeof line,
                  "%lld frames written, %lld failed; %.2f s in osao, %.1f %% of %.1f s since "
                  "osao_initialize",
                  frames_, failures_, seconds_inside_,
                  wall > 0 ? 100 * seconds_inside_ / wall : 0.0, wall);
    log_line(line + (movie_lost_.empty() ? "" : "; " + movie_lost_));
  }
  return ended_status_ = status;
}

void Run::end_at_mpi_finalize(bool gl_thread) {
  if (ended_) return;
  // The caller may be taking itself down (LAMMPS's error->all has closed the log file its
  // callbacks write to): from here the messages go to stderr, the progress lines to stdout.
  error_sink_ = nullptr;
  if (line_sink_ && !log_) log_ = stdout;
  line_sink_ = nullptr;
  const bool now = gl_thread && !busy_;
  if (now) {
    try {
      finish();
      // The stream too: its lock, and its files if it holds no frame (a LAMMPS deck that ends
      // in `quit`, or an ERROR, exits without osao_finalize).
      stream_.reset();
    } catch (...) {  // MPI_Finalize's callback must return; the summary said what it could
      ended_ = true, ended_status_ = OSAO_ERROR_INTERNAL;
    }
  } else if (writer_ && writer_->holds()) {
    // Its pictures need the GL context and the other ranks' (compositing): neither is at hand.
    const long long step = writer_->take_held().step;
    report(OSAO_ERROR_MPI, "step " + std::to_string(step) +
                               ": MPI_Finalize came before osao_finalize, from another thread "
                               "or inside osao: the frame left on the GPU is dropped");
  }
  ranks_->end_mpi();
  enabled_ = false;
  say(OSAO_OK, now ? "MPI_Finalize came before osao_finalize: the stream was closed there, its "
                     "frames written"
                   : "MPI_Finalize came before osao_finalize: no later step is rendered; "
                     "osao_finalize writes the frames in flight and frees the context");
}

void Run::end_at_exit() {
  if (ended_ || busy_) return;
  error_sink_ = nullptr;
  if (line_sink_ && !log_) log_ = stdout;
  line_sink_ = nullptr;
  try {
    finish();
    stream_.reset();  // its lock, and its files if it holds no frame
  } catch (...) {     // an exit handler must return; the summary said what it could
    ended_ = true, ended_status_ = OSAO_ERROR_INTERNAL;
  }
  say(OSAO_OK,
      "the process exited without osao_finalize: the stream was closed at its exit, "
      "its frames written (call osao_finalize to see its status)");
}

// ---- messages -----------------------------------------------------------------------------

void Run::report(osao_status status, const std::string& message) {
  last_error_ = message;
  say(status, message);
}

// The callback with `status`, and one line in the log on rank 0; warnings about a frame that
// was written all the same come with OSAO_OK and leave last_error alone.
// With `log none` a host's callback alone has them (fix osao prints them with its name).
void Run::say(osao_status status, const std::string& message) {
  to_error_sink(status, message.c_str());
  if (ranks_->rank() != 0 || (error_sink_ && !log_)) return;
  FILE* out = log_ ? log_ : stderr;
  // A log past RLIMIT_FSIZE, or a pipe whose reader has gone, is a failed write, not the
  // process's end.
  WriteSignalsHeld held;
  errno = 0;
  std::fprintf(out, "osao: %s\n", message.c_str());
  if (std::fflush(out) != 0 && out == log_) log_write_failed(errno);
}

void Run::log_line(const std::string& line) {
  to_line_sink(line.c_str());
  if (!log_) return;
  errno = 0;
  WriteSignalsHeld held;
  std::fprintf(log_, "osao: %s\n", line.c_str());
  if (std::fflush(log_) != 0) log_write_failed(errno);
}

// The frames go on without their log; said once, with the system's reason. A pipe whose reader
// has gone (`./md | head`) takes nothing more: that log is given up (its buffered bytes
// dropped, or the exit's flush would raise SIGPIPE), the messages go to stderr.
void Run::log_write_failed(int error) {
  if (!error) error = EIO;
  const bool gone = error == EPIPE && !own_log_;
  if (gone) __fpurge(log_), log_ = nullptr;
  if (log_failed_) return;
  log_failed_ = true;
  const std::string why =
      "cannot write the log '" + settings_.log + "': " + std::strerror(error) +
      (gone ? " (its reader has gone); no more progress lines are written, the frames go on"
            : "; the progress lines are lost, the frames go on");
  to_error_sink(OSAO_OK, why.c_str());
  WriteSignalsHeld held;
  std::fprintf(stderr, "osao: %s\n", why.c_str());
  std::fflush(stderr);
}

// A host's callback that throws (a C++ exception through a C callback) would unwind osao's frame
// and be taken for a bug of osao's: it is caught, said on stderr, and not called again (its
// messages go to the log or stderr, as without it).
namespace {

// Whether the host's callback `which` returned (false: it threw, said on stderr).
template <typename Call>
bool returned(const char* which, const Call& call) {
  try {
    call();
    return true;
  } catch (...) {
    std::fprintf(stderr,
                 "osao: the %s callback threw an exception, which osao cannot pass on (callbacks "
                 "must return); it is called no more\n",
                 which);
    return false;
  }
}

}  // namespace

void Run::to_error_sink(osao_status status, const char* message) {
  if (error_sink_ && !returned("error", [&] { error_sink_(status, message, error_user_); }))
    error_sink_ = nullptr;
}

void Run::to_line_sink(const char* line) {
  if (line_sink_ && !returned("log", [&] { line_sink_(line, line_user_); })) {
    line_sink_ = nullptr;
    if (!log_) log_ = stdout;  // the lines go on where they go without a callback
  }
}

}  // namespace osao
