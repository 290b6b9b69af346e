// The run's set-up (Run::initialize): the deck read on rank 0 and agreed by all, the memory
// budget, the outputs and the log, the frame pipeline. The frames are in run.cpp.
#include "run.h"

#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <climits>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <stdexcept>
#include <thread>

#include "config/deck.h"
#include "config/memory_budget.h"
#include "threads.h"

namespace osao {

namespace fs = std::filesystem;

std::vector<Token> deck_tokens_for_all(Ranks& ranks, const char* deck_file, const char* deck_text) {
  std::string packed, why;
  if (ranks.rank() == 0) {
    try {
      packed = pack_tokens(read_deck_settings(deck_file, deck_text));
    } catch (const std::exception& e) {
      why = e.what();
    }
  }
  if (ranks.broadcast(!why.empty()))  // rank 0 could not read it
    throw Failure{OSAO_ERROR_DECK, why.empty() ? "the deck could not be read" : why};
  return unpack_tokens(ranks.broadcast(packed));
}

// ---- initialize ---------------------------------------------------------------------------

Run::Run(std::unique_ptr<Ranks> ranks) : ranks_(std::move(ranks)) {}

Run::~Run() {
  if (own_log_ && log_) std::fclose(log_);
}

osao_status Run::initialize(const char* deck_file, const char* deck_text, bool have_place) {
  try {
    start(deck_file, deck_text, have_place);
    return OSAO_OK;
  } catch (const Failure& f) {
    // Without a GL context the simulation may still run on, if the deck allows it.
    if (f.status == OSAO_ERROR_GL && settings_.on_error == ErrorPolicy::warn) {
      enabled_ = false;
      report(f.status, f.message + " -- the simulation goes on without images (on_error warn)");
      return OSAO_OK;
    }
    last_error_ = f.message;  // the caller prints it (osao_last_error), once
    return f.status;
  } catch (const std::exception& e) {
    last_error_ = std::string("internal error: ") + e.what();
    return OSAO_ERROR_INTERNAL;
  }
}

namespace {

// `queue` when the deck does not say: 2 (frames left on the GPU and written by a worker thread)
// where each rank of rank 0's node has two cores or more, else 0. With 2 ranks on 2 cores the
// worker took its time from the ranks and `queue 0` was the cheaper (bench/RESULTS.md, "Quiet
// reruns after the session's merges"). Rank 0 decides for all: the deferred frames are
// fetched and composited collectively.
int default_queue(Ranks& ranks) {
  const int node_size = ranks.node_rank_and_size().second;
  int cores = int(std::max(1u, std::thread::hardware_concurrency())) / std::max(1, node_size);
  cpu_set_t allowed;
  if (sched_getaffinity(0, sizeof allowed, &allowed) == 0)
    cores = std::min(cores, CPU_COUNT(&allowed));  // a rank bound to fewer cores
  return ranks.broadcast(cores >= 2) ? 2 : 0;
}

}  // namespace

void Run::start(const char* deck_file, const char* deck_text, bool have_place) {
  // An argument error on one rank joins the agreement: no rank waits in the broadcast.
  const bool one_deck = (deck_file != nullptr) != (deck_text != nullptr);
  ranks_->settle("arguments", one_deck && have_place ? OSAO_OK : OSAO_ERROR_ARGUMENT,
                 "osao_initialize: give a deck file or deck text (exactly one), and a place for "
                 "the context");
  std::vector<Token> tokens = deck_tokens_for_all(*ranks_, deck_file, deck_text);
  try {
    apply_settings(tokens, settings_);
  } catch (const std::exception& e) {
    throw Failure{OSAO_ERROR_DECK, e.what()};
  }
  Settings& s = settings_;
  ranks_->choose_renderers(s.renderers);
  if (s.queue < 0) s.queue = default_queue(*ranks_);
  if (s.output.empty() && s.write_images) s.output = "frames/osao.*.png";
  pattern_ = output_pattern(s);
  output_ = s.write_images ? pattern_ : "none";
  for (const std::string& n : s.notes) notes_ += n + "\n";
  views_ = frame_views(s);
  for (size_t k = 0; k < views_.size(); ++k)
    if (views_[k].name == s.movie_view) movie_view_ = k;
  if (s.log == "screen") log_ = stdout;
  // Every rendering rank holds its pictures: each checks its own budget, all agree.
  const std::string too_much = ranks_->renders() ? memory_problem(s, views_.size(), s.queue) : "";
  ranks_->settle("memory", too_much.empty() ? OSAO_OK : OSAO_ERROR_ARGUMENT, too_much);
  open_outputs();
  // The stream's notes are the set-up's: in the log and in notes() (fix osao prints those with
  // its name into log.lammps; said through the error callback they were warnings, or stderr).
  std::vector<std::string> stream_notes;
  for (const std::string note :
       {stream_ ? stream_->movie_note() : "", stream_ ? stream_->earlier_note() : ""})
    if (!note.empty()) stream_notes.push_back(note), notes_ += note + "\n";
  make_pipeline();
  if (ranks_->rank() != 0) return;
  const auto& ctx = pipeline_->renderer().context();
  std::string to = s.write_images ? pattern_ : "";
  if (views_.size() > 1) to += " (" + std::to_string(views_.size()) + " views)";
  if (!s.movie.empty()) to += std::string(s.write_images ? " and " : "") + "the movie " + s.movie;
  const NodeRenderers* drawn_by = ranks_->renderers();
  const int drawing = drawn_by ? drawn_by->rendering_ranks() : 0;
  const std::string ranks =
      drawn_by ? "; " + std::to_string(drawing) + " of the ranks draw" + (drawing == 1 ? "s" : "")
               : "";
  const std::string when = s.caller_schedule ? "the steps the caller hands over"
                           : s.every == 1    ? "every step"
                                             : "every " + std::to_string(s.every) + " steps";
  log_line("rendering " + when + " to " + to + " (" + ctx.renderer() + ", " + ctx.platform() +
           ranks + ")");
  for (const std::string& note : s.notes) log_line(note);
  for (const std::string& note : stream_notes) log_line(note);
  const std::string hint = pipeline_->renderer().speed_hint();
  if (!hint.empty()) log_line("hint: " + hint);
}

// Rank 0: the log file, the output directory, the manifest, the page and the movie; found out
// now, not at the first frame.
void Run::open_outputs() {
  osao_status io = OSAO_OK;
  std::string why;
  if (ranks_->rank() == 0) {
    try {
      // The stream first: it makes the output directory, where the log may go.
      stream_ = std::make_unique<ImageStream>(stream_settings(settings_), pattern_);
      writer_ = std::make_unique<FrameWriter>(stream_.get(), settings_.queue);
      open_log();
    } catch (const std::exception& e) {
      io = OSAO_ERROR_IO, why = e.what();
    }
  }
  // The other ranks write nothing; their writer holds the step they leave on the GPU.
  if (ranks_->rank() != 0) writer_ = std::make_unique<FrameWriter>(nullptr, settings_.queue);
  ranks_->settle("outputs", io, why);
}

// The deck's `log`: screen, none, /dev/stdout or /dev/stderr, or a file (a terminal or
// /dev/null too), never through a link, never waited on (a FIFO), never one of the stream's
// own files.
void Run::open_log() {
  log_ = open_log_file(settings_.log, pattern_, settings_.movie);
  own_log_ = log_ && log_ != stdout && log_ != stderr;
}

void Run::make_pipeline() {
  // Ranks on one node share its cores: osao's loops and llvmpipe's rasterizer threads take
  // their share (LP_NUM_THREADS only if the user has not set it). A rendering rank draws while
  // the ranks it draws for wait: it takes their share too.
  const int node_size = ranks_->node_rank_and_size().second;
  const NodeRenderers* drawn_by = ranks_->renderers();
  const bool renders = ranks_->renders();
  if (ranks_->mpi()) {
    const int sharing = renders && drawn_by ? drawn_by->renderers_on_node() : node_size;
    int share = std::max(1, int(std::thread::hardware_concurrency()) / std::max(1, sharing));
    set_thread_budget(share);
    setenv("LP_NUM_THREADS", std::to_string(share).c_str(), 0);
  }
  // One GPU per rendering rank of a node (EGL device: its index on the node mod device count).
  const int device = ranks_->device_index();
  const Attempt made = attempt(Blame::settings, 0, [&] {
    // A rank that hands its particles over makes no GL context and draws no labels.
    pipeline_ = std::make_unique<FramePipeline>(settings_, device, renders);
    if (renders) annotations_ = std::make_unique<Annotations>(settings_);  // opens the font
    pipeline_->leave_room_for(annotations_.get());  // on every rank that draws: framed alike
  });
  for (const LabelSpec& label : settings_.labels)
    for (const std::string& n : osao::label_values(label.text)) label_names_.insert(n);
  for (const std::string& n : label_names_) label_values_ += (label_values_.empty() ? "" : " ") + n;
  ranks_->settle("context", made.status, made.why);
  // After the GL context, whose rasterizer threads count against the same limits.
  const std::string fewer = ready_thread_pool();
  if (!fewer.empty()) say(OSAO_OK, fewer);
}

}  // namespace osao
