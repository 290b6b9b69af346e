/* osao: in-situ imaging for molecular dynamics. The C API: the only header a simulation needs
 * (osao_query.h adds what a host may ask of a context afterwards).
 *
 *   osao_context* ctx = NULL;
 *   if (osao_initialize("render.deck", NULL, OSAO_NO_MPI, &ctx) != OSAO_OK) {
 *     fprintf(stderr, "osao: %s\n", osao_last_error(NULL));
 *     return 1;
 *   }
 *   for (int64_t step = 0; step < steps; ++step) {
 *     ... advance the simulation, fill `particles` and `box` ...
 *     osao_status s = osao_execute(ctx, step, time, &particles, &box);
 *     if (s != OSAO_OK && s != OSAO_SKIPPED)  -- OSAO_SKIPPED: a step that is not a frame
 *       fprintf(stderr, "osao: %s\n", osao_last_error(ctx));
 *   }
 *   osao_finalize(ctx);
 *
 * Every call returns a status. osao_execute and the osao_set_ calls given a NULL context (that
 * of a failed osao_initialize) return OSAO_ERROR_ARGUMENT, and osao_last_error(NULL) says so
 * with the failure's reason; osao_flush and osao_finalize of NULL do nothing. Pointers in
 * osao_particles are read during osao_execute only and never kept. A context is used from the
 * thread that initialized it (its OpenGL context stays current there; osao_finalize from another
 * thread returns OSAO_ERROR_ARGUMENT and frees nothing); contexts in different threads are
 * independent. The error and log callbacks must not call osao_execute, osao_flush or osao_finalize
 * on their own context, and a child of fork() must not use the parent's context (its threads and GL
 * context stay in the parent): such calls are refused with OSAO_ERROR_ARGUMENT, nothing done. With
 * the deck's default `on_error warn`, a frame that fails is reported, skipped and execute returns
 * OSAO_OK: the simulation goes on. */
#ifndef OSAO_H
#define OSAO_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#define OSAO_API
#else
#define OSAO_API __attribute__((visibility("default")))
#endif

typedef enum osao_status {
  OSAO_OK = 0,             /* done (a frame was rendered, or failed and was skipped by policy) */
  OSAO_SKIPPED = 1,        /* not a step the deck renders, or rendering is off: nothing read */
  OSAO_ERROR_DECK = 2,     /* the deck is wrong: osao_last_error says where and what */
  OSAO_ERROR_ARGUMENT = 3, /* a null pointer, a bad particle description, box or step */
  OSAO_ERROR_GL = 4,       /* no EGL display or OpenGL 4.5 context, or a GL failure */
  OSAO_ERROR_IO = 5,       /* an image, the manifest or the output directory cannot be written */
  OSAO_ERROR_MPI = 6,      /* an MPI call failed, or another rank reported an error */
  OSAO_ERROR_INTERNAL = 7  /* a bug in osao: please report the message */
} osao_status;

/* Element type of positions, radii, scalars, shapes and orientations. */
typedef enum osao_real { OSAO_FLOAT64 = 0, OSAO_FLOAT32 = 1 } osao_real;

/* This rank's particles, described in place (no copy). Strides are in bytes. AoS like LAMMPS
 * x[i][3]: x = &x[0][0], y = x + 1, z = x + 2, position_stride = 24. Optional arrays are NULL.
 * A count no array holds (a negative count converted to size_t) is OSAO_ERROR_ARGUMENT. */
typedef struct osao_particles {
  size_t count;
  osao_real real;
  const void* x;
  const void* y;
  const void* z;
  size_t position_stride;
  const int32_t* type; /* 1-based atom types; NULL: all type 1 */
  size_t type_stride;
  const void* radius; /* per-particle radius; NULL: by type (deck `radius`) */
  size_t radius_stride;
  const void* scalar; /* the value `color_by scalar` maps to colour */
  size_t scalar_stride;
  const uint8_t* mask; /* non-zero: draw this particle; NULL: draw all */
  size_t mask_stride;
  /* Ellipsoids: per particle 3 semi-axes along its body axes (e.g. double[3], stride 24); a
   * particle with 0 0 0 is a sphere (radius or type). NULL: all are spheres. */
  const void* shape;
  size_t shape_stride;
  const void* orientation; /* per particle a unit quaternion w, x, y, z (body to world, as
                            * LAMMPS's quat); NULL: body axes along x, y, z. Needs shape. */
  size_t orientation_stride;
} osao_particles;

/* The simulation box. Orthogonal: lo and hi, tilt all zero. Triclinic, as LAMMPS stores it: lo
 * and hi are domain->boxlo, boxhi and tilt is {xy, xz, yz}, so the cell's edges from lo are
 * (hi[0]-lo[0], 0, 0), (xy, hi[1]-lo[1], 0), (xz, yz, hi[2]-lo[2]). Zero-initialize the struct
 * (osao_box box = {0}; or = {{...}, {...}, {...}}) so that callers written before tilt existed
 * stay orthogonal. hi >= lo on each axis; lo == hi on one axis is a 2-D run's plane, on every
 * axis a box of no size, refused (pass NULL for no box). */
typedef struct osao_box {
  double lo[3];
  double hi[3];
  int periodic[3]; /* non-zero on periodic axes */
  double tilt[3];  /* xy, xz, yz; all 0 for an orthogonal box */
} osao_box;

/* Bonds between the particles of an osao_particles: `count` pairs of 0-based indices into its
 * arrays, pair k the two int32_t at byte k * stride of `atoms` (int32_t pairs[count][2]: stride
 * 8); `type` per bond, 1-based (0: deleted, not drawn; negative: drawn as its positive; NULL:
 * all type 1). Drawn as the deck's `bond` says, as dump image draws bonds: two halves, each from
 * its atom to the midpoint of the minimum image, so a bond across a periodic face shows at both
 * atoms. Indices from particles.count up to count + ghost_count are ghost atoms: copies of other
 * ranks' particles that the arrays hold after the rank's own (LAMMPS's layout: positions,
 * types and, where given, radii and mask must cover them; scalars need not), read only for the
 * bond's direction; a rank draws the halves at its own atoms, so a bond between two ranks'
 * atoms is passed by both (each with the other's atom as a ghost). */
typedef struct osao_bonds {
  size_t count;
  size_t ghost_count;
  const int32_t* atoms;
  size_t stride;
  const int32_t* type;
  size_t type_stride;
} osao_bonds;

typedef struct osao_context osao_context;

/* Pass as `fortran_comm` when the caller does not use MPI. */
#define OSAO_NO_MPI (-1)

/* Reads the deck (a file path, or else deck text; one of them non-NULL), checks every setting,
 * creates the output directory and the GL context. `fortran_comm`: the communicator as MPI_Fint
 * (MPI_Comm_c2f(comm); Fortran: the INTEGER handle), or OSAO_NO_MPI. Collective. On failure
 * *context is NULL and osao_last_error(NULL) says why. With `on_error warn`, no EGL driver or
 * OpenGL 4.5 context is not a failure: the context has rendering off (every step is
 * OSAO_SKIPPED), and osao_last_error(context) says what is missing. */
OSAO_API osao_status osao_initialize(const char* deck_file, const char* deck_text, int fortran_comm,
                                     osao_context** context);

/* Renders `step` if the deck asks for it (`every`), else returns OSAO_SKIPPED at once. Steps
 * are 0 or more: a negative one is a bad argument whatever `every` says. Collective on rendered
 * steps. `box` may be NULL (the particles' bounds frame the picture). A frame that cannot be
 * written (full disk, read-only or vanished directory) is reported and skipped; later frames
 * are skipped without rendering, each reported, until the output directory takes a frame
 * again. */
OSAO_API osao_status osao_execute(osao_context* context, int64_t step, double time,
                                  const osao_particles* particles, const osao_box* box);

/* osao_execute with bonds (NULL: none). */
OSAO_API osao_status osao_execute_bonded(osao_context* context, int64_t step, double time,
                                         const osao_particles* particles, const osao_bonds* bonds,
                                         const osao_box* box);

/* For a binding (the Fortran module): the osao_execute its caller made, refused by the binding
 * itself for an argument osao never sees (an array of the wrong shape), taken as osao_execute
 * takes a bad argument: on a step the deck renders, the frame is dropped under `on_error` (warn:
 * said through the error callback, OSAO_OK; abort: OSAO_ERROR_ARGUMENT), and every rank agrees,
 * so a refusal on one rank leaves none waiting. `why` is the message (after "step N: ").
 * Collective on rendered steps, as osao_execute. */
OSAO_API osao_status osao_execute_refused(osao_context* context, int64_t step, const char* why);

/* Per-particle opacity for the osao_execute calls that follow: a float per particle of their
 * osao_particles, at byte k * stride (stride >= 4), from 0 (not drawn) to 1 (opaque, as is
 * anything above); a negative or NaN value gives the particle its type's (deck `opacity TYPE
 * A`). Particles less than opaque are drawn see-through, in any order and on any ranks alike
 * (docs/deck.md `opacity`). Borrowed:
 * read inside each osao_execute, so the array must cover that call's count (and its bonds'
 * ghost_count, as the mask does) until it is set again; NULL: by type. OSAO_ERROR_ARGUMENT for a
 * NULL context or a stride below 4. */
OSAO_API osao_status osao_set_opacity(osao_context* context, const float* opacity, size_t stride);

/* The value of {v_NAME} in the deck's labels for the frames that follow (NAME without v_: "v_x"
 * for a label's {v_x} is refused, saying so; a name no label uses is kept and unused; a label's
 * value never set is drawn '?', said once). OSAO_ERROR_ARGUMENT for a NULL context or name. */
OSAO_API osao_status osao_set_value(osao_context* context, const char* name, double value);

/* With the deck's `queue K` (default 2 where each rank of the node has two cores or more, else
 * 0), a rendered frame is left on the GPU until the next rendered step (or osao_flush /
 * osao_finalize), then encoded and written by a worker thread while the simulation goes on: at
 * most K frames are in flight (the one on the GPU included), and a rendered step waits for the
 * oldest when K are. A frame's read-back or write error
 * reaches the caller at a later rendered step (at the latest K steps on) or at osao_flush /
 * osao_finalize, with the frame's step in the message; under `on_error abort` its status is
 * what that call returns. Fetches the frame left on the GPU, then waits until every frame
 * handed over is written (its progress line said), then reports their errors
 * as osao_execute does. A host calls it where its log must be complete (the end of a run).
 * Collective. NULL is allowed. */
OSAO_API osao_status osao_flush(osao_context* context);

/* Writes the frames in flight, prints the summary, closes the stream (and ends the movie) and
 * frees everything. Collective. Call it before MPI_Finalize; where MPI_Finalize comes first
 * (a C++ object destroyed after it, LAMMPS's error->all), the run ends inside MPI_Finalize,
 * collectively, its frames written (its messages then on stderr, not the callbacks), and this
 * call only frees the context.
 * A process that exits (return from main, exit()) without it has each context without MPI of
 * the exiting thread closed at its exit the same way (its messages in the log or on stderr, not
 * the callbacks); the status is then lost: call it.
 * NULL is allowed. OSAO_ERROR_IO if ffmpeg failed to finish the movie (the log says why).
 * OSAO_ERROR_ARGUMENT only where the call is refused and frees nothing (from another thread,
 * from a callback, in a forked child). Otherwise the context is freed even on failure: like
 * free(), passing it again to any call (execute, a second finalize) is undefined; set the
 * pointer to NULL, which finalize ignores. */
OSAO_API osao_status osao_finalize(osao_context* context);

/* The last error's message ("" if none); context NULL: the last failed osao_initialize of this
 * thread. Valid until the next call on that context. */
OSAO_API const char* osao_last_error(const osao_context* context);

/* Called with every error and warning as it happens (also those that `on_error warn` skips).
 * A warning about a frame that was written all the same (particles left out) has OSAO_OK.
 * Rank 0 also prints each to the deck's `log` (screen: stdout); with `log none` the callback
 * alone has them. Both callbacks run inside osao's calls: they must return (a C++ exception out
 * of one is caught, said on stderr, and that callback is called no more) and must not call
 * osao_execute, osao_flush or osao_finalize on the context (refused). */
typedef void (*osao_error_callback)(osao_status status, const char* message, void* user_data);
OSAO_API osao_status osao_set_error_callback(osao_context* context, osao_error_callback callback,
                                             void* user_data);

/* Called on rank 0 with each progress line (the start, one per frame and view, the summary at
 * osao_finalize), without the "osao: " prefix and the newline; also with `log none`, so that a
 * host can print them its own way. The lines still go to the deck's `log`. */
typedef void (*osao_log_callback)(const char* line, void* user_data);
OSAO_API osao_status osao_set_log_callback(osao_context* context, osao_log_callback callback,
                                           void* user_data);

#ifdef __cplusplus
}
#endif

#endif /* OSAO_H */
