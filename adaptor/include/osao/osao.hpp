// osao for C++ simulation codes: a header-only C++17 wrapper over the C API in osao.h.
//
//   auto ctx = osao::sim::Context::from_file("render.deck");  // throws osao::sim::Error
//   each step: ctx.execute(step, time, osao::sim::Particles::aos(&x[0][0], n).types(type), &box);
//   the destructor finalizes (or call ctx.finalize() to see its errors).
//
// Everything here only describes the caller's arrays (no copies); they are read during execute.
// Named osao::sim so that it cannot collide with the library's internal osao:: classes.
#ifndef OSAO_HPP
#define OSAO_HPP

#include <osao/osao.h>
#include <osao/osao_query.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>

namespace osao::sim {

// An osao call that failed: the status (never OSAO_OK or OSAO_SKIPPED) and osao's message.
class Error : public std::runtime_error {
 public:
  // Wraps a failed status and the message that explains it.
  Error(osao_status status, const std::string& message)
      : std::runtime_error(message), status_(status) {}
  // The status the C call returned (OSAO_ERROR_DECK, OSAO_ERROR_GL, ...).
  osao_status status() const noexcept { return status_; }

 private:
  osao_status status_;  // what the C API returned
};

// The status's enumerator name, for messages ("OSAO_ERROR_DECK").
inline const char* status_name(osao_status status) noexcept {
  switch (status) {
    case OSAO_OK:
      return "OSAO_OK";
    case OSAO_SKIPPED:
      return "OSAO_SKIPPED";
    case OSAO_ERROR_DECK:
      return "OSAO_ERROR_DECK";
    case OSAO_ERROR_ARGUMENT:
      return "OSAO_ERROR_ARGUMENT";
    case OSAO_ERROR_GL:
      return "OSAO_ERROR_GL";
    case OSAO_ERROR_IO:
      return "OSAO_ERROR_IO";
    case OSAO_ERROR_MPI:
      return "OSAO_ERROR_MPI";
    case OSAO_ERROR_INTERNAL:
      return "OSAO_ERROR_INTERNAL";
  }
  return "unknown osao_status";
}

// A read-only view of `count` elements `stride_bytes` apart (C++17 has no std::span).
template <class T>
struct Strided {
  const T* data = nullptr;               // the first element; nullptr: no array
  std::size_t count = 0;                 // number of elements
  std::size_t stride_bytes = sizeof(T);  // bytes from one element to the next

  // A view of n elements `stride` bytes apart (default: packed).
  static Strided of(const T* p, std::size_t n, std::size_t stride = sizeof(T)) {
    return Strided{p, n, stride};
  }
  // The element i (no bounds check).
  const T& operator[](std::size_t i) const {
    return *reinterpret_cast<const T*>(reinterpret_cast<const unsigned char*>(data) +
                                       i * stride_bytes);
  }
  // Number of elements.
  std::size_t size() const noexcept { return count; }
  // True when there is nothing to read.
  bool empty() const noexcept { return data == nullptr || count == 0; }
};

namespace detail {
// The osao_real of an element type (only double and float are accepted).
template <class T>
constexpr osao_real real_of() {
  static_assert(std::is_same_v<T, double> || std::is_same_v<T, float>,
                "osao reads positions, radii and scalars as double or float");
  return std::is_same_v<T, double> ? OSAO_FLOAT64 : OSAO_FLOAT32;
}
}  // namespace detail

// This rank's particles, described in place: start with aos() or soa(), add optional arrays.
class Particles {
 public:
  // LAMMPS-like x[i][3] doubles: aos(&x[0][0], n).
  static Particles aos(const double* xyz, std::size_t n) { return aos_of(xyz, n); }
  // x[i][3] floats.
  static Particles aos(const float* xyz, std::size_t n) { return aos_of(xyz, n); }
  // Separate x, y, z arrays of doubles.
  static Particles soa(const double* x, const double* y, const double* z, std::size_t n) {
    return soa_of(x, y, z, n);
  }
  // Separate x, y, z arrays of floats.
  static Particles soa(const float* x, const float* y, const float* z, std::size_t n) {
    return soa_of(x, y, z, n);
  }
  // Any layout: three views with the same count and stride (e.g. a member of a struct array).
  template <class T>
  static Particles strided(Strided<T> x, Strided<T> y, Strided<T> z) {
    if (y.count != x.count || z.count != x.count)
      throw Error(OSAO_ERROR_ARGUMENT, "osao::sim::Particles: x, y and z counts differ");
    if (y.stride_bytes != x.stride_bytes || z.stride_bytes != x.stride_bytes)
      throw Error(OSAO_ERROR_ARGUMENT, "osao::sim::Particles: x, y and z strides differ");
    Particles p;
    p.c_.count = x.count;
    p.c_.real = detail::real_of<T>();
    p.c_.x = x.data;
    p.c_.y = y.data;
    p.c_.z = z.data;
    p.c_.position_stride = x.stride_bytes;
    return p;
  }
  // Wraps a C description as it is.
  explicit Particles(const osao_particles& c) : c_(c) {}

  // 1-based atom types, `stride` bytes apart (nullptr: all type 1).
  Particles& types(const int32_t* t, std::size_t stride = sizeof(int32_t)) {
    c_.type = t;
    c_.type_stride = stride;
    return *this;
  }
  // The same from a view (at least count() elements).
  Particles& types(Strided<int32_t> t) { return types(checked(t, "types"), t.stride_bytes); }
  // Per-particle radii, the positions' element type (nullptr: the deck's `radius` by type).
  template <class T>
  Particles& radii(const T* r, std::size_t stride = sizeof(T)) {
    same_real<T>("radii");
    c_.radius = r;
    c_.radius_stride = stride;
    return *this;
  }
  // The same from a view.
  template <class T>
  Particles& radii(Strided<T> r) {
    return radii(checked(r, "radii"), r.stride_bytes);
  }
  // Per-particle values for `color_by scalar`, the positions' element type.
  template <class T>
  Particles& scalars(const T* s, std::size_t stride = sizeof(T)) {
    same_real<T>("scalars");
    c_.scalar = s;
    c_.scalar_stride = stride;
    return *this;
  }
  // The same from a view.
  template <class T>
  Particles& scalars(Strided<T> s) {
    return scalars(checked(s, "scalars"), s.stride_bytes);
  }
  // Non-zero: draw the particle (nullptr: draw all).
  Particles& mask(const uint8_t* m, std::size_t stride = sizeof(uint8_t)) {
    c_.mask = m;
    c_.mask_stride = stride;
    return *this;
  }
  // The same from a view.
  Particles& mask(Strided<uint8_t> m) { return mask(checked(m, "mask"), m.stride_bytes); }

  // Per-particle opacity, 0 (not drawn) to 1 (opaque), negative: the type's (deck `opacity`);
  // nullptr: by type. Borrowed as the particles are (osao_set_opacity in osao.h).
  Particles& opacity(const float* a, std::size_t stride = sizeof(float)) {
    opacity_ = a;
    opacity_stride_ = stride;
    return *this;
  }
  // The same from a view.
  Particles& opacity(Strided<float> a) { return opacity(checked(a, "opacity"), a.stride_bytes); }

  // Bonds: `n` pairs of 0-based particle indices (int32_t pairs[n][2] by default), optional
  // 1-based bond types; indices from count() to count() + ghosts are other ranks' atoms held
  // after the own ones (osao_bonds in osao.h). Borrowed as the particles are.
  Particles& bonds(const int32_t* pairs, std::size_t n, const int32_t* types = nullptr,
                   std::size_t ghosts = 0, std::size_t stride = 2 * sizeof(int32_t)) {
    bonds_.count = n;
    bonds_.ghost_count = ghosts;
    bonds_.atoms = pairs;
    bonds_.stride = stride;
    bonds_.type = types;
    bonds_.type_stride = sizeof(int32_t);
    return *this;
  }

  // Number of particles.
  std::size_t count() const noexcept { return c_.count; }
  // The C description handed to osao_execute.
  const osao_particles& c() const noexcept { return c_; }
  // The bonds for osao_execute_bonded, or null without any.
  const osao_bonds* c_bonds() const noexcept { return bonds_.atoms ? &bonds_ : nullptr; }
  // The opacities for osao_set_opacity, or null.
  const float* c_opacity() const noexcept { return opacity_; }
  std::size_t opacity_stride() const noexcept { return opacity_stride_; }

 private:
  Particles() = default;  // only through the factories: positions are never missing

  // x[i][3] of T: y and z follow x, 3 T apart.
  template <class T>
  static Particles aos_of(const T* xyz, std::size_t n) {
    return strided(Strided<T>{xyz, n, 3 * sizeof(T)},
                   Strided<T>{xyz ? xyz + 1 : nullptr, n, 3 * sizeof(T)},
                   Strided<T>{xyz ? xyz + 2 : nullptr, n, 3 * sizeof(T)});
  }
  // Three packed arrays of T.
  template <class T>
  static Particles soa_of(const T* x, const T* y, const T* z, std::size_t n) {
    return strided(Strided<T>{x, n}, Strided<T>{y, n}, Strided<T>{z, n});
  }
  // Radii and scalars must have the positions' element type (one osao_real for all).
  template <class T>
  void same_real(const char* what) const {
    if (detail::real_of<T>() != c_.real)
      throw Error(OSAO_ERROR_ARGUMENT, std::string("osao::sim::Particles: ") + what +
                                           " must have the positions' type (double or float)");
  }
  // The view's pointer, once its count covers every particle.
  template <class T>
  const T* checked(const Strided<T>& v, const char* what) const {
    if (v.data != nullptr && v.count < c_.count)
      throw Error(OSAO_ERROR_ARGUMENT, std::string("osao::sim::Particles: ") + what + " has " +
                                           std::to_string(v.count) + " elements for " +
                                           std::to_string(c_.count) + " particles");
    return v.data;
  }

  osao_particles c_{};  // the description itself; optional arrays start NULL
  osao_bonds bonds_{};
  const float* opacity_ = nullptr;
  std::size_t opacity_stride_ = sizeof(float);
};

// The simulation box: orthogonal, or a triclinic cell (lo, hi as LAMMPS boxlo, boxhi, then tilt).
class Box {
 public:
  // From corners and periodic flags (default: periodic on every axis, as LAMMPS `boundary p p p`).
  Box(const std::array<double, 3>& lo, const std::array<double, 3>& hi,
      const std::array<bool, 3>& periodic = {true, true, true}) {
    for (std::size_t a = 0; a < 3; ++a) {
      c_.lo[a] = lo[a];
      c_.hi[a] = hi[a];
      c_.periodic[a] = periodic[a] ? 1 : 0;
    }
  }
  // LAMMPS-like boxlo[3], boxhi[3] arrays.
  Box(const double* lo, const double* hi, const std::array<bool, 3>& periodic = {true, true, true})
      : Box({lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}, periodic) {}
  // A triclinic cell: LAMMPS's tilt factors xy, xz, yz.
  Box& tilt(double xy, double xz, double yz) noexcept {
    c_.tilt[0] = xy, c_.tilt[1] = xz, c_.tilt[2] = yz;
    return *this;
  }
  // Wraps a C description as it is.
  explicit Box(const osao_box& c) : c_(c) {}
  // The C description handed to osao_execute.
  const osao_box& c() const noexcept { return c_; }

 private:
  osao_box c_{};  // lo, hi, periodic, tilt
};

// Receives every error and warning as it happens (see osao_set_error_callback).
using ErrorHandler = std::function<void(osao_status status, const char* message)>;
// Receives each progress line on rank 0 (see osao_set_log_callback).
using LogHandler = std::function<void(const char* line)>;

// What the last rendered step did (osao_last_report), with the file name held as a string.
struct Report {
  int64_t step = 0;              // the step
  osao_status status = OSAO_OK;  // OSAO_OK: written (or, with a queue, on its way)
  bool dropped = false;          // the frame was not written
  std::size_t particles = 0;     // drawn, over all ranks (rank 0)
  std::string file;              // rank 0: the image file ("" if none)
  long long frames = 0;          // frames written since the context was made
  long long failures = 0;        // frames dropped since then
  double seconds = 0;            // wall time in execute on rendered steps
};

// One osao session: owns the osao_context, finalizes it when destroyed. Movable, not copyable.
class Context {
 public:
  // Reads the deck file. `fortran_comm`: MPI_Comm_c2f(comm), or OSAO_NO_MPI. Collective.
  static Context from_file(const std::string& path, int fortran_comm = OSAO_NO_MPI) {
    return Context(path.c_str(), nullptr, fortran_comm);
  }
  // Reads deck text ("every 10\noutput frames/md.*.png\n"). Collective.
  static Context from_text(const std::string& text, int fortran_comm = OSAO_NO_MPI) {
    return Context(nullptr, text.c_str(), fortran_comm);
  }
  // Takes an osao_context made by osao_initialize (nullptr: an empty Context).
  explicit Context(osao_context* adopted) noexcept : ctx_(adopted) {}

  Context(const Context&) = delete;             // one owner per context
  Context& operator=(const Context&) = delete;  // one owner per context
  // Takes the other's context; the other becomes empty.
  Context(Context&& other) noexcept
      : ctx_(std::exchange(other.ctx_, nullptr)),
        home_(other.home_),
        handler_(std::move(other.handler_)),
        log_(std::move(other.log_)) {}
  // Finalizes this context (ignoring errors), then takes the other's.
  Context& operator=(Context&& other) noexcept {
    if (this != &other) {
      reset();
      ctx_ = std::exchange(other.ctx_, nullptr);
      home_ = other.home_;
      handler_ = std::move(other.handler_);
      log_ = std::move(other.log_);
    }
    return *this;
  }
  // Finalizes; never throws (call finalize() first to see its errors).
  ~Context() { reset(); }

  // Renders `step` if the deck asks for it: true if a frame was done, false if skipped.
  // Throws Error on failures (with the deck's `on_error warn`, a failed frame returns true).
  bool execute(int64_t step, double time, const Particles& particles, const Box* box = nullptr) {
    osao_status s =
        osao_set_opacity(live("execute"), particles.c_opacity(), particles.opacity_stride());
    if (s != OSAO_OK) throw Error(s, "osao::sim::Particles: the opacity stride is below 4 bytes");
    s = osao_execute_bonded(live("execute"), step, time, &particles.c(), particles.c_bonds(),
                            box ? &box->c() : nullptr);
    if (s == OSAO_OK) return true;
    if (s == OSAO_SKIPPED) return false;
    throw Error(s, message());
  }
  // The same with a box by reference.
  bool execute(int64_t step, double time, const Particles& particles, const Box& box) {
    return execute(step, time, particles, &box);
  }

  // Waits until every frame handed over is written (see osao_flush); throws Error if one
  // failed under `on_error abort`. Collective.
  void flush() {
    osao_status s = osao_flush(live("flush"));
    if (s != OSAO_OK) throw Error(s, message());
  }

  // Prints the summary and frees the context now, throwing if that fails; empty afterwards.
  // A second finalize throws Error(OSAO_ERROR_ARGUMENT) and frees nothing; so does one from
  // another thread than the one that made the context (from_file, from_text), from inside an
  // on_error or on_log handler, or in a child of fork(), each of which leaves it held, to be
  // finalized later, where osao takes it.
  void finalize() {
    osao_context* owned = live("finalize");
    if (home_ != std::thread::id() && home_ != std::this_thread::get_id())
      throw Error(OSAO_ERROR_ARGUMENT,
                  "osao::sim::Context::finalize from another thread than the one that made the "
                  "context, where its OpenGL context is current: call it from that thread (the "
                  "context is kept)");
    ctx_ = nullptr;
    osao_status s = osao_finalize(owned);
    if (s == OSAO_ERROR_ARGUMENT) {  // refused, nothing freed (osao.h): still ours
      ctx_ = owned;
      throw Error(s, message());
    }
    handler_.reset();
    log_.reset();
    if (s != OSAO_OK && s != OSAO_SKIPPED)
      throw Error(s, std::string("osao_finalize failed: ") + status_name(s));
  }

  // Calls `handler` with every error and warning (an empty handler removes it).
  void on_error(ErrorHandler handler) {
    std::unique_ptr<ErrorHandler> h;
    if (handler) h = std::make_unique<ErrorHandler>(std::move(handler));
    osao_status s = h ? osao_set_error_callback(live("on_error"), &Context::trampoline, h.get())
                      : osao_set_error_callback(live("on_error"), nullptr, nullptr);
    if (s != OSAO_OK) throw Error(s, message());
    handler_ = std::move(h);  // heap-held, so its address survives moves of this Context
  }

  // Calls `handler` with each progress line on rank 0, also with `log none` (an empty handler
  // removes it).
  void on_log(LogHandler handler) {
    std::unique_ptr<LogHandler> h;
    if (handler) h = std::make_unique<LogHandler>(std::move(handler));
    osao_status s = h ? osao_set_log_callback(live("on_log"), &Context::log_trampoline, h.get())
                      : osao_set_log_callback(live("on_log"), nullptr, nullptr);
    if (s != OSAO_OK) throw Error(s, message());
    log_ = std::move(h);
  }

  // The settings as the whole deck left them (osao_query.h).
  std::string output() const { return osao_setting_output(live("output")); }
  std::string log() const { return osao_setting_log(live("log")); }
  std::string color_by() const { return osao_setting_color_by(live("color_by")); }
  int64_t every() const { return osao_setting_every(live("every")); }
  std::array<double, 2> view() const {  // theta, phi in degrees
    std::array<double, 2> v{};
    osao_setting_view(live("view"), &v[0], &v[1]);
    return v;
  }
  bool ao_periodic() const { return osao_setting_ao_periodic(live("ao_periodic")) != 0; }
  std::string notes() const { return osao_setting_notes(live("notes")); }
  double type_radius(int type) const { return osao_setting_type_radius(live("type_radius"), type); }
  // The highest atom type the deck names by number (0 if none) and where it is named.
  std::pair<int, std::string> highest_type() const {
    const char* where = "";
    const int type = osao_setting_highest_type(live("highest_type"), &where);
    return {type, where};
  }

  // What the last rendered step did.
  Report last_report() const {
    osao_frame_report r{};
    osao_status s = osao_last_report(live("last_report"), &r);
    if (s != OSAO_OK) throw Error(s, message());
    return Report{r.step,   r.status,   r.dropped != 0, r.particles, r.file ? r.file : "",
                  r.frames, r.failures, r.seconds};
  }

  // The last error's message on this context ("" if none).
  std::string message() const { return ctx_ ? osao_last_error(ctx_) : ""; }
  // The C handle, still owned by this Context: never osao_finalize it (the Context does; take
  // it with release() to finalize it yourself).
  osao_context* get() const noexcept { return ctx_; }
  // Gives up ownership: the caller must osao_finalize the handle.
  osao_context* release() noexcept {
    handler_.release();  // the C side may still call them; leaks the std::functions by design
    log_.release();
    return std::exchange(ctx_, nullptr);
  }
  // True while this Context holds a context (false after a move, finalize or release).
  explicit operator bool() const noexcept { return ctx_ != nullptr; }

 private:
  // Runs osao_initialize; throws Error with its message on failure.
  Context(const char* file, const char* text, int fortran_comm) {
    home_ = std::this_thread::get_id();
    osao_status s = osao_initialize(file, text, fortran_comm, &ctx_);
    if (s != OSAO_OK) {
      ctx_ = nullptr;
      throw Error(s, osao_last_error(nullptr));
    }
  }
  // The handle, or Error(OSAO_ERROR_ARGUMENT) if this Context is empty.
  osao_context* live(const char* what) const {
    if (!ctx_)
      throw Error(OSAO_ERROR_ARGUMENT, std::string("osao::sim::Context::") + what +
                                           " on an empty (moved-from or finalized) context");
    return ctx_;
  }
  // Finalizes if owned, ignoring the status. Where osao refuses (another thread than the one
  // that made it, inside one of its handlers, a child of fork()) the context lives on, unowned:
  // its callbacks are taken back, so that nothing calls the handlers freed here. Inside a
  // handler, which is running now, the handlers are left to it (leaked by design).
  void reset() noexcept {
    osao_context* owned = std::exchange(ctx_, nullptr);
    if (owned && osao_finalize(owned) == OSAO_ERROR_ARGUMENT) {
      if (home_ == std::thread::id() || home_ == std::this_thread::get_id()) {
        // Refused from a handler (or a fork's child): not touched again, the handlers left.
        handler_.release();
        log_.release();
        return;
      }
      // From another thread osao refuses before anything else: the context is there.
      osao_set_error_callback(owned, nullptr, nullptr);
      osao_set_log_callback(owned, nullptr, nullptr);
    }
    handler_.reset();
    log_.reset();
  }
  // The C log callback: forwards to the std::function, never lets an exception into C.
  static void log_trampoline(const char* line, void* user_data) noexcept {
    try {
      (*static_cast<LogHandler*>(user_data))(line ? line : "");
    } catch (...) {
    }
  }
  // The C callback: forwards to the std::function, never lets an exception into C.
  static void trampoline(osao_status status, const char* message, void* user_data) noexcept {
    try {
      (*static_cast<ErrorHandler*>(user_data))(status, message ? message : "");
    } catch (...) {
    }
  }

  osao_context* ctx_ = nullptr;            // owned; nullptr when empty
  std::thread::id home_;                   // the thread that made it; none when adopted
  std::unique_ptr<ErrorHandler> handler_;  // the on_error handler the C side points to
  std::unique_ptr<LogHandler> log_;        // the on_log handler the C side points to
};

}  // namespace osao::sim

#endif  // OSAO_HPP
