// osao-imd: draws a running simulation from its IMD stream (LAMMPS fix imd, GROMACS mdrun
// -imdport, NAMD IMD) into an osao stream, through the C API as any simulation would. A thread
// reads the socket all the time and keeps the newest frame, so the simulation never waits for
// a picture: frames that arrive while one is drawn replace each other (counted as dropped).
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>
#include <condition_variable>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "osao/osao.h"
#include "osao/osao_process.h"
#include "osao/osao_query.h"
#include "stream/manifest_name.h"
#include "tools/gro_pdb.h"
#include "tools/imd_client.h"
#include "tools/lammps_data.h"

namespace {

const char* const kUsage =
    "usage: osao-imd HOST:PORT [option...] [keyword value...]\n"
    "  Connects to a running simulation's IMD port and writes an osao stream (frames, manifest,\n"
    "  viewer page) of what it sends, as the run goes. The simulation goes on when osao-imd\n"
    "  stops (Ctrl-C, --frames) and never waits for a picture.\n"
    "  Options:\n"
    "    --topology FILE   LAMMPS data file of the atoms sent (write_data): their types, radii\n"
    "                      (atom style sphere) and the box; or a GROMACS .gro or PDB file: their\n"
    "                      elements as types 1, 2, ... and the box; without it every atom is\n"
    "                      type 1\n"
    "    --wait S          seconds to wait for the simulation to listen and hand-shake\n"
    "                      (default 60; a connection under way gets at least 2, the\n"
    "                      handshake at least 10)\n"
    "    --rate N          the steps between frames (fix imd trate N): where IMD sends no step\n"
    "                      (LAMMPS's version 2), frame k is step k N after the highest step the\n"
    "                      output lists (default 1); a label only, not sent\n"
    "    --frames K        stop after K frames\n"
    "    --all             draw every frame sent: the simulation then waits for osao where it\n"
    "                      draws slower than the simulation sends (default: the newest frame)\n"
    "    --boundary X Y Z  p (periodic) or f per axis, as LAMMPS's boundary (default p p p)\n"
    "  Keywords: as in an osao deck (docs/deck.md), e.g. output imd.*.png size 800 600 view 60 "
    "30\n";

// Signals (SIGINT, SIGTERM, SIGHUP), caught from the start: the first stops after the frame
// being drawn, or the connecting, and leaves the simulation cleanly (DISCONNECT, then the
// stream read until the server closes at its next step, at most 30 s), the stream finished. A
// second stops that wait: the frame on its way is still read to its end, and the stream is
// finished. A third, for a draw or a finish that does not end, exits at once, still telling the
// simulation (a client that vanishes silently leaves LAMMPS's fix imd spinning). Signals within
// half a second of the one before are the same Ctrl-C: `timeout`, srun and mpirun pass one on
// to the child and to its whole process group, so it arrives twice. Only lock-free atomics,
// clock_gettime(), send() and _exit() here: they are safe in a signal handler.
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};    // the first signal
std::atomic<int> g_again{0};     // signals after the first, each more than half a second apart
std::atomic<long> g_last_at{0};  // the last one counted, in tenths of a second
std::atomic<int> g_socket{-1};   // the connection, until leave() has said DISCONNECT
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free &&
              std::atomic<long>::is_always_lock_free);

extern "C" void on_signal(int signal) {
  const int saved_errno = errno;
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  const long tenths = long(now.tv_sec % 100000000) * 10 + now.tv_nsec / 100000000;
  if (!g_stop) {
    g_signal = signal;
    g_last_at = tenths;
    g_stop = true;
  } else if (tenths - g_last_at > 5) {
    g_last_at = tenths;
    if (++g_again >= 2) {
      if (const int fd = g_socket; fd >= 0) {
        const uint32_t disconnect[2] = {0, 0};  // IMD_DISCONNECT, length 0: zero in any byte order
        [[maybe_unused]] const ssize_t n = send(fd, disconnect, sizeof disconnect, MSG_NOSIGNAL);
      }
      _exit(128 + signal);
    }
  }
  errno = saved_errno;
}

void catch_signals() {
  for (int s : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    sigaction(s, nullptr, &old);
    // nohup's SIGHUP stays ignored. SIGINT is caught even where it was ignored (a shell's
    // background job): `kill -INT` is how a script stops osao-imd.
    if (s == SIGHUP && old.sa_handler == SIG_IGN) continue;
    struct sigaction a {};
    a.sa_handler = on_signal;
    a.sa_flags = SA_RESTART;
    sigemptyset(&a.sa_mask);
    sigaction(s, &a, nullptr);
  }
  // The terminal or ssh connection gone (SIGHUP): a line printed to it must not end osao-imd
  // before the stream is finished.
  std::signal(SIGPIPE, SIG_IGN);
}

struct Options {
  std::string address, topology;
  double wait_s = 60;
  long rate = 1, frames = -1;
  bool all = false;  // every frame, the simulation waiting if need be
  int periodic[3] = {1, 1, 1};
  std::vector<std::string> keywords;
};

// The options; an exit status when the arguments are all there is to it (help, a mistake).
int read_options(int argc, char** argv, Options& o) {
  auto value = [&](int& i) -> const char* {
    if (i + 1 >= argc) {
      std::fprintf(stderr, "osao-imd: %s needs a value\n", argv[i]);
      return nullptr;
    }
    return argv[++i];
  };
  auto count = [](const char* s, long& out, long least) {
    char* end = nullptr;
    errno = 0;
    out = std::strtol(s, &end, 10);
    return *end == 0 && end != s && errno == 0 && out >= least && out <= 1000000000;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = nullptr;
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--topology") {
      if (!(v = value(i))) return 2;
      o.topology = v;
    } else if (a == "--wait") {
      if (!(v = value(i))) return 2;
      char* end = nullptr;
      o.wait_s = std::strtod(v, &end);
      if (*end || end == v || !(o.wait_s >= 0 && o.wait_s < 1e7)) {
        std::fprintf(stderr, "osao-imd: --wait %s: give seconds, 0 or more\n", v);
        return 2;
      }
    } else if (a == "--rate" || a == "--frames") {
      if (!(v = value(i))) return 2;
      if (!count(v, a == "--rate" ? o.rate : o.frames, 1)) {
        std::fprintf(stderr, "osao-imd: %s %s: give a whole number from 1 to 1000000000\n",
                     a.c_str(), v);
        return 2;
      }
    } else if (a == "--all") {
      o.all = true;
    } else if (a == "--boundary") {
      for (int k = 0; k < 3; ++k) {
        if (!(v = value(i))) return 2;
        const std::string b = v;
        if (b != "p" && b != "f" && b != "s" && b != "m") {
          std::fprintf(stderr, "osao-imd: --boundary takes p, f, s or m per axis, not '%s'\n", v);
          return 2;
        }
        o.periodic[k] = b == "p";
      }
    } else if (o.address.empty() && o.keywords.empty() && a.rfind("--", 0) != 0) {
      o.address = a;
    } else if (a.rfind("--", 0) == 0) {
      std::fprintf(stderr, "osao-imd: unknown option %s (see osao-imd --help)\n", a.c_str());
      return 2;
    } else {
      o.keywords.push_back(a);
    }
  }
  if (o.address.empty()) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  return -1;
}

// The keywords as deck text: a value with spaces or a '#' is quoted, as a deck would have it.
// Every frame the simulation sends is a frame to draw unless the keywords say otherwise.
bool deck_text(const std::vector<std::string>& keywords, std::string& text) {
  text = "every 1\n";
  for (const std::string& k : keywords) {
    if (k.find('"') != std::string::npos || k.find('\n') != std::string::npos) {
      std::fprintf(stderr, "osao-imd: a value may not hold a '\"' or a line break: %s\n",
                   k.c_str());
      return false;
    }
    const bool quote = k.empty() || k.find_first_of(" \t#&") != std::string::npos;
    text += (quote ? "\"" + k + "\"" : k) + " ";
  }
  text += "\n";
  return true;
}

// The newest frame the reader has taken off the socket, handed to the drawing loop.
struct Latest {
  std::mutex lock;
  std::condition_variable changed;
  osao::imd::Frame frame;
  bool fresh = false, ended = false;
  bool stopping = false;  // the drawing loop is done: nothing waits for a frame any more
  std::string error;
  size_t received = 0, dropped = 0;
};

// `all`: a frame waits until the last one is taken (and so does the socket, and the simulation).
void read_frames(osao::imd::Client& client, Latest& latest, bool all) {
  osao::imd::Frame incoming;
  try {
    while (client.next(incoming)) {
      std::unique_lock<std::mutex> hold(latest.lock);
      if (all) latest.changed.wait(hold, [&] { return !latest.fresh || latest.stopping; });
      latest.dropped += latest.fresh;
      std::swap(incoming, latest.frame);
      latest.fresh = true;
      ++latest.received;
      latest.changed.notify_all();
    }
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> hold(latest.lock);
    // Once the drawing loop is done, the stream is cut on purpose: no error.
    if (!latest.stopping) latest.error = e.what();
  }
  std::lock_guard<std::mutex> hold(latest.lock);
  latest.ended = true;
  latest.changed.notify_all();
}

// The highest step the manifest of the output `pattern` lists; false if it lists none.
bool highest_listed_step(const std::string& pattern, int64_t& highest) {
  if (pattern == "none") return false;
  const std::filesystem::path manifest =
      std::filesystem::path(pattern).parent_path() / osao::manifest_name(pattern);
  std::ifstream in(manifest);
  bool any = false;
  long long step = 0;
  for (std::string line; std::getline(in, line);) {
    if (!osao::manifest_line_step(line, step)) continue;
    highest = any ? std::max<int64_t>(highest, step) : step;
    any = true;
  }
  return any;
}

// The step of each frame: the server's where it sends one (version 3's TIME; GROMACS's and
// NAMD's ENERGIES before the coordinates, taken where it is past the last frame's: a server
// that sends them after the coordinates gives the step before), else counted by --rate over
// the frames received from the last known step. The first of those counts on from the highest
// step the stream's manifest lists: a second session into the same output must not replace the
// first one's frames, as k x --rate from 0 would.
class Steps {
 public:
  Steps(long rate, osao_context* ctx) : rate_(rate), ctx_(ctx) {}

  int64_t of(const osao::imd::Frame& f, size_t index) {
    int64_t step;
    if (f.has_time || (f.has_step && (!any_ || f.step > last_step_))) {
      step = f.step;
    } else {
      if (!any_ && highest_listed_step(osao_setting_output(ctx_), last_step_))
        std::printf(
            "osao-imd: the stream lists steps up to %lld already: the frames, which IMD "
            "version 2 does not number, are numbered on from there\n",
            (long long)last_step_);
      step = last_step_ + (int64_t(index) - last_index_) * rate_;
    }
    any_ = true;
    last_step_ = step, last_index_ = int64_t(index);
    return step;
  }

 private:
  const long rate_;
  osao_context* const ctx_;
  bool any_ = false;  // a frame had its step
  int64_t last_step_ = 0, last_index_ = -1;
};

class Drawing {
 public:
  Drawing(const Options& o, const osao::LammpsData* topology, osao_context* ctx)
      : options_(o), topology_(topology), ctx_(ctx), steps_(o.rate, ctx) {}

  // Draws one frame, the `index`th received; false when the run should stop (an error the
  // policy does not skip).
  bool draw(const osao::imd::Frame& f, size_t index) {
    const size_t n = f.coords.size() / 3;
    // Client::expect_atoms refuses the frames of another count from when the topology is read;
    // those that came while it was read are refused here.
    if (topology_ && n != topology_->type.size()) {
      std::fprintf(stderr,
                   "osao-imd: the IMD server sent coordinates of %zu atoms, the topology has %zu: "
                   "give a topology of the atoms IMD sends (fix imd's group)\n",
                   n, topology_->type.size());
      return false;
    }
    osao_particles p = {};
    p.count = n;
    p.real = OSAO_FLOAT32;
    p.x = f.coords.data(), p.y = f.coords.data() + 1, p.z = f.coords.data() + 2;
    p.position_stride = 3 * sizeof(float);
    if (topology_) {
      p.type = topology_->type.data(), p.type_stride = sizeof(int32_t);
      if (!topology_->radius.empty())
        p.radius = topology_->radius.data(), p.radius_stride = sizeof(double);
    }
    osao_box box = {};
    const bool has_box = set_box(f, box);
    const int64_t step = steps_.of(f, index);
    const osao_status s =
        osao_execute(ctx_, step, f.has_time ? f.time : 0.0, &p, has_box ? &box : nullptr);
    if (s == OSAO_OK || s == OSAO_SKIPPED) return true;
    std::fprintf(stderr, "osao-imd: step %lld: %s\n", (long long)step, osao_last_error(ctx_));
    return false;
  }

 private:
  // The box: IMD version 3's cell, else the topology's. Version 3 sends the cell's edges, not
  // where it lies: it keeps the topology's centre (a barostat scales a box about its centre),
  // else it is centred on the atoms' bounds (LAMMPS's boxes often span -L/2..L/2: placed at
  // 0..L, half the atoms would lie outside).
  bool set_box(const osao::imd::Frame& f, osao_box& box) const {
    for (int a = 0; a < 3; ++a) box.periodic[a] = options_.periodic[a];
    if (f.has_box) {
      const auto& e = f.box;  // edge vectors a, b, c as LAMMPS's h: a along x, b in the xy plane
      double centre[3];
      if (topology_ && topology_->has_box) {
        const auto &lo = topology_->lo, &hi = topology_->hi, &tilt = topology_->tilt;
        centre[0] = lo[0] + (hi[0] - lo[0] + tilt[0] + tilt[1]) / 2;
        centre[1] = lo[1] + (hi[1] - lo[1] + tilt[2]) / 2;
        centre[2] = lo[2] + (hi[2] - lo[2]) / 2;
      } else {
        atoms_centre(f.coords, centre);
      }
      for (int a = 0; a < 3; ++a) box.lo[a] = centre[a] - (e[a] + e[3 + a] + e[6 + a]) / 2;
      box.hi[0] = box.lo[0] + e[0], box.hi[1] = box.lo[1] + e[4], box.hi[2] = box.lo[2] + e[8];
      box.tilt[0] = e[3], box.tilt[1] = e[6], box.tilt[2] = e[7];
      return e[0] > 0 && e[4] > 0 && e[8] > 0;
    }
    if (!topology_ || !topology_->has_box) return false;
    for (int a = 0; a < 3; ++a) {
      box.lo[a] = topology_->lo[a], box.hi[a] = topology_->hi[a];
      box.tilt[a] = topology_->tilt[a];
    }
    return true;
  }

  // The centre of the bounds of the atoms' finite coordinates; the origin if none is.
  static void atoms_centre(const std::vector<float>& xyz, double centre[3]) {
    for (int a = 0; a < 3; ++a) {
      float lo = std::numeric_limits<float>::infinity(), hi = -lo;
      for (size_t i = a; i < xyz.size(); i += 3)
        if (std::isfinite(xyz[i])) lo = std::min(lo, xyz[i]), hi = std::max(hi, xyz[i]);
      centre[a] = lo <= hi ? (double(lo) + double(hi)) / 2 : 0;
    }
  }

  const Options& options_;
  const osao::LammpsData* topology_;
  osao_context* ctx_;
  Steps steps_;
};

// The context, finalized on every way out.
struct Context {
  osao_context* ctx = nullptr;
  ~Context() {
    if (ctx) osao_finalize(ctx);
  }
  osao_status finalize() { return osao_finalize(std::exchange(ctx, nullptr)); }
};

// The frames, drawn as they come until the stream ends, K are drawn, Ctrl-C or a frame fails.
bool draw_frames(const Options& o, Latest& latest, Drawing& drawing, size_t& drawn) {
  osao::imd::Frame frame;
  bool ok = true;
  while (ok && !g_stop && (o.frames < 0 || long(drawn) < o.frames)) {
    std::unique_lock<std::mutex> hold(latest.lock);
    // A bounded wait, so that Ctrl-C is seen while the simulation sends nothing.
    latest.changed.wait_for(hold, std::chrono::milliseconds(200),
                            [&] { return latest.fresh || latest.ended; });
    if (!latest.fresh) {
      if (latest.ended) break;
      continue;
    }
    std::swap(frame, latest.frame);
    latest.fresh = false;
    const size_t index = latest.received - 1;
    hold.unlock();
    latest.changed.notify_all();  // --all: the reader may take the next
    ok = drawing.draw(frame, index);
    drawn += ok;
  }
  return ok;
}

// Leaves the simulation: DISCONNECT, then the stream read to its end (the server closes when it
// has read DISCONNECT, at its next step), at most kLeaveSeconds; after a second signal, only
// until the frame on its way has come.
void leave(osao::imd::Client& client, Latest& latest, std::thread& reader) {
  constexpr double kLeaveSeconds = 30;
  std::unique_lock<std::mutex> hold(latest.lock);
  latest.stopping = true;
  latest.changed.notify_all();
  hold.unlock();
  client.disconnect();  // the simulation goes on without us
  g_socket = -1;        // told: the handler's DISCONNECT is for a client that has not said it
  const auto t0 = std::chrono::steady_clock::now();
  bool told = false, cut = false;
  hold.lock();
  while (!latest.ended) {
    const double waited =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (waited >= kLeaveSeconds) {
      client.stop_reading();
      break;
    }
    if (g_stop && !told) {
      std::printf(
          "osao-imd: waiting for the simulation's next step to leave cleanly (at most 30 s; "
          "again to stop waiting)\n");
      std::fflush(stdout);
      told = true;
    }
    // A second signal: no wait for the next step, but for a second after DISCONNECT, which a
    // server may cross with the frame of a step it began before DISCONNECT came; a frame that
    // has begun to come is read to its end (Client::stop_between_frames).
    if (g_again >= 1 && !cut && waited >= 1) {
      std::printf("osao-imd: leaving without waiting for the simulation's next step\n");
      std::fflush(stdout);
      client.stop_between_frames();
      cut = true;
    }
    latest.changed.wait_for(hold, std::chrono::milliseconds(100));
  }
  hold.unlock();
  reader.join();
}

int run(const Options& o) {
  std::string text, host;
  int port = 0;
  if (!deck_text(o.keywords, text)) return 2;
  osao::imd::Client::parse_address(o.address, host, port);
  Context context;
  if (osao_initialize(nullptr, text.c_str(), OSAO_NO_MPI, &context.ctx) != OSAO_OK) {
    std::fprintf(stderr, "osao-imd: %s\n", osao_last_error(nullptr));
    return 2;
  }
  std::unique_ptr<osao::imd::Client> connected;
  try {
    connected = std::make_unique<osao::imd::Client>(host, port, o.wait_s, &g_stop);
  } catch (const osao::imd::Stopped& e) {
    context.finalize();  // the stream's files taken back: it has no frame
    std::fprintf(stderr, "osao-imd: %s\n", e.what());
    return 128 + g_signal;
  }
  osao::imd::Client& client = *connected;
  g_socket = client.socket();
  const osao::imd::Session& session = client.session();
  std::printf("osao-imd: connected to %s (IMD version %d)\n", o.address.c_str(), session.version);
  std::fflush(stdout);

  // From the go on, the simulation sends: the socket is read from now, and every way out goes
  // through leave(), which reads it to its end. A socket left unread fills and holds the
  // simulation up in its write; one closed on unread data resets, which in LAMMPS's unguarded
  // writes is SIGPIPE.
  Latest latest;
  std::thread reader(read_frames, std::ref(client), std::ref(latest), o.all);
  osao::LammpsData topology;
  size_t drawn = 0;
  bool ok = false;
  try {
    // Read once the simulation listens: a run that writes its topology (write_data) before it
    // opens its IMD port can be started together with osao-imd.
    if (!o.topology.empty()) {
      std::vector<std::string> elements;
      topology = osao::read_topology_file(o.topology, &elements);
      for (size_t t = 0; t < elements.size(); ++t)  // `element O H ...` draws them as elements
        std::printf("osao-imd: type %zu is %s\n", t + 1, elements[t].c_str());
      std::fflush(stdout);
      client.expect_atoms(int32_t(std::min<size_t>(topology.id.size(), osao::imd::kMaxAtoms)));
    }
    Drawing drawing(o, o.topology.empty() ? nullptr : &topology, context.ctx);
    ok = draw_frames(o, latest, drawing, drawn);
  } catch (...) {
    leave(client, latest, reader);  // never a joinable thread left to terminate the process
    throw;
  }
  leave(client, latest, reader);
  const osao_status finished = context.finalize();
  std::printf("osao-imd: %zu frame%s drawn, %zu received, %zu dropped while drawing\n", drawn,
              drawn == 1 ? "" : "s", latest.received, latest.dropped);
  if (!latest.error.empty() && !g_stop) {
    std::fprintf(stderr, "osao-imd: %s\n", latest.error.c_str());
    return 1;
  }
  return ok && finished == OSAO_OK ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  osao_restart_with_huge_pages(argv);  // osao/osao_process.h says why
  catch_signals();  // before the output's lock and the movie are made: a stop finishes them
  Options o;
  const int done = read_options(argc, argv, o);
  if (done >= 0) return done;
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "osao-imd: %s\n", e.what());
    return 1;
  }
}
