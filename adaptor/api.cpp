// The C API (include/osao/osao.h): a context per simulation, the schedule, the image stream
// (atomic frames, a JSON-lines manifest, progress lines) and the failure policy.
#include <mpi.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <new>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "deck.h"
#include "huge_pages.h"
#include "image_io.h"
#include "movie.h"
#include "osao/osao.h"
#include "output_dir.h"
#include "parallel.h"
#include "pipeline.h"
#include "settings.h"
#include "threads.h"
#include "viewer.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The message of a failed osao_initialize, per thread (there is no context to hold it).
thread_local std::string initialize_error;

// An error with the status it maps to at the C boundary.
struct Failure {
  osao_status status;
  std::string message;
  bool rendered = true;  // false: skipped before rendering (counts not toward max_failures)
};

std::string json_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\')
      out += '\\', out += c;
    else if (static_cast<unsigned char>(c) < 32) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else
      out += c;
  }
  return out;
}

}  // namespace

struct osao_context {
  osao::Settings settings;
  std::string pattern;                 // the output pattern with `format` applied
  std::vector<osao::NamedView> views;  // the cameras of each frame (`views`)
  std::unique_ptr<osao::Movie> movie;  // rank 0, with `movie`
  size_t movie_view = 0;               // which of `views` the movie shows
  std::unique_ptr<osao::FramePipeline> pipeline;
  std::unique_ptr<osao::MpiCollectives> mpi;  // more than one rank
  bool use_mpi = false;
  MPI_Comm comm = MPI_COMM_NULL;
  int rank = 0;
  size_t global_count = 0;  // particles of the last frame, over all ranks

  bool enabled = true;  // false once rendering has switched itself off
  int consecutive_failures = 0;
  long long frames = 0, failures = 0;
  double seconds_inside = 0;  // wall time spent in rendered osao_execute calls
  Clock::time_point started = Clock::now();

  // After a frame could not be written, frames are skipped without rendering until a probe
  // file of a frame's size can be written (every rank knows; rank 0 probes).
  bool output_blocked = false;
  size_t frame_bytes = 0;  // rank 0: the largest frame file written so far
  std::string manifest_path;
  FILE* log = nullptr;  // progress lines; null for `log none`
  bool own_log = false;

  std::string last_error;
  std::string last_frame;  // rank 0: the file of the last frame written
  osao_error_callback callback = nullptr;
  void* user_data = nullptr;

  bool unknown_types_said = false;  // the warning about types beyond the colour table, once

  // Records an error: last_error, the callback, and one line in the log on rank 0.
  void report(osao_status status, const std::string& message) {
    last_error = message;
    say(status, message);
  }
  // The callback with `status`, and one line in the log on rank 0; warnings about a frame that
  // was written all the same come with OSAO_OK and leave last_error alone.
  void say(osao_status status, const std::string& message) {
    if (callback) callback(status, message.c_str(), user_data);
    if (rank == 0) {
      FILE* out = log ? log : stderr;
      std::fprintf(out, "osao: %s\n", message.c_str());
      std::fflush(out);
    }
  }

  ~osao_context() {
    if (own_log && log) std::fclose(log);
  }
};

namespace {

// Rank 0 reads and tokenizes the deck (expanding ${NAME} from its own environment, which other
// nodes may not share) and sends the tokens to every rank: all then parse the very same words
// and agree on every setting and error.
std::vector<osao::Token> deck_tokens_for_all(osao_context& c, const char* deck_file,
                                             const char* deck_text) {
  const std::string source = deck_file ? deck_file : "deck text";
  std::string packed, why;
  int failed = 0;
  if (c.rank == 0) {
    try {
      std::vector<osao::Token> tokens =
          deck_file ? osao::read_deck(deck_file) : osao::tokenize_deck(deck_text, source);
      // Tokens hold no control characters but the line end "\n": 0x1f and 0x1e separate.
      for (const auto& t : tokens) packed += t.text + '\x1f' + t.where + '\x1e';
    } catch (const std::exception& e) {
      failed = 1, why = e.what();
    }
  }
  if (c.use_mpi) {
    unsigned long long n = packed.size();
    MPI_Bcast(&failed, 1, MPI_INT, 0, c.comm);
    MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, c.comm);
    packed.resize(n);
    if (n) MPI_Bcast(packed.data(), int(n), MPI_CHAR, 0, c.comm);
  }
  if (failed) throw Failure{OSAO_ERROR_DECK, why.empty() ? "the deck could not be read" : why};
  std::vector<osao::Token> tokens;
  for (size_t at = 0; at < packed.size();) {
    size_t unit = packed.find('\x1f', at), record = packed.find('\x1e', unit);
    tokens.push_back({packed.substr(at, unit - at), packed.substr(unit + 1, record - unit - 1)});
    at = record + 1;
  }
  return tokens;
}

void initialize(osao_context& c, const char* deck_file, const char* deck_text, int fortran_comm) {
  if (fortran_comm != OSAO_NO_MPI) {
    int initialized = 0;
    MPI_Initialized(&initialized);
    if (!initialized)
      throw Failure{OSAO_ERROR_MPI,
                    "MPI is not initialized: call MPI_Init before osao_initialize, or pass "
                    "OSAO_NO_MPI"};
    c.use_mpi = true;
    c.comm = MPI_Comm_f2c(fortran_comm);
    int size = 1;
    if (MPI_Comm_rank(c.comm, &c.rank) != MPI_SUCCESS ||
        MPI_Comm_size(c.comm, &size) != MPI_SUCCESS)
      throw Failure{OSAO_ERROR_MPI, "the communicator passed to osao_initialize is not valid"};
    if (size > 1) c.mpi = std::make_unique<osao::MpiCollectives>(c.comm);
  }
  std::vector<osao::Token> tokens = deck_tokens_for_all(c, deck_file, deck_text);
  try {
    osao::apply_settings(tokens, c.settings);
  } catch (const std::exception& e) {
    throw Failure{OSAO_ERROR_DECK, e.what()};
  }
  osao::Settings& s = c.settings;
  if (s.output.empty() && s.write_images) s.output = "frames/osao.*.png";
  c.pattern = osao::output_pattern(s);
  c.views = osao::frame_views(s);
  for (size_t k = 0; k < c.views.size(); ++k)
    if (c.views[k].name == s.movie_view) c.movie_view = k;
  if (s.log == "none") {
    c.log = nullptr;
  } else if (s.log == "screen") {
    c.log = stdout;
  }
  fs::path dir = fs::path(c.pattern).parent_path();
  osao_status io = OSAO_OK;
  std::string io_why;
  if (c.rank == 0) {
    try {
      if (s.log != "none" && s.log != "screen") {
        c.log = std::fopen(s.log.c_str(), "a");
        if (!c.log) throw Failure{OSAO_ERROR_IO, "cannot open the log file '" + s.log + "'"};
        c.own_log = true;
      }
      // The output directories exist and take files: found out now, not at the first frame.
      if (s.write_images) {
        osao::prepare_output_directory(dir);
        c.manifest_path = ((dir.empty() ? fs::path(".") : dir) / "manifest.jsonl").string();
        osao::append_line(c.manifest_path, "");  // creates it if need be
        osao::write_viewer(dir.empty() ? fs::path(".") : dir);
      }
      if (!s.movie.empty()) {
        osao::prepare_output_directory(fs::path(s.movie).parent_path());
        c.movie = std::make_unique<osao::Movie>(s.movie, s.movie_fps, s.width, s.height);
      }
    } catch (const Failure& f) {
      io = f.status, io_why = f.message;
    } catch (const std::exception& e) {
      io = OSAO_ERROR_IO, io_why = e.what();
    }
  }
  if (c.mpi ? !c.mpi->agree(io == OSAO_OK, io, io_why) : io != OSAO_OK) throw Failure{io, io_why};
  // Ranks on one node share its cores: osao's loops and llvmpipe's rasterizer threads take
  // their share (LP_NUM_THREADS only if the user has not set it).
  auto [node_rank, node_size] = c.mpi ? osao::node_rank_and_size(c.comm) : std::pair{0, 1};
  if (c.mpi) {
    int share = std::max(1, int(std::thread::hardware_concurrency()) / std::max(1, node_size));
    osao::set_thread_budget(share);
    setenv("LP_NUM_THREADS", std::to_string(share).c_str(), 0);
  }
  // Tests only (docs/reliability.md): OSAO_TEST_FAIL=RANK:STAGE makes that rank fail at STAGE
  // (context: no EGL driver; volume, draw: see FramePipeline::test_failure), to show that a
  // failure on one rank reaches every rank.
  std::string injected;
  if (const char* fail = std::getenv("OSAO_TEST_FAIL")) {
    char stage[16] = "";
    int rank = -1;
    if (std::sscanf(fail, "%d:%15s", &rank, stage) == 2 && rank == c.rank) injected = stage;
  }
  if (injected == "context")
    setenv("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent/OSAO_TEST_FAIL.json", 1);
  // One GPU per rank of a node (EGL device local rank mod device count).
  osao_status status = OSAO_OK;
  std::string why;
  try {
    c.pipeline = std::make_unique<osao::FramePipeline>(s, node_rank);
    c.pipeline->test_failure = injected;
  } catch (const std::exception& e) {
    status = OSAO_ERROR_GL;
    why = e.what();
  }
  if (c.mpi ? !c.mpi->agree(status == OSAO_OK, status, why) : status != OSAO_OK)
    throw Failure{status, why};
  if (c.rank == 0 && c.log) {
    const auto& ctx = c.pipeline->renderer().context();
    std::string to = s.write_images ? c.pattern : "";
    if (c.views.size() > 1) to += " (" + std::to_string(c.views.size()) + " views)";
    if (c.movie) to += std::string(s.write_images ? " and " : "") + "the movie " + s.movie;
    std::fprintf(c.log, "osao: rendering every %lld steps to %s (%s, %s)\n", s.every, to.c_str(),
                 ctx.renderer().c_str(), ctx.platform().c_str());
    if (ctx.renderer().find("llvmpipe") != std::string::npos && !osao::huge_pages_for_malloc())
      std::fprintf(c.log,
                   "osao: hint: on llvmpipe frames draw 2-3x faster with transparent huge pages "
                   "for malloc'd memory: export GLIBC_TUNABLES=glibc.malloc.hugetlb=1 before "
                   "the run\n");
    std::fflush(c.log);
  }
}

osao::ParticleView view_of(const osao_particles& p, const osao::Settings& s) {
  osao::ParticleView v;
  v.count = p.count;
  // Read as an integer: loading a value outside the enum through the enum type is undefined.
  std::underlying_type_t<osao_real> real;
  std::memcpy(&real, &p.real, sizeof real);
  if (real != OSAO_FLOAT64 && real != OSAO_FLOAT32)
    throw Failure{OSAO_ERROR_ARGUMENT, "osao_particles.real must be OSAO_FLOAT64 or OSAO_FLOAT32"};
  v.real = real == OSAO_FLOAT32 ? osao::Real::f32 : osao::Real::f64;
  const size_t element = v.real == osao::Real::f32 ? 4 : 8;
  if (p.count > 0) {
    if (!p.x || !p.y || !p.z)
      throw Failure{OSAO_ERROR_ARGUMENT,
                    "osao_particles: x, y and z must not be NULL when count > 0"};
    if (p.position_stride < element)
      throw Failure{OSAO_ERROR_ARGUMENT,
                    "osao_particles.position_stride (" + std::to_string(p.position_stride) +
                        " bytes) is smaller than one coordinate; AoS x[i][3] of doubles is 24"};
    if ((p.radius && p.radius_stride < element) || (p.scalar && p.scalar_stride < element) ||
        (p.type && p.type_stride < sizeof(int32_t)) || (p.mask && p.mask_stride < 1))
      throw Failure{OSAO_ERROR_ARGUMENT,
                    "osao_particles: a stride is smaller than its element (radius, scalar, type "
                    "or mask)"};
  }
  if (s.appearance.color_by_scalar && !p.scalar && p.count > 0)
    throw Failure{OSAO_ERROR_ARGUMENT,
                  "the deck says `color_by " + s.color_by + "` but osao_particles.scalar is NULL"};
  v.x = p.x, v.y = p.y, v.z = p.z;
  v.position_stride = p.position_stride;
  v.type = p.type, v.type_stride = p.type_stride;
  v.radius = p.radius, v.radius_stride = p.radius_stride;
  v.scalar = p.scalar, v.scalar_stride = p.scalar_stride;
  v.mask = p.mask, v.mask_stride = p.mask_stride;
  return v;
}

osao::Box box_of(const osao_box& b) {
  osao::Box box;
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(b.lo[a]) || !std::isfinite(b.hi[a]) || !(b.hi[a] >= b.lo[a]))
      throw Failure{OSAO_ERROR_ARGUMENT,
                    "osao_box: axis " + std::to_string(a) + " has lo " + std::to_string(b.lo[a]) +
                        " and hi " + std::to_string(b.hi[a]) + "; hi must be >= lo, both finite"};
    box.lo[a] = b.lo[a], box.hi[a] = b.hi[a], box.periodic[a] = b.periodic[a] != 0;
  }
  return box;
}

std::string unallocatable(size_t count) {
  return "cannot allocate memory for " + std::to_string(count) +
         " particles (osao_particles.count); is the count right?";
}

// Writes one image file; returns its size, and in `ms` the milliseconds it took.
size_t write_frame(const osao_context& c, const std::string& name, const osao::FrameImage& image,
                   double& ms) {
  auto t0 = Clock::now();
  osao::ImageWriteOptions options;
  options.depth_channel = c.settings.depth_channel;
  options.ambient_channel = c.settings.ambient_channel;
  const size_t bytes = osao::write_image(name, image, options);
  ms = seconds_since(t0) * 1e3;
  return bytes;
}

// Rank 0: the movie's next frame. An ffmpeg that dies is reported once and the image files go
// on; with `output none` nothing is left to write, so every frame from then on fails (and
// max_failures ends it).
void add_movie_frame(osao_context& c, const osao::FrameImage& image, const std::string& at) {
  if (c.movie->alive()) {
    if (c.movie->add(image)) return;
    if (c.settings.write_images) {
      c.report(OSAO_ERROR_IO, at + c.movie->error() + "; the movie stops, the image files go on");
      return;
    }
  }
  if (!c.settings.write_images) throw std::runtime_error(c.movie->error());
}

// One rendered frame: for each view a picture, a file, a manifest line and a progress line.
// Throws Failure.
void render_frame(osao_context& c, int64_t step, double time, const osao_particles* given,
                  const osao_box* box) {
  static const osao_particles none{};
  const osao_particles& particles = given ? *given : none;
  const std::string at = "step " + std::to_string(step) + ": ";
  // Under MPI every stage ends in an agreement, so a rank that fails never leaves the others
  // waiting in a collective; all of them return the failing rank's status and message.
  osao_status status = OSAO_OK;
  std::string why;
  auto settle = [&] {
    bool ok = status == OSAO_OK;
    if (c.mpi ? !c.mpi->agree(ok, status, why) : !ok) throw Failure{status, at + why};
  };
  osao::ParticleView view;
  osao::Box simulation_box;
  try {
    if (!given) throw Failure{OSAO_ERROR_ARGUMENT, "osao_execute: particles is NULL"};
    view = view_of(particles, c.settings);
    if (box) simulation_box = box_of(*box);
  } catch (const Failure& f) {
    status = f.status, why = f.message;
  }
  settle();
  // While the output directory cannot take a frame, a cheap probe stands in for the costly
  // rendering; frames resume as soon as it succeeds (space freed, directory back or writable).
  if (c.output_blocked) {
    if (c.rank == 0) {
      const fs::path dir = fs::path(c.pattern).parent_path();
      const size_t need =
          c.frame_bytes ? c.frame_bytes : size_t(c.settings.width) * c.settings.height * 4;
      why = osao::output_refuses(dir, need);
      if (!why.empty())
        why = "frame skipped, not rendered: the output directory '" + dir.string() +
              "' cannot take a frame of " + std::to_string(need) + " bytes (" + why +
              "); frames resume when it can";
    }
    status = why.empty() ? OSAO_OK : OSAO_ERROR_IO;
    bool ok = status == OSAO_OK;
    if (c.mpi ? !c.mpi->agree(ok, status, why) : !ok)
      throw Failure{status, at + why, /*rendered=*/false};
    c.output_blocked = false;
    // A directory that vanished and came back lacks the page that plays the stream.
    const fs::path page = fs::path(c.manifest_path).parent_path() / "viewer.html";
    std::error_code ec;
    if (c.rank == 0 && !fs::exists(page, ec)) {
      try {
        osao::write_viewer(page.parent_path());
      } catch (const std::exception&) {
        // the frames matter more than the page; a real problem shows in the next write
      }
    }
    if (c.rank == 0 && c.log) {
      std::fprintf(c.log, "osao: %sthe output directory takes frames again; rendering resumes\n",
                   at.c_str());
      std::fflush(c.log);
    }
  }
  unsigned long long count = particles.count;
  if (c.mpi)
    MPI_Reduce(c.rank == 0 ? MPI_IN_PLACE : &count, &count, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, 0,
               c.comm);
  c.global_count = count;
  bool prepared = false;
  try {
    c.pipeline->prepare(view, box ? &simulation_box : nullptr, c.mpi.get());
    prepared = true;
  } catch (const osao::OtherRankFailed&) {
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
  if (!prepared && status == OSAO_OK && c.mpi) {
    // Another rank failed inside the pipeline: agree on its message.
    osao_status s = OSAO_OK;
    std::string w;
    c.mpi->agree(true, s, w);
    throw Failure{s == OSAO_OK ? OSAO_ERROR_MPI : s, at + w};
  }
  settle();
  // Every rank holds the global counts: each calls its callback, rank 0 writes the line.
  const osao::PackCounts& n = c.pipeline->counts();
  std::string left_out = osao::left_out_message(n, !c.unknown_types_said);
  c.unknown_types_said |= n.unknown_type > 0;
  if (!left_out.empty()) c.say(OSAO_OK, at + left_out);
  // The volume does not depend on the camera: it is paid once, in the first view's line.
  const auto& t = c.pipeline->times();
  double volume_ms = t.pack + t.gpu.volume;
  for (size_t k = 0; k < c.views.size(); ++k, volume_ms = 0) {
    const osao::NamedView& camera = c.views[k];
    osao::FrameImage* image = nullptr;
    try {
      // The pipeline's image is reused view to view; compositing overwrites it on rank 0.
      image = const_cast<osao::FrameImage*>(&c.pipeline->draw(camera.view));
    } catch (const std::exception& e) {
      status = OSAO_ERROR_GL, why = e.what();
    }
    settle();
    double draw_ms = t.gpu.cull + t.gpu.upload + t.gpu.draw + t.gpu.read_back;
    double composite_ms = 0;
    if (c.mpi) {
      c.mpi->composite(*image, c.settings.ambient_channel);
      composite_ms = c.mpi->composite_ms;
    }
    std::string name = osao::output_name(c.pattern, step, camera.name);
    double write_ms = 0;
    bool image_failed = false;  // the image file or its manifest line could not be written
    if (c.rank == 0) {
      try {
        if (c.settings.write_images) {
          image_failed = true;
          const size_t bytes = write_frame(c, name, *image, write_ms);
          // The manifest line, after the rename: a listed frame is always there.
          std::ostringstream line;
          line.precision(9);
          line << "{\"step\":" << step << ",\"time\":" << time;
          if (!camera.name.empty()) line << ",\"view\":\"" << camera.name << '"';
          const osao::PackCounts& n = c.pipeline->counts();  // global: summed over the ranks
          line << ",\"file\":\"" << json_escape(fs::path(name).filename().string())
               << "\",\"particles\":" << c.global_count
               << ",\"skipped\":{\"nonfinite\":" << n.nonfinite << ",\"radius\":" << n.radius
               << ",\"outside\":" << n.outside << "},\"unknown_type\":" << n.unknown_type
               << ",\"ms\":{\"volume\":" << volume_ms << ",\"draw\":" << draw_ms
               << ",\"composite\":" << composite_ms << ",\"write\":" << write_ms << "}}\n";
          try {
            osao::append_line(c.manifest_path, line.str());
          } catch (...) {
            // A frame the manifest does not list is not kept: files and manifest always agree.
            std::error_code ec;
            fs::remove(name, ec);
            throw;
          }
          image_failed = false;
          c.frame_bytes = std::max(c.frame_bytes, bytes);
          c.last_frame = name;
        }
        if (c.movie && k == c.movie_view) add_movie_frame(c, *image, at);
      } catch (const std::exception& e) {
        status = OSAO_ERROR_IO, why = e.what();
      }
    }
    bool ok = status == OSAO_OK;
    if (c.mpi ? !c.mpi->agree(ok, status, why) : !ok) {
      // Every rank is here: an image that rank 0 could not write blocks the output on all of
      // them (one broadcast, on the failure path only).
      int blocked = image_failed;
      if (c.mpi) MPI_Bcast(&blocked, 1, MPI_INT, 0, c.comm);
      if (blocked) {
        c.output_blocked = true;
        why +=
            "; the frame is skipped, and so are the next ones, without rendering, until the "
            "output directory takes a frame again";
      }
      throw Failure{status, at + why};
    }
    if (c.rank != 0 || !c.log) continue;
    std::fprintf(c.log,
                 "osao: step %lld: %zu particles, ms volume %.1f draw %.1f composite %.1f write "
                 "%.1f -> %s\n",
                 (long long)step, (size_t)c.global_count, volume_ms, draw_ms, composite_ms,
                 write_ms, c.settings.write_images ? name.c_str() : c.settings.movie.c_str());
    std::fflush(c.log);
  }
}

}  // namespace

extern "C" {

osao_status osao_initialize(const char* deck_file, const char* deck_text, int fortran_comm,
                            osao_context** context) {
  if (context) *context = nullptr;
  initialize_error.clear();
  if (!context || (!deck_file && !deck_text) || (deck_file && deck_text)) {
    initialize_error =
        "osao_initialize: give a deck file or deck text (exactly one), and a place for the "
        "context";
    return OSAO_ERROR_ARGUMENT;
  }
  auto c = std::make_unique<osao_context>();
  try {
    initialize(*c, deck_file, deck_text, fortran_comm);
  } catch (const Failure& f) {
    // Without a GL context the simulation may still run on, if the deck allows it.
    if (f.status == OSAO_ERROR_GL && c->settings.on_error == osao::ErrorPolicy::warn) {
      c->enabled = false;
      c->report(f.status, f.message + " -- the simulation goes on without images (on_error warn)");
      initialize_error = c->last_error;
      *context = c.release();
      return OSAO_OK;
    }
    initialize_error = f.message;
    if (c->rank == 0) std::fprintf(stderr, "osao: %s\n", f.message.c_str());
    return f.status;
  } catch (const std::exception& e) {
    initialize_error = std::string("internal error: ") + e.what();
    return OSAO_ERROR_INTERNAL;
  }
  *context = c.release();
  return OSAO_OK;
}

osao_status osao_execute(osao_context* c, int64_t step, double time,
                         const osao_particles* particles, const osao_box* box) {
  if (!c) return OSAO_ERROR_ARGUMENT;
  // The schedule first: a step that is not rendered costs this comparison and nothing else.
  if (!c->enabled || step % c->settings.every != 0) return OSAO_SKIPPED;
  auto t0 = Clock::now();
  osao_status status = OSAO_OK;
  bool rendered = true;
  try {
    render_frame(*c, step, time, particles, box);
    ++c->frames;
    c->consecutive_failures = 0;
  } catch (const Failure& f) {
    status = f.status;
    rendered = f.rendered;
    ++c->failures;
    c->report(f.status, f.message);
  } catch (const std::exception& e) {
    status = OSAO_ERROR_INTERNAL;
    ++c->failures;
    c->report(status, std::string("internal error: ") + e.what());
  }
  c->seconds_inside += seconds_since(t0);
  if (status == OSAO_OK) return OSAO_OK;
  if (c->settings.on_error == osao::ErrorPolicy::abort) return status;
  // warn: the frame is skipped and the simulation goes on; a run of failures switches off.
  // Frames skipped unrendered while the output is blocked cost nothing and do not count.
  if (rendered && ++c->consecutive_failures >= c->settings.max_failures) {
    c->enabled = false;
    c->report(status, "rendering switched off after " + std::to_string(c->consecutive_failures) +
                          " failed frames in a row (max_failures); the simulation goes on");
  }
  return OSAO_OK;
}

osao_status osao_finalize(osao_context* c) {
  if (!c) return OSAO_OK;
  osao_status status = OSAO_OK;
  if (c->movie && c->movie->alive() && !c->movie->finish()) {
    status = OSAO_ERROR_IO;
    c->report(status, c->movie->error());
  }
  if (c->rank == 0 && c->log) {
    double wall = seconds_since(c->started);
    std::fprintf(c->log,
                 "osao: %lld frames written, %lld failed; %.2f s in osao, %.1f %% of %.1f s since "
                 "osao_initialize\n",
                 c->frames, c->failures, c->seconds_inside,
                 wall > 0 ? 100 * c->seconds_inside / wall : 0.0, wall);
    std::fflush(c->log);
  }
  delete c;
  return status;
}

const char* osao_last_frame(const osao_context* c) {
  return c ? c->last_frame.c_str() : "";
}

const char* osao_last_error(const osao_context* c) {
  return c ? c->last_error.c_str() : initialize_error.c_str();
}

osao_status osao_set_error_callback(osao_context* c, osao_error_callback callback,
                                    void* user_data) {
  if (!c) return OSAO_ERROR_ARGUMENT;
  c->callback = callback;
  c->user_data = user_data;
  return OSAO_OK;
}

}  // extern "C"
