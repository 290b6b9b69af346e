// The C API (include/osao/osao.h and osao_query.h): checks the arguments, turns the caller's arrays
// into the library's views, catches every exception and maps it to a status. The run is in run.cpp.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include "huge_pages.h"
#include "osao/osao.h"
#include "osao/osao_process.h"
#include "osao/osao_query.h"
#include "run.h"

struct osao_context {
  explicit osao_context(std::unique_ptr<osao::Ranks> ranks) : run(std::move(ranks)) {}
  osao::Run run;
  std::thread::id thread = std::this_thread::get_id();  // where its GL context is current
  const float* opacity = nullptr;                       // osao_set_opacity's
  size_t opacity_stride = sizeof(float);
  pid_t process = getpid();   // its threads and GL context are this process's, not a fork's
  std::atomic<int> calls{0};  // execute, flush, finalize in progress (a callback's re-entry)
};

namespace {

// osao_last_error(NULL), per thread (there is no context to hold it): why osao_initialize
// failed, or why a call was given no context. `initialize_failure`: the last failed
// osao_initialize's message, kept for the calls given the NULL context it left.
thread_local std::string initialize_error;
thread_local std::string initialize_failure;

using osao::Failure;

// OSAO_ERROR_ARGUMENT for a call (`call`, its name) that must not run now, else OSAO_OK: in a
// child of fork() (the context's worker threads and GL context are the parent's: its queue would
// wait for a writer that is not there), or while another call on the context is in progress
// (from its error or log callback, which would draw into the frame being drawn or free the
// context under it). Refused, nothing done, said in the last error; the fork's also through the
// callback (the re-entry's came from there).
osao_status refused(osao_context* c, const char* call) {
  const bool forked = getpid() != c->process;
  if (!forked && c->calls.load() == 0) return OSAO_OK;
  const std::string message =
      std::string(call) +
      (forked ? ": called in a child process of the one that initialized the context (fork): its "
                "OpenGL context and threads stay in the parent; call osao in the parent (the "
                "child leaves the context alone: osao_finalize there frees nothing)"
              : ": called while another osao call on this context is in progress (from its error "
                "or log callback, or another thread): the callbacks must not call osao_execute, "
                "osao_flush or osao_finalize; refused, nothing done");
  if (forked)
    c->run.report_now(OSAO_ERROR_ARGUMENT, message);
  else
    c->run.refuse_quietly(message);
  return OSAO_ERROR_ARGUMENT;
}

// Marks a call on the context in progress while it lives.
struct InProgress {
  explicit InProgress(osao_context* c) : c_(c) { ++c_->calls; }
  ~InProgress() { --c_->calls; }
  InProgress(const InProgress&) = delete;
  InProgress& operator=(const InProgress&) = delete;
  osao_context* c_;
};

osao::ParticleView view_of(const osao_particles& p) {
  osao::ParticleView v;
  // Read as an integer: loading a value outside the enum through the enum type is undefined.
  std::underlying_type_t<osao_real> real;
  std::memcpy(&real, &p.real, sizeof real);
  if (real != OSAO_FLOAT64 && real != OSAO_FLOAT32)
    throw Failure{OSAO_ERROR_ARGUMENT, "osao_particles.real must be OSAO_FLOAT64 or OSAO_FLOAT32"};
  v.count = p.count;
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
    if ((p.shape && p.shape_stride < 3 * element) ||
        (p.orientation && p.orientation_stride < 4 * element))
      throw Failure{OSAO_ERROR_ARGUMENT,
                    "osao_particles: shape_stride must hold 3 semi-axes and orientation_stride 4 "
                    "quaternion components (24 and 32 bytes for packed doubles)"};
    if (p.orientation && !p.shape)
      throw Failure{OSAO_ERROR_ARGUMENT,
                    "osao_particles: orientation is given without shape; ellipsoids need both "
                    "(shape alone: axes along x, y and z)"};
  }
  v.x = p.x, v.y = p.y, v.z = p.z;
  v.position_stride = p.position_stride;
  v.type = p.type, v.type_stride = p.type_stride;
  v.radius = p.radius, v.radius_stride = p.radius_stride;
  v.scalar = p.scalar, v.scalar_stride = p.scalar_stride;
  v.mask = p.mask, v.mask_stride = p.mask_stride;
  v.shape = p.shape, v.shape_stride = p.shape_stride;
  v.orientation = p.orientation, v.orientation_stride = p.orientation_stride;
  return v;
}

// A count that no array holds (a negative int converted to size_t: 2^64 - 1): some given
// array's last element would lie past the end of the address space. Refused before anything
// reads the arrays (osao samples them across the whole count). Bonds' ghosts add to the count
// of the arrays that cover them (osao.h: positions, types, radii, mask, opacity).
void check_reach(const osao::ParticleView& v) {
  const size_t count = v.count + v.bonds.ghost_count;
  if (count == 0 || count < v.count) {
    if (count < v.count)
      throw Failure{OSAO_ERROR_ARGUMENT, "osao_particles.count (" + std::to_string(v.count) +
                                             ") and osao_bonds.ghost_count overflow size_t; is "
                                             "the count right?"};
    return;
  }
  // No 64-bit system maps user memory at or beyond 2^57 (x86-64: 2^47, 2^56 with 5 levels).
  const uint64_t end = sizeof(void*) >= 8 ? uint64_t(1) << 57 : uint64_t(UINTPTR_MAX) + 1;
  const size_t element = v.real == osao::Real::f32 ? 4 : 8;
  const auto check = [&](const char* name, const void* base, size_t stride, size_t bytes,
                         size_t n) {
    if (!base || stride == 0 || n == 0) return;
    const uint64_t at = reinterpret_cast<uintptr_t>(base);
    const uint64_t room = at < end ? end - at : 0;
    if (bytes <= room && uint64_t(n - 1) <= (room - bytes) / stride) return;
    throw Failure{OSAO_ERROR_ARGUMENT, "osao_particles.count (" + std::to_string(v.count) +
                                           ") is more particles than memory holds: its " + name +
                                           " array, " + std::to_string(stride) +
                                           " bytes apart, would reach past the end of the "
                                           "address space (a negative count converted to "
                                           "size_t?); is the count right?"};
  };
  check("x", v.x, v.position_stride, element, count);
  check("y", v.y, v.position_stride, element, count);
  check("z", v.z, v.position_stride, element, count);
  check("type", v.type, v.type_stride, sizeof(int32_t), count);
  check("radius", v.radius, v.radius_stride, element, count);
  check("scalar", v.scalar, v.scalar_stride, element, v.count);
  check("mask", v.mask, v.mask_stride, 1, count);
  check("shape", v.shape, v.shape_stride, 3 * element, v.count);
  check("orientation", v.orientation, v.orientation_stride, 4 * element, v.count);
  check("opacity", v.opacity, v.opacity_stride, sizeof(float), count);
}

// The bonds, checked as view_of checks the particles (their indices are checked per frame).
osao::BondView bonds_of(const osao_bonds& b) {
  if (b.count > 0 && !b.atoms)
    throw Failure{OSAO_ERROR_ARGUMENT, "osao_bonds: atoms must not be NULL when count > 0"};
  if (b.count > 0 && b.stride < 2 * sizeof(int32_t))
    throw Failure{OSAO_ERROR_ARGUMENT,
                  "osao_bonds.stride (" + std::to_string(b.stride) +
                      " bytes) is smaller than a pair of int32_t; int32_t pairs[count][2] is 8"};
  if (b.type && b.type_stride < sizeof(int32_t))
    throw Failure{OSAO_ERROR_ARGUMENT, "osao_bonds.type_stride is smaller than an int32_t"};
  // Counts no array can hold: the indices are int32_t, and 2^40 pairs are 8 TB.
  if (b.ghost_count > size_t(INT32_MAX))
    throw Failure{OSAO_ERROR_ARGUMENT, "osao_bonds.ghost_count (" + std::to_string(b.ghost_count) +
                                           ") is past what int32_t indices reach; is it right?"};
  if (b.count > (size_t(1) << 40))
    throw Failure{OSAO_ERROR_ARGUMENT, "osao_bonds.count (" + std::to_string(b.count) +
                                           ") is more bonds than an array holds; is it right?"};
  osao::BondView v;
  v.count = b.count, v.ghost_count = b.ghost_count;
  v.atoms = b.atoms, v.stride = b.stride;
  v.type = b.type, v.type_stride = b.type_stride;
  return v;
}

// Boxes at or beyond this are refused, as particles there are left out (render/particles.cpp).
constexpr double kHugeBox = 1e30;

osao::Box box_of(const osao_box& b) {
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(b.lo[a]) || !std::isfinite(b.hi[a]) || !(b.hi[a] >= b.lo[a]))
      throw Failure{OSAO_ERROR_ARGUMENT,
                    "osao_box: axis " + std::to_string(a) + " has lo " + std::to_string(b.lo[a]) +
                        " and hi " + std::to_string(b.hi[a]) + "; hi must be >= lo, both finite"};
    if (!std::isfinite(b.tilt[a]))
      throw Failure{OSAO_ERROR_ARGUMENT, "osao_box: tilt[" + std::to_string(a) + "] is " +
                                             std::to_string(b.tilt[a]) +
                                             "; the tilt factors xy xz yz must be finite"};
    // As for coordinates (a particle at 1e30 or beyond is left out): sizes past it overflow
    // the volume's and the camera's arithmetic.
    if (std::fabs(b.lo[a]) >= kHugeBox || std::fabs(b.hi[a]) >= kHugeBox ||
        std::fabs(b.tilt[a]) >= kHugeBox)
      throw Failure{OSAO_ERROR_ARGUMENT, "osao_box: axis " + std::to_string(a) + " has lo " +
                                             std::to_string(b.lo[a]) + ", hi " +
                                             std::to_string(b.hi[a]) + " or tilt " +
                                             std::to_string(b.tilt[a]) + " at or beyond 1e30"};
  }
  // A tilt of more than kMaxTilt edges cannot be drawn (osao::tilt_refused), told here by the
  // cell's own edges, which its bounds lose to rounding; one of a few edges is drawn and said
  // (large_tilt).
  const double edge[3] = {b.hi[0] - b.lo[0], b.hi[0] - b.lo[0], b.hi[1] - b.lo[1]};
  const char* tilt_name[3] = {"xy", "xz", "yz"};
  auto number = [](double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", v);
    return std::string(text);
  };
  for (int a = 0; a < 3; ++a)
    if (b.tilt[a] != 0 && !(std::fabs(b.tilt[a]) <= osao::kMaxTilt * edge[a]))
      throw Failure{OSAO_ERROR_ARGUMENT,
                    std::string("osao_box: tilt ") + tilt_name[a] + " " + number(b.tilt[a]) +
                        " is more than " + number(osao::kMaxTilt) + " times its cell's edge (" +
                        number(edge[a]) +
                        "); pass the tilt reduced by whole edges (the same lattice, as LAMMPS "
                        "flips it)"};
  // A box that is a point (a caller's box not yet set) would frame the picture on nothing: a few
  // spheres filling it. One flat axis is a 2-D run's (fix osao hands its z so).
  if (b.lo[0] == b.hi[0] && b.lo[1] == b.hi[1] && b.lo[2] == b.hi[2])
    throw Failure{OSAO_ERROR_ARGUMENT,
                  "osao_box: lo == hi on every axis, a box of no size; pass the simulation's "
                  "box, or none (NULL) to frame the particles by their own bounds"};
  // Inside: the cell's bounds and its tilt (the box itself when orthogonal).
  osao::Box box = osao::Box::cell({b.lo[0], b.lo[1], b.lo[2]}, {b.hi[0], b.hi[1], b.hi[2]},
                                  {b.tilt[0], b.tilt[1], b.tilt[2]});
  for (int a = 0; a < 3; ++a) box.periodic[a] = b.periodic[a] != 0;
  return box;
}

// In a catch block: the failed osao_initialize's status, its message kept for osao_last_error.
osao_status initialize_failed() {
  osao_status status = OSAO_ERROR_INTERNAL;
  try {
    throw;
  } catch (const Failure& f) {
    initialize_error = f.message;
    status = f.status;
  } catch (const std::exception& e) {
    initialize_error = std::string("internal error: ") + e.what();
  } catch (...) {
    initialize_error = "internal error: an unknown exception";
  }
  initialize_failure = initialize_error;
  return status;
}

// OSAO_ERROR_ARGUMENT for `call` given a NULL context, said in osao_last_error(NULL): most
// often the context of an osao_initialize that failed, whose reason it repeats.
osao_status no_context(const char* call) {
  initialize_error = std::string(call) + ": the context is NULL: " +
                     (initialize_failure.empty()
                          ? "call osao_initialize first and pass the context it gives"
                          : "osao_initialize failed (" + initialize_failure +
                                "), and its context is NULL; mend that and initialize again");
  return OSAO_ERROR_ARGUMENT;
}

// The contexts on MPI, in the order they were made: the same on every rank, as initialize and
// finalize are collective. MPI_Finalize deletes MPI_COMM_SELF's attributes first, while MPI still
// works (MPI 3.1, 8.7.1); the delete callback of one attribute there ends each open run, so that
// a caller who finalizes MPI first loses no frame: LAMMPS's error->all does (Debian's LAMMPS in
// Error::all, later ones in main after the throw), and so does a C++ Context destroyed after it.
// The attribute is there only while a context is open: a plugin's libosao may be unloaded
// before MPI_Finalize (LAMMPS dlcloses its plugins), and MPI must not call into it then.
std::mutex mpi_runs_lock;
std::vector<osao_context*> mpi_runs;
int mpi_runs_key = MPI_KEYVAL_INVALID;

int end_runs_at_mpi_finalize(MPI_Comm, int key, void*, void*) {
  // Held throughout: an osao_finalize in another thread waits in unwatch_mpi_finalize rather
  // than free a context ended here (nothing in the loop takes the lock).
  const std::lock_guard<std::mutex> lock(mpi_runs_lock);
  if (key != mpi_runs_key) return MPI_SUCCESS;  // taken back by unwatch_mpi_finalize
  mpi_runs_key = MPI_KEYVAL_INVALID;            // MPI deletes it now
  for (osao_context* c : mpi_runs)
    c->run.end_at_mpi_finalize(std::this_thread::get_id() == c->thread);
  mpi_runs.clear();
  return MPI_SUCCESS;
}

void watch_mpi_finalize(osao_context* c) {
  const std::lock_guard<std::mutex> lock(mpi_runs_lock);
  // One attribute for every context of the process, set with the first.
  if (mpi_runs.empty() && mpi_runs_key == MPI_KEYVAL_INVALID &&
      MPI_Comm_create_keyval(MPI_COMM_NULL_COPY_FN, end_runs_at_mpi_finalize, &mpi_runs_key,
                             nullptr) == MPI_SUCCESS &&
      MPI_Comm_set_attr(MPI_COMM_SELF, mpi_runs_key, nullptr) != MPI_SUCCESS)
    MPI_Comm_free_keyval(&mpi_runs_key);
  mpi_runs.push_back(c);
}

void unwatch_mpi_finalize(osao_context* c) {
  std::unique_lock<std::mutex> lock(mpi_runs_lock);
  mpi_runs.erase(std::remove(mpi_runs.begin(), mpi_runs.end(), c), mpi_runs.end());
  int finalized = 1;
  MPI_Finalized(&finalized);
  if (!mpi_runs.empty() || mpi_runs_key == MPI_KEYVAL_INVALID || finalized) return;
  int key = std::exchange(mpi_runs_key, MPI_KEYVAL_INVALID);
  lock.unlock();  // deleting the attribute calls end_runs_at_mpi_finalize, which takes the lock
  MPI_Comm_delete_attr(MPI_COMM_SELF, key);
  MPI_Comm_free_keyval(&key);
}

// Every context not yet finalized. A C host that returns from main or calls exit() without
// osao_finalize left its finished movie hidden as a temporary and the stream's lock behind; at
// the process's exit each one without MPI is ended as osao_finalize would (frames in flight
// written, movie and manifest finished, lock taken back), from the thread that owns its GL
// context. The handler is registered after the first context has been made, so that it runs
// before Mesa's own exit handlers (registered as that context was made) stop its threads. No
// signal handler is installed: a host's signals are its own.
std::mutex open_runs_lock;
std::vector<osao_context*> open_runs;

void end_runs_at_exit() {
  const std::lock_guard<std::mutex> lock(open_runs_lock);
  for (osao_context* c : open_runs)
    if (c->process == getpid() && c->thread == std::this_thread::get_id() && c->calls.load() == 0 &&
        !c->run.on_mpi())
      c->run.end_at_exit();
  open_runs.clear();
}

void watch_exit(osao_context* c) {
  static std::once_flag registered;
  std::call_once(registered, [] { std::atexit(end_runs_at_exit); });
  const std::lock_guard<std::mutex> lock(open_runs_lock);
  open_runs.push_back(c);
}

void unwatch_exit(osao_context* c) {
  const std::lock_guard<std::mutex> lock(open_runs_lock);
  open_runs.erase(std::remove(open_runs.begin(), open_runs.end(), c), open_runs.end());
}

// The ranks of `fortran_comm` (OSAO_NO_MPI: one process, no MPI call).
std::unique_ptr<osao::Ranks> ranks_of(int fortran_comm) {
  if (fortran_comm == OSAO_NO_MPI) return std::make_unique<osao::Ranks>();
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (!initialized)
    throw Failure{OSAO_ERROR_MPI,
                  "MPI is not initialized: call MPI_Init before osao_initialize, or pass "
                  "OSAO_NO_MPI"};
  return std::make_unique<osao::Ranks>(MPI_Comm_f2c(fortran_comm));
}

}  // namespace

namespace osao {

// osao_initialize with the given ranks (tests pass a double that fails on purpose).
osao_status initialize_with(std::unique_ptr<Ranks> ranks, const char* deck_file,
                            const char* deck_text, osao_context** context) {
  if (context) *context = nullptr;
  initialize_error.clear();
  try {
    auto c = std::make_unique<osao_context>(std::move(ranks));
    const osao_status status = c->run.initialize(deck_file, deck_text, context != nullptr);
    initialize_error = c->run.last_error();
    initialize_failure = status == OSAO_OK ? "" : initialize_error;
    if (status != OSAO_OK) return status;
    if (c->run.on_mpi()) watch_mpi_finalize(c.get());
    watch_exit(c.get());
    *context = c.release();
    return OSAO_OK;
  } catch (...) {
    return initialize_failed();
  }
}

}  // namespace osao

extern "C" {

osao_status osao_initialize(const char* deck_file, const char* deck_text, int fortran_comm,
                            osao_context** context) {
  try {
    return osao::initialize_with(ranks_of(fortran_comm), deck_file, deck_text, context);
  } catch (...) {
    if (context) *context = nullptr;
    return initialize_failed();
  }
}

osao_status osao_execute(osao_context* c, int64_t step, double time,
                         const osao_particles* particles, const osao_box* box) {
  return osao_execute_bonded(c, step, time, particles, nullptr, box);
}

osao_status osao_execute_bonded(osao_context* c, int64_t step, double time,
                                const osao_particles* particles, const osao_bonds* bonds,
                                const osao_box* box) {
  if (!c) return no_context("osao_execute");
  // The schedule first: a step that is not rendered costs this comparison and nothing else
  // (a negative one goes on, to be refused whatever `every` says).
  if (!c->run.due(step) && step >= 0) return OSAO_SKIPPED;
  if (const osao_status refusal = refused(c, "osao_execute")) return refusal;
  const InProgress in_progress(c);
  try {
    Failure argument{OSAO_OK, ""};
    osao::ParticleView view;
    osao::Box simulation_box;
    try {
      if (!particles) throw Failure{OSAO_ERROR_ARGUMENT, "osao_execute: particles is NULL"};
      if (step < 0)  // it would name a file a.-000000001.png
        throw Failure{OSAO_ERROR_ARGUMENT, "osao_execute: step " + std::to_string(step) +
                                               " is negative: frames are numbered by the "
                                               "simulation's step, 0 or more"};
      view = view_of(*particles);
      view.opacity = c->opacity, view.opacity_stride = c->opacity_stride;
      if (bonds) view.bonds = bonds_of(*bonds);
      check_reach(view);
      if (box) simulation_box = box_of(*box);
    } catch (const Failure& f) {
      argument = f;
    }
    return c->run.execute(step, time, view, box ? &simulation_box : nullptr, argument);
  } catch (...) {
    return OSAO_ERROR_INTERNAL;  // the run reports its own; this is a bug outside it
  }
}

osao_status osao_execute_refused(osao_context* c, int64_t step, const char* why) {
  if (!c) return no_context("osao_execute");
  if (!c->run.due(step) && step >= 0) return OSAO_SKIPPED;
  if (const osao_status refusal = refused(c, "osao_execute")) return refusal;
  const InProgress in_progress(c);
  try {
    const Failure refused{OSAO_ERROR_ARGUMENT,
                          why && *why ? why : "osao_execute: an argument refused by the binding"};
    return c->run.execute(step, 0.0, osao::ParticleView(), nullptr, refused);
  } catch (...) {
    return OSAO_ERROR_INTERNAL;
  }
}

osao_status osao_flush(osao_context* c) {
  if (!c) return OSAO_OK;
  if (const osao_status refusal = refused(c, "osao_flush")) return refusal;
  const InProgress in_progress(c);
  try {
    return c->run.flush();
  } catch (...) {
    return OSAO_ERROR_INTERNAL;
  }
}

osao_status osao_finalize(osao_context* c) {
  if (!c) return OSAO_OK;
  // Its OpenGL context is current in its own thread: freed from another, the renderer could not
  // release its GL names (and once ended the process). Refused, the context left as it is.
  if (std::this_thread::get_id() != c->thread) {
    c->run.report_now(OSAO_ERROR_ARGUMENT,
                      "osao_finalize: called from another thread than the one that initialized "
                      "the context, where its OpenGL context is current; call it from that "
                      "thread (the context is not freed)");
    return OSAO_ERROR_ARGUMENT;
  }
  if (const osao_status refusal = refused(c, "osao_finalize")) return refusal;
  ++c->calls;  // for good: the callbacks of its last lines may not call in (it is freed here)
  unwatch_mpi_finalize(c);
  unwatch_exit(c);
  osao_status status = OSAO_ERROR_INTERNAL;
  try {
    status = c->run.finish();
  } catch (...) {
  }
  delete c;
  return status;
}

const char* osao_last_frame(const osao_context* c) {
  return c ? c->run.last_frame().c_str() : "";
}

const char* osao_last_error(const osao_context* c) {
  return c ? c->run.last_error().c_str() : initialize_error.c_str();
}

osao_status osao_set_error_callback(osao_context* c, osao_error_callback callback,
                                    void* user_data) {
  if (!c) return no_context("osao_set_error_callback");
  c->run.on_error(callback, user_data);
  return OSAO_OK;
}

osao_status osao_set_log_callback(osao_context* c, osao_log_callback callback, void* user_data) {
  if (!c) return no_context("osao_set_log_callback");
  c->run.on_line(callback, user_data);
  return OSAO_OK;
}

const char* osao_setting_output(const osao_context* c) {
  return c ? c->run.output().c_str() : "";
}

const char* osao_setting_log(const osao_context* c) {
  return c ? c->run.settings().log.c_str() : "";
}

const char* osao_setting_color_by(const osao_context* c) {
  return c ? c->run.settings().color_by.c_str() : "";
}

int64_t osao_setting_every(const osao_context* c) {
  return c ? c->run.settings().every : 0;
}

osao_status osao_setting_view(const osao_context* c, double* theta, double* phi) {
  if (!c) return no_context("osao_setting_view");
  if (!theta || !phi) return OSAO_ERROR_ARGUMENT;
  *theta = c->run.settings().view.theta;
  *phi = c->run.settings().view.phi;
  return OSAO_OK;
}

int osao_setting_ao_periodic(const osao_context* c) {
  return c && c->run.settings().ao_periodic;
}

const char* osao_setting_label_values(const osao_context* c) {
  return c ? c->run.label_values().c_str() : "";
}

osao_status osao_set_value(osao_context* c, const char* name, double value) {
  if (!c) return no_context("osao_set_value");
  if (!name) {
    c->run.report_now(OSAO_ERROR_ARGUMENT, "osao_set_value: the name is NULL");
    return OSAO_ERROR_ARGUMENT;
  }
  // A label's {v_temp} is set as "temp": "v_temp" would be kept, unused, and the label say "?".
  const std::string given = name;
  if (given.compare(0, 2, "v_") == 0 && !c->run.uses_value(given) &&
      c->run.uses_value(given.substr(2))) {
    c->run.report_now(OSAO_ERROR_ARGUMENT, "osao_set_value: '" + given +
                                               "': give the name without v_, '" + given.substr(2) +
                                               "', for the label's {" + given + "}");
    return OSAO_ERROR_ARGUMENT;
  }
  c->run.set_value(given, value);
  return OSAO_OK;
}

osao_status osao_set_opacity(osao_context* c, const float* opacity, size_t stride) {
  if (!c) return no_context("osao_set_opacity");
  if (stride < sizeof(float)) {
    c->run.report_now(OSAO_ERROR_ARGUMENT, "osao_set_opacity: stride " + std::to_string(stride) +
                                               " is below a float's 4 bytes");
    return OSAO_ERROR_ARGUMENT;
  }
  c->opacity = opacity, c->opacity_stride = stride;
  return OSAO_OK;
}

int osao_setting_bonds(const osao_context* c) {
  return c && c->run.settings().appearance.bonds.draw;
}

const char* osao_setting_notes(const osao_context* c) {
  return c ? c->run.notes().c_str() : "";
}

double osao_setting_type_radius(const osao_context* c, int type) {
  if (!c || type < 1) return 0;
  const std::vector<float>& radius = c->run.settings().appearance.type_radius;
  return size_t(type) < radius.size() && radius[type] > 0 ? radius[type] : 0;
}

int osao_setting_highest_type(const osao_context* c, const char** where) {
  if (where) *where = c ? c->run.settings().highest_type_at.c_str() : "";
  return c ? c->run.settings().highest_type : 0;
}

osao_status osao_last_report(const osao_context* c, osao_frame_report* report) {
  if (!c) return no_context("osao_last_report");
  if (!report) return OSAO_ERROR_ARGUMENT;
  const osao::FrameReport& r = c->run.report();
  *report = osao_frame_report{};
  report->step = r.step;
  report->status = r.status;
  report->dropped = r.dropped;
  report->particles = r.particles;
  report->file = r.file.c_str();
  report->frames = c->run.frames();
  report->failures = c->run.failures();
  report->seconds = c->run.seconds_inside();
  return OSAO_OK;
}

void osao_restart_with_huge_pages(char** argv) {
  osao::restart_with_huge_pages(argv);
}

}  // extern "C"
