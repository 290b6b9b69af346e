/* osao: what a host may ask of a context after osao_initialize, beside the core API of osao.h:
 * the settings it checks against its own run (typed, as the whole deck left them) and what the
 * last frame did. The strings are osao's, valid until osao_finalize unless said otherwise; a
 * NULL context gives "" or 0. */
#ifndef OSAO_QUERY_H
#define OSAO_QUERY_H

#include <osao/osao.h>

#ifdef __cplusplus
extern "C" {
#endif

/* `output`: the file pattern with `format` applied; "none" for `output none`. */
OSAO_API const char* osao_setting_output(const osao_context* context);
/* `log`: "screen", "host", "none" or a file name. */
OSAO_API const char* osao_setting_log(const osao_context* context);
/* `color_by`: the quantity's name; "" if off. */
OSAO_API const char* osao_setting_color_by(const osao_context* context);
/* `every N`: the interval in steps. */
OSAO_API int64_t osao_setting_every(const osao_context* context);
/* `view THETA PHI`, in degrees. OSAO_ERROR_ARGUMENT if an argument is NULL. */
OSAO_API osao_status osao_setting_view(const osao_context* context, double* theta, double* phi);
/* Non-zero for `ao_periodic yes`. */
OSAO_API int osao_setting_ao_periodic(const osao_context* context);
/* Non-zero when the deck draws bonds (`bond atom|type ...`): a host builds its bond list
 * (osao_execute_bonded) only then. */
OSAO_API int osao_setting_bonds(const osao_context* context);
/* The names of the values the deck's labels show ({v_NAME}), separated by spaces, without v_
 * ("" if none): a host sets each with osao_set_value before each frame. */
OSAO_API const char* osao_setting_label_values(const osao_context* context);
/* How `dump image` keywords were read, and the stream's notes (an earlier run's frames in its
 * manifest, a movie replaced), a line each, each ending in a newline ("" if none). */
OSAO_API const char* osao_setting_notes(const osao_context* context);
/* The radius the deck gives atom type `type` (`radius`, `diameter`, `adiam`, `element`); 0 if it
 * gives that type none. */
OSAO_API double osao_setting_type_radius(const osao_context* context, int type);
/* The highest atom type the deck names by number (not by `*` or `N*`), 0 if none; `where`, if not
 * NULL, gets where it was named ("keyword 'adiam' at run.deck:3:1"; "" if none). */
OSAO_API int osao_setting_highest_type(const osao_context* context, const char** where);

/* The file the last frame written was written to ("" if none yet, and on ranks other than 0,
 * which write nothing); with a queue, frames behind the newest may still be on their way.
 * Valid until the next call on that context. */
OSAO_API const char* osao_last_frame(const osao_context* context);

/* What the last rendered step did (left as it was by OSAO_SKIPPED steps). */
typedef struct osao_frame_report {
  int64_t step;
  osao_status status; /* OSAO_OK: written; else why the frame was dropped (also under `warn`) */
  int dropped;        /* non-zero: the frame was not written */
  size_t particles;   /* drawn (past the mask, not left out), over all ranks */
  const char* file;   /* rank 0: the image file ("" if none; with a queue it may still be on its
                         way, see osao_flush); valid until the next call */
  long long frames;   /* frames written since osao_initialize */
  long long failures; /* frames dropped since osao_initialize */
  double seconds;     /* wall time spent in osao_execute on rendered steps */
} osao_frame_report;
OSAO_API osao_status osao_last_report(const osao_context* context, osao_frame_report* report);

#ifdef __cplusplus
}
#endif

#endif /* OSAO_QUERY_H */
