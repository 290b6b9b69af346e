#include "run.h"

#include <fcntl.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>
#include <stdexcept>
#include <thread>

#include "deck.h"
#include "huge_pages.h"
#include "threads.h"

namespace osao {

namespace fs = std::filesystem;

// ---- the ranks ----------------------------------------------------------------------------

Ranks::Ranks(MPI_Comm comm) : comm_(comm) {
  if (comm == MPI_COMM_NULL) return;
  int size = 1;
  if (MPI_Comm_rank(comm, &rank_) != MPI_SUCCESS || MPI_Comm_size(comm, &size) != MPI_SUCCESS)
    throw Failure{OSAO_ERROR_MPI, "the communicator passed to osao_initialize is not valid"};
  if (size > 1) mpi_ = std::make_unique<MpiCollectives>(comm);
}

bool Ranks::agree(const char*, bool ok, osao_status& status, std::string& why) {
  return mpi_ ? mpi_->agree(ok, status, why) : ok;
}

void Ranks::settle(const char* stage, osao_status status, std::string why, const std::string& at,
                   bool rendered) {
  const auto t = Clock::now();
  const bool ok = agree(stage, status == OSAO_OK, status, why);
  waited_ms_ += ms_since(t);
  if (!ok) throw Failure{status == OSAO_OK ? OSAO_ERROR_MPI : status, at + why, rendered};
}

bool Ranks::broadcast(bool flag) {
  int value = flag;
  if (mpi_) MPI_Bcast(&value, 1, MPI_INT, 0, comm_);
  return value != 0;
}

std::string Ranks::broadcast(std::string bytes) {
  if (!mpi_) return bytes;
  unsigned long long n = bytes.size();
  MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, comm_);
  bytes.resize(n);
  // In pieces that an int counts, however long the deck.
  for (size_t at = 0; at < n; at += INT_MAX)
    MPI_Bcast(bytes.data() + at, int(std::min<size_t>(n - at, INT_MAX)), MPI_CHAR, 0, comm_);
  return bytes;
}

std::pair<int, int> Ranks::node_rank_and_size() {
  return mpi_ ? osao::node_rank_and_size(comm_) : std::pair{0, 1};
}

// ---- the deck -----------------------------------------------------------------------------

namespace {

std::string unallocatable(size_t count) {
  return "cannot allocate memory for " + std::to_string(count) +
         " particles (osao_particles.count); is the count right?";
}

// Rank 0: the deck's tokens, with the tokens of each `deck FILE` line in its place.
std::vector<Token> read_tokens(const char* deck_file, const char* deck_text) {
  std::vector<Token> given =
      deck_file ? read_deck(deck_file) : tokenize_deck(deck_text, "deck text");
  std::vector<Token> tokens;
  for (size_t i = 0; i < given.size(); ++i) {
    const bool starts_setting = i == 0 || given[i - 1].text == "\n";
    if (!starts_setting || given[i].text != "deck") {
      tokens.push_back(given[i]);
      continue;
    }
    if (deck_file || i + 1 >= given.size() || given[i + 1].text == "\n" ||
        (i + 2 < given.size() && given[i + 2].text != "\n"))
      throw DeckError("keyword 'deck' at " + given[i].where +
                      (deck_file ? ": a deck file cannot read another; put its settings in this one"
                                 : ": give one file name after it: deck FILE"));
    for (Token& t : read_deck(given[++i].text)) tokens.push_back(std::move(t));
    tokens.push_back({"\n", given[i].where});
  }
  return tokens;
}

// Bytes this process may still take: the least of MemAvailable, its address-space and data
// limits and its cgroup's memory.max (batch systems set the last two); 0 if none is known.
double memory_available() {
  double least = 0;
  auto take = [&](double bytes) {
    if (bytes > 0 && (least == 0 || bytes < least)) least = bytes;
  };
  std::ifstream meminfo("/proc/meminfo");
  for (std::string key; meminfo >> key;) {
    double kib = 0;
    meminfo >> kib;
    if (key == "MemAvailable:") take(kib * 1024);
    meminfo.ignore(1 << 10, '\n');
  }
  // The limits less what the process already holds (llvmpipe's threads and code count).
  double vm_size = 0, vm_data = 0;
  std::ifstream status("/proc/self/status");
  for (std::string key; status >> key;) {
    double kib = 0;
    if (key == "VmSize:" && status >> kib) vm_size = kib * 1024;
    if (key == "VmData:" && status >> kib) vm_data = kib * 1024;
    status.ignore(1 << 10, '\n');
  }
  for (const auto& [which, held] :
       {std::pair{RLIMIT_AS, vm_size}, std::pair{RLIMIT_DATA, vm_data}}) {
    rlimit r{};
    if (getrlimit(which, &r) == 0 && r.rlim_cur != RLIM_INFINITY)
      take(std::max(double(r.rlim_cur) - held, 1.0));
  }
  // The process's memory cgroup and those above it: v2 (memory.max, memory.current) and v1
  // (memory.limit_in_bytes, memory.usage_in_bytes).
  std::ifstream groups("/proc/self/cgroup");
  for (std::string line; std::getline(groups, line);) {
    const size_t a = line.find(':'), b = line.find(':', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    const std::string controllers = line.substr(a + 1, b - a - 1);
    const bool v2 = controllers.empty(), v1 = controllers.find("memory") != std::string::npos;
    if (!v1 && !v2) continue;
    fs::path dir = fs::path(v2 ? "/sys/fs/cgroup" : "/sys/fs/cgroup/memory") /
                   fs::path(line.substr(b + 1)).relative_path();
    for (int up = 0; up < 64; ++up, dir = dir.parent_path()) {
      std::ifstream max(dir / (v2 ? "memory.max" : "memory.limit_in_bytes"));
      std::ifstream current(dir / (v2 ? "memory.current" : "memory.usage_in_bytes"));
      double limit = 0, used = 0;
      if (max >> limit && current >> used && limit < 1e18) take(std::max(limit - used, 1.0));
      if (dir == dir.root_path() || dir.filename() == "cgroup" || dir.filename() == "memory") break;
    }
  }
  return least;
}

// The pictures a frame holds in flight (the queue's, one being drawn, each view's, with their
// EXR channels) and the renderer's per-pixel buffers, against what the machine and its limits
// leave this process: "" if they fit, else what to change. Refused at set-up, not as a
// std::bad_alloc at some frame.
std::string memory_problem(const Settings& s, size_t views) {
  const double pixels = double(s.width) * s.height;
  const double per_picture = pixels * (4 + (s.depth_channel ? 4 : 0) + (s.ambient_channel ? 4 : 0));
  // Each picture in flight, and its encoded bytes (PNG level 0 is as large as the pixels).
  const double in_flight = double(std::max(s.queue, 0) + 1) * double(views) * 2 * per_picture;
  const double renderer = pixels * 32;  // ids, depths, the culler's and the shading pass's
  const double need = in_flight + renderer, have = memory_available();
  if (have <= 0 || need <= 0.8 * have) return "";
  auto gib = [](double b) {
    char text[32];
    std::snprintf(text, sizeof text, "%.1f GiB", b / (1 << 30));
    return std::string(text);
  };
  return "size " + std::to_string(s.width) + " " + std::to_string(s.height) + " with " +
         std::to_string(views) + " view" + (views > 1 ? "s" : "") + " and queue " +
         std::to_string(s.queue) + " holds about " + gib(need) + " of pictures (" +
         std::to_string(std::max(s.queue, 0) + 1) + " frames in flight); this process has " +
         gib(have) + " (the machine's free memory and its limits): lower size, views or queue";
}

}  // namespace

std::vector<Token> deck_tokens_for_all(Ranks& ranks, const char* deck_file, const char* deck_text) {
  std::string packed, why;
  if (ranks.rank() == 0) {
    try {
      packed = pack_tokens(read_tokens(deck_file, deck_text));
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
// worker took its time from the ranks: `queue 0` was 14 % cheaper (bench/RESULTS.md, "Quiet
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
  if (s.queue < 0) s.queue = default_queue(*ranks_);
  if (s.output.empty() && s.write_images) s.output = "frames/osao.*.png";
  pattern_ = output_pattern(s);
  output_ = s.write_images ? pattern_ : "none";
  views_ = frame_views(s);
  for (size_t k = 0; k < views_.size(); ++k)
    if (views_[k].name == s.movie_view) movie_view_ = k;
  if (s.log == "screen") log_ = stdout;
  // Every rank holds its pictures: each checks its own budget, all agree.
  const std::string too_much = memory_problem(s, views_.size());
  ranks_->settle("memory", too_much.empty() ? OSAO_OK : OSAO_ERROR_ARGUMENT, too_much);
  open_outputs();
  if (stream_ && !stream_->movie_note().empty()) say(OSAO_OK, stream_->movie_note());
  make_pipeline();
  if (ranks_->rank() != 0) return;
  const auto& ctx = pipeline_->renderer().context();
  std::string to = s.write_images ? pattern_ : "";
  if (views_.size() > 1) to += " (" + std::to_string(views_.size()) + " views)";
  if (!s.movie.empty()) to += std::string(s.write_images ? " and " : "") + "the movie " + s.movie;
  log_line("rendering every " + std::to_string(s.every) + " steps to " + to + " (" +
           ctx.renderer() + ", " + ctx.platform() + ")");
  for (const std::string& note : s.notes) log_line(note);
  if (ctx.renderer().find("llvmpipe") != std::string::npos && !huge_pages_for_malloc())
    log_line(
        "hint: on llvmpipe frames draw 2-3x faster with transparent huge pages for malloc'd "
        "memory: export GLIBC_TUNABLES=glibc.malloc.hugetlb=1 before the run");
}

// Rank 0: the log file, the output directory, the manifest, the page and the movie; found out
// now, not at the first frame.
void Run::open_outputs() {
  osao_status io = OSAO_OK;
  std::string why;
  if (ranks_->rank() == 0) {
    try {
      // The stream first: it makes the output directory, where the log may go.
      stream_ = std::make_unique<ImageStream>(settings_, pattern_);
      writer_ = std::make_unique<FrameWriter>(*stream_, settings_.queue);
      open_log();
    } catch (const std::exception& e) {
      io = OSAO_ERROR_IO, why = e.what();
    }
  }
  ranks_->settle("outputs", io, why);
}

// The deck's `log`: screen, none, /dev/stdout or /dev/stderr, or a file (a terminal or
// /dev/null too), never through a link, never waited on (a FIFO), never one of the stream's
// own files.
void Run::open_log() {
  const std::string& log = settings_.log;
  if (log == "none" || log == "screen") return;
  if (log == "/dev/stdout" || log == "/dev/stderr") {
    log_ = log == "/dev/stdout" ? stdout : stderr;  // links, but the user's own choice
    return;
  }
  // The stream's own files: by path, and by inode where both exist (a hard link, a bind mount).
  std::vector<fs::path> own;
  if (!pattern_.empty()) {
    const fs::path dir = fs::path(pattern_).parent_path();
    for (const char* name : {"streams.txt", "viewer.html"}) own.push_back(dir / name);
    own.push_back(dir / manifest_name(pattern_));
  }
  if (!settings_.movie.empty())
    own.push_back(settings_.movie), own.push_back(settings_.movie + ".ffmpeg.log");
  std::error_code ec;
  const fs::path mine = fs::weakly_canonical(log, ec);
  struct stat log_st {};
  const bool log_exists = ::stat(log.c_str(), &log_st) == 0;
  for (const fs::path& file : own) {
    struct stat st {};
    std::error_code ec2;
    const bool same_path = !ec && mine == fs::weakly_canonical(file, ec2) && !ec2;
    const bool same_file = log_exists && ::stat(file.c_str(), &st) == 0 &&
                           st.st_dev == log_st.st_dev && st.st_ino == log_st.st_ino;
    if (same_path || same_file)
      throw std::runtime_error("the log '" + log + "' is the stream's own " +
                               file.filename().string() + "; give the log another name");
  }
  if (!pattern_.empty() && names_a_stream_file(log, pattern_))  // a frame, the lock
    throw std::runtime_error("the log '" + log +
                             "' is a name of the stream's own files (its frames or lock); give "
                             "the log another name");
  // O_NONBLOCK: a FIFO without a reader is refused at once, not waited on.
  const int fd = ::open(log.c_str(),
                        O_WRONLY | O_APPEND | O_CREAT | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC, 0644);
  struct stat kind {};
  int error = fd < 0 ? errno : ::fstat(fd, &kind) != 0 ? errno : 0;
  // A file, or a terminal or /dev/null (character devices never block a write for long).
  if (!error && !S_ISREG(kind.st_mode) && !S_ISCHR(kind.st_mode)) error = EINVAL;
  log_ = error ? nullptr : ::fdopen(fd, "a");
  if (!log_) {
    if (!error) error = errno;
    if (fd >= 0) ::close(fd);
    throw std::runtime_error(
        "cannot open the log file '" + log + "': " +
        (error == ELOOP    ? std::string("it is a symbolic link, which osao does not follow")
         : error == ENXIO  ? std::string("it is a FIFO (named pipe), not a regular file")
         : error == EINVAL ? std::string("it is a FIFO, a block device or a directory; give a "
                                         "file, screen or none")
                           : std::string(std::strerror(error))));
  }
  own_log_ = true;
}

void Run::make_pipeline() {
  // Ranks on one node share its cores: osao's loops and llvmpipe's rasterizer threads take
  // their share (LP_NUM_THREADS only if the user has not set it).
  auto [node_rank, node_size] = ranks_->node_rank_and_size();
  if (ranks_->mpi()) {
    int share = std::max(1, int(std::thread::hardware_concurrency()) / std::max(1, node_size));
    set_thread_budget(share);
    setenv("LP_NUM_THREADS", std::to_string(share).c_str(), 0);
  }
  osao_status status = OSAO_OK;
  std::string why;
  try {
    // One GPU per rank of a node (EGL device: local rank mod device count).
    pipeline_ = std::make_unique<FramePipeline>(settings_, node_rank);
  } catch (const std::invalid_argument& e) {  // settings the driver cannot hold
    status = OSAO_ERROR_ARGUMENT, why = e.what();
  } catch (const std::exception& e) {
    status = OSAO_ERROR_GL, why = e.what();
  }
  ranks_->settle("context", status, why);
}

const std::string* Run::setting(const std::string& keyword) const {
  if (keyword == "output") return &output_;
  if (keyword == "log") return &settings_.log;
  if (keyword == "color_by") return &settings_.color_by;
  auto told = settings_.told.find(keyword);
  return told != settings_.told.end() ? &told->second : nullptr;
}

// ---- frames -------------------------------------------------------------------------------

osao_status Run::execute(long long step, double time, const ParticleView& particles, const Box* box,
                         const Failure& argument) {
  if (!due(step)) return OSAO_SKIPPED;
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
  FrameFacts facts;
  facts.step = step, facts.time = time;
  osao_status status = OSAO_OK;
  std::string why;
  bool prepared = false;
  try {
    pipeline_->prepare(particles, box, ranks_->collectives());
    prepared = true;
  } catch (const OtherRankFailed&) {
    // the failing rank brings the message to the agreement
  } catch (const std::invalid_argument& e) {
    status = OSAO_ERROR_ARGUMENT, why = e.what();
  } catch (const std::length_error&) {  // a count that cannot be allocated: the caller's
    status = OSAO_ERROR_ARGUMENT, why = unallocatable(particles.count);
  } catch (const std::bad_alloc&) {
    status = OSAO_ERROR_ARGUMENT, why = unallocatable(particles.count);
  } catch (const std::exception& e) {
    status = OSAO_ERROR_GL, why = e.what();
  }
  if (!prepared && status == OSAO_OK) {
    // Another rank failed inside the pipeline: agree on its message.
    ranks_->settle("prepare", OSAO_OK, "", at);
    throw Failure{OSAO_ERROR_MPI, at};
  }
  ranks_->settle("prepare", status, why, at);
  // Every rank holds the global counts: each calls its callback, rank 0 writes the line.
  facts.counts = pipeline_->counts();
  if (!pipeline_->scalar_range_found().empty() && ranks_->rank() == 0)
    log_line(at + pipeline_->scalar_range_found());
  facts.particles = facts.counts.drawn;
  report_.particles = facts.particles;
  const std::string left_out = left_out_message(facts.counts, !unknown_types_said_);
  unknown_types_said_ |= facts.counts.unknown_type > 0;
  if (!left_out.empty()) say(OSAO_OK, at + left_out);
  // The volume does not depend on the camera: it is paid once, in the first view's line.
  facts.volume_ms = pipeline_->times().volume();
  drawn_.step = step, drawn_.on_cpu = true;
  for (size_t k = 0; k < views_.size(); ++k, facts.volume_ms = 0) draw_view(k, facts, at);
  // With a queue the pictures are left on the GPU: handed over at the next rendered step, flush
  // or finalize (finish_drawn), so that the GPU draws while the simulation goes on. Pictures the
  // CPU shaded (a software rasterizer's) are finished already: handed over within this step
  // (render), so that the writer encodes them beside the simulation's steps, not beside the
  // next frame's passes, whose threads wait for each other (md_argon on 2 cores: its frames'
  // pack 5.9-7.2 -> 2.2-3.0 ms, osao_execute -15-25 %, the step loop no slower; RESULTS.md),
  // and each reaches the disk a frame sooner. Rank 0 decides: the hand-over is collective.
  const bool finish_now = settings_.queue > 0 && ranks_->broadcast(drawn_.on_cpu);
  if (!writer_) return finish_now;
  if (settings_.queue == 0) writer_->end_step(step);
  if (settings_.write_images && settings_.queue > 0)
    report_.file = output_name(pattern_, step, views_.back().name);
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
// left on the GPU, its facts kept in drawn_ for finish_drawn.
void Run::draw_view(size_t k, const FrameFacts& base, const std::string& at) {
  const NamedView& camera = views_[k];
  const bool later = settings_.queue > 0;
  osao_status status = OSAO_OK;
  std::string why;
  FrameImage* image = nullptr;
  try {
    // The pipeline's image is reused view to view; compositing overwrites it on rank 0.
    if (later)
      pipeline_->draw_later(camera.view);
    else
      image = const_cast<FrameImage*>(&pipeline_->draw(camera.view));
  } catch (const std::exception& e) {
    status = OSAO_ERROR_GL, why = e.what();
  }
  ranks_->settle("draw", status, why, at);
  const FrameTimes& times = pipeline_->times();
  const StageTimes& t = times.gpu;
  FrameFacts facts = base;
  facts.view = camera.name;
  facts.draw_ms = t.total();
  facts.parts = times.parts(base.volume_ms > 0);
  if (!later) return hand_over(k, *image, facts);
  drawn_.on_cpu = drawn_.on_cpu && t.cpu_shaded;
  // What the simulation paid for the view so far; the fetch adds to it.
  facts.wait_ms = ranks_->take_waited_ms();
  facts.frame_ms = ms_since(line_started_);
  line_started_ = Clock::now();
  drawn_.views.push_back(std::move(facts));
}

// A view's picture to rank 0's writer: composited under MPI (collective), with what the
// simulation paid for it up to here. The next view's line starts here.
void Run::hand_over(size_t k, FrameImage& image, FrameFacts& facts) {
  if (MpiCollectives* mpi = ranks_->mpi()) {
    mpi->composite(image, settings_.ambient_channel);
    facts.composite_ms = mpi->composite_ms;
  }
  facts.wait_ms += ranks_->take_waited_ms();
  // With a queue the write follows behind the simulation.
  facts.frame_ms = std::max(0.0, facts.frame_ms) + ms_since(line_started_);
  line_started_ = Clock::now();
  if (writer_) writer_->add(image, facts, k == movie_view_);  // rank 0
}

// The frame that the last rendered step left on the GPU (`queue` K): each view fetched, waiting
// for the GPU if it is still drawing, composited under MPI and handed to the writer in view
// order, then its step. Called on every rank at the same points (the next rendered step, flush,
// finalize), so the compositing stays collective. The time spent here is the frame's: its
// read_back part and its frame time grow by it. A read-back that fails on any rank fails the
// frame with its own step, under the error policy; the views before it are written.
osao_status Run::finish_drawn() {
  if (drawn_.views.empty()) return OSAO_OK;
  Drawn drawn = std::exchange(drawn_, Drawn());
  const std::string at = "step " + std::to_string(drawn.step) + ": ";
  line_started_ = Clock::now();
  ranks_->take_waited_ms();
  Failure failure{OSAO_OK, ""};
  size_t handed = 0;
  try {
    for (FrameFacts& facts : drawn.views) {
      osao_status status = OSAO_OK;
      std::string why;
      FrameImage* image = nullptr;
      try {
        image = const_cast<FrameImage*>(&pipeline_->fetch());
      } catch (const std::exception& e) {
        status = OSAO_ERROR_GL, why = e.what();
      }
      ranks_->settle("read back", status, why, at);
      const double fetch_ms = pipeline_->fetch_ms();
      facts.draw_ms += fetch_ms;
      for (auto& [name, ms] : facts.parts)
        if (std::strcmp(name, "read_back") == 0) ms += fetch_ms;
      hand_over(handed++, *image, facts);
    }
  } catch (const Failure& f) {
    failure = f;
  } catch (const std::exception& e) {
    failure = {OSAO_ERROR_INTERNAL, at + "internal error: " + e.what()};
  }
  if (failure.status != OSAO_OK) pipeline_->renderer().drop_pending();
  if (writer_ && handed > 0) writer_->end_step(drawn.step);  // waits while `queue` are in flight
  if (failure.status == OSAO_OK) return OSAO_OK;
  if (report_.step == drawn.step) report_.status = failure.status, report_.dropped = true;
  return failed(failure);
}

void Run::drop_drawn() {
  if (drawn_.views.empty()) return;
  drawn_ = Drawn();
  pipeline_->renderer().drop_pending();
}

osao_status Run::flush() {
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
  bool blocked = false;
  if (writer_) {
    for (StepWritten& done : writer_->collect(in_flight)) {
      const std::string at = "step " + std::to_string(done.step) + ": ";
      for (const auto& [facts, written] : done.views) progress(facts, written, at);
      if (done.error.empty()) {
        ++frames_;
        consecutive_failures_ = 0;
        continue;
      }
      if (report_.step == done.step) report_.status = OSAO_ERROR_IO, report_.dropped = true;
      errors.push_back(at + done.error);
      blocked |= done.blocked;
    }
  }
  osao_status status = errors.empty() ? OSAO_OK : OSAO_ERROR_IO;
  std::string why = errors.empty() ? "" : errors.front();
  if (ranks_->agree("write", errors.empty(), status, why)) return OSAO_OK;
  std::string packed;
  for (const auto& e : errors) packed += e + '\0';
  packed = ranks_->broadcast(packed);
  if (ranks_->broadcast(blocked)) output_blocked_ = true;
  osao_status first = OSAO_OK;
  for (size_t at = 0, end; (end = packed.find('\0', at)) != std::string::npos; at = end + 1) {
    std::string message = packed.substr(at, end - at);
    if (output_blocked_)
      message +=
          "; the frame is dropped, and the next ones are skipped, without rendering, until the "
          "output directory takes a frame again";
    const osao_status s = failed(Failure{status, message});
    if (first == OSAO_OK) first = s;
  }
  return first;
}

// Rank 0: a view that was written, in the log (and the movie's warning, if it stopped).
void Run::progress(const FrameFacts& facts, const Written& written, const std::string& at) {
  if (!written.warning.empty()) report(OSAO_ERROR_IO, at + written.warning);
  if (!written.file.empty()) last_frame_ = written.file;
  if (!written.file.empty() && facts.step == report_.step) report_.file = written.file;
  if (!log_ && !line_sink_) return;
  // The stages add up to the frame ("rest": what none of them covers); the write comes on top,
  // in the step with `queue 0`, behind the simulation otherwise.
  char line[256];
  std::snprintf(line, sizeof line,
                "step %lld: %zu particles, ms volume %.1f draw %.1f composite %.1f wait %.1f "
                "rest %.1f frame %.1f write %.1f -> ",
                facts.step, facts.particles, facts.volume_ms, facts.draw_ms, facts.composite_ms,
                facts.wait_ms, facts.rest_ms(), facts.frame_ms, written.write_ms);
  log_line(line + (settings_.write_images ? written.file : settings_.movie));
}

osao_status Run::finish() {
  // Every frame in flight is written before the summary counts them.
  osao_status status = flush();
  writer_.reset();
  const std::string movie = stream_ ? stream_->finish() : "";
  if (!movie.empty()) {
    status = OSAO_ERROR_IO;
    report(status, movie);
  }
  if (ranks_->rank() == 0) {
    const double wall = seconds_since(started_);
    char line[200];
    std::snprintf(line, sizeof line,
                  "%lld frames written, %lld failed; %.2f s in osao, %.1f %% of %.1f s since "
                  "osao_initialize",
                  frames_, failures_, seconds_inside_,
                  wall > 0 ? 100 * seconds_inside_ / wall : 0.0, wall);
    log_line(line);
  }
  return status;
}

// ---- messages -----------------------------------------------------------------------------

void Run::report(osao_status status, const std::string& message) {
  last_error_ = message;
  say(status, message);
}

// The callback with `status`, and one line in the log on rank 0; warnings about a frame that
// was written all the same come with OSAO_OK and leave last_error alone.
void Run::say(osao_status status, const std::string& message) {
  if (error_sink_) error_sink_(status, message.c_str(), error_user_);
  if (ranks_->rank() != 0) return;
  FILE* out = log_ ? log_ : stderr;
  FileSizeSignalHeld held;  // a log past RLIMIT_FSIZE is a failed write, not the process's end
  std::fprintf(out, "osao: %s\n", message.c_str());
  std::fflush(out);
}

void Run::log_line(const std::string& line) {
  if (line_sink_) line_sink_(line.c_str(), line_user_);
  if (!log_) return;
  errno = 0;
  FileSizeSignalHeld held;
  std::fprintf(log_, "osao: %s\n", line.c_str());
  if (std::fflush(log_) == 0 || log_failed_) return;
  // The frames go on without their log; said once, with the system's reason.
  log_failed_ = true;
  const std::string why = "cannot write the log '" + settings_.log +
                          "': " + std::strerror(errno ? errno : EIO) +
                          "; the progress lines are lost, the frames go on";
  if (error_sink_) error_sink_(OSAO_OK, why.c_str(), error_user_);
  std::fprintf(stderr, "osao: %s\n", why.c_str());
}

}  // namespace osao
