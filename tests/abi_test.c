/* The C ABI of osao.h, osao_query.h and osao_process.h, pinned: the status values, the enums, the
 * structs' layouts on LP64 (x86_64, aarch64) and every function's signature. Compiled as C, as a
 * simulation compiles it; a change fails this build, so that it is made on purpose (a new
 * SOVERSION), never by accident. */
#include <osao/osao.h>
#include <osao/osao_process.h>
#include <osao/osao_query.h>

#include <stddef.h>
#include <stdio.h>

/* Values a Fortran or Python binding has copied: they never change. */
_Static_assert(OSAO_OK == 0, "status value");
_Static_assert(OSAO_SKIPPED == 1, "status value");
_Static_assert(OSAO_ERROR_DECK == 2, "status value");
_Static_assert(OSAO_ERROR_ARGUMENT == 3, "status value");
_Static_assert(OSAO_ERROR_GL == 4, "status value");
_Static_assert(OSAO_ERROR_IO == 5, "status value");
_Static_assert(OSAO_ERROR_MPI == 6, "status value");
_Static_assert(OSAO_ERROR_INTERNAL == 7, "status value");
_Static_assert(OSAO_FLOAT64 == 0 && OSAO_FLOAT32 == 1, "osao_real value");
_Static_assert(OSAO_NO_MPI == -1, "OSAO_NO_MPI");
_Static_assert(sizeof(osao_status) == 4 && sizeof(osao_real) == 4, "enum size");

#if defined(__LP64__)
_Static_assert(sizeof(osao_particles) == 144, "osao_particles size");
_Static_assert(offsetof(osao_particles, count) == 0, "osao_particles layout");
_Static_assert(offsetof(osao_particles, real) == 8, "osao_particles layout");
_Static_assert(offsetof(osao_particles, x) == 16, "osao_particles layout");
_Static_assert(offsetof(osao_particles, y) == 24, "osao_particles layout");
_Static_assert(offsetof(osao_particles, z) == 32, "osao_particles layout");
_Static_assert(offsetof(osao_particles, position_stride) == 40, "osao_particles layout");
_Static_assert(offsetof(osao_particles, type) == 48, "osao_particles layout");
_Static_assert(offsetof(osao_particles, type_stride) == 56, "osao_particles layout");
_Static_assert(offsetof(osao_particles, radius) == 64, "osao_particles layout");
_Static_assert(offsetof(osao_particles, radius_stride) == 72, "osao_particles layout");
_Static_assert(offsetof(osao_particles, scalar) == 80, "osao_particles layout");
_Static_assert(offsetof(osao_particles, scalar_stride) == 88, "osao_particles layout");
_Static_assert(offsetof(osao_particles, mask) == 96, "osao_particles layout");
_Static_assert(offsetof(osao_particles, mask_stride) == 104, "osao_particles layout");
_Static_assert(offsetof(osao_particles, shape) == 112, "osao_particles layout");
_Static_assert(offsetof(osao_particles, shape_stride) == 120, "osao_particles layout");
_Static_assert(offsetof(osao_particles, orientation) == 128, "osao_particles layout");
_Static_assert(offsetof(osao_particles, orientation_stride) == 136, "osao_particles layout");

_Static_assert(sizeof(osao_box) == 88, "osao_box size");
_Static_assert(offsetof(osao_box, lo) == 0, "osao_box layout");
_Static_assert(offsetof(osao_box, hi) == 24, "osao_box layout");
_Static_assert(offsetof(osao_box, periodic) == 48, "osao_box layout");
_Static_assert(offsetof(osao_box, tilt) == 64, "osao_box layout");

_Static_assert(sizeof(osao_bonds) == 48, "osao_bonds size");
_Static_assert(offsetof(osao_bonds, count) == 0, "osao_bonds layout");
_Static_assert(offsetof(osao_bonds, ghost_count) == 8, "osao_bonds layout");
_Static_assert(offsetof(osao_bonds, atoms) == 16, "osao_bonds layout");
_Static_assert(offsetof(osao_bonds, stride) == 24, "osao_bonds layout");
_Static_assert(offsetof(osao_bonds, type) == 32, "osao_bonds layout");
_Static_assert(offsetof(osao_bonds, type_stride) == 40, "osao_bonds layout");

_Static_assert(sizeof(osao_frame_report) == 56, "osao_frame_report size");
_Static_assert(offsetof(osao_frame_report, step) == 0, "osao_frame_report layout");
_Static_assert(offsetof(osao_frame_report, status) == 8, "osao_frame_report layout");
_Static_assert(offsetof(osao_frame_report, dropped) == 12, "osao_frame_report layout");
_Static_assert(offsetof(osao_frame_report, particles) == 16, "osao_frame_report layout");
_Static_assert(offsetof(osao_frame_report, file) == 24, "osao_frame_report layout");
_Static_assert(offsetof(osao_frame_report, frames) == 32, "osao_frame_report layout");
_Static_assert(offsetof(osao_frame_report, failures) == 40, "osao_frame_report layout");
_Static_assert(offsetof(osao_frame_report, seconds) == 48, "osao_frame_report layout");
#endif

/* Each function through a pointer of its signature: a changed signature does not compile
 * (-Werror=incompatible-pointer-types, tests/CMakeLists.txt). */
static osao_status (*const initialize)(const char*, const char*, int,
                                       osao_context**) = osao_initialize;
static osao_status (*const execute)(osao_context*, int64_t, double, const osao_particles*,
                                    const osao_box*) = osao_execute;
static osao_status (*const execute_bonded)(osao_context*, int64_t, double, const osao_particles*,
                                           const osao_bonds*,
                                           const osao_box*) = osao_execute_bonded;
static osao_status (*const flush)(osao_context*) = osao_flush;
static osao_status (*const finalize)(osao_context*) = osao_finalize;
static const char* (*const last_error)(const osao_context*) = osao_last_error;
static osao_status (*const set_error_callback)(osao_context*, osao_error_callback,
                                               void*) = osao_set_error_callback;
static osao_status (*const set_log_callback)(osao_context*, osao_log_callback,
                                             void*) = osao_set_log_callback;
static const char* (*const setting_output)(const osao_context*) = osao_setting_output;
static const char* (*const setting_log)(const osao_context*) = osao_setting_log;
static const char* (*const setting_color_by)(const osao_context*) = osao_setting_color_by;
static int64_t (*const setting_every)(const osao_context*) = osao_setting_every;
static osao_status (*const setting_view)(const osao_context*, double*, double*) = osao_setting_view;
static int (*const setting_ao_periodic)(const osao_context*) = osao_setting_ao_periodic;
static const char* (*const setting_notes)(const osao_context*) = osao_setting_notes;
static int (*const setting_bonds)(const osao_context*) = osao_setting_bonds;
static const char* (*const setting_label_values)(const osao_context*) = osao_setting_label_values;
static osao_status (*const set_value)(osao_context*, const char*, double) = osao_set_value;
static osao_status (*const set_opacity)(osao_context*, const float*, size_t) = osao_set_opacity;
static double (*const setting_type_radius)(const osao_context*, int) = osao_setting_type_radius;
static int (*const setting_highest_type)(const osao_context*,
                                         const char**) = osao_setting_highest_type;
static const char* (*const last_frame)(const osao_context*) = osao_last_frame;
static osao_status (*const last_report)(const osao_context*, osao_frame_report*) = osao_last_report;
static void (*const restart_with_huge_pages)(char**) = osao_restart_with_huge_pages;

int main(void) {
  /* What each function does with a NULL context, as the headers say: linked, not only
   * declared. */
  double theta = 0, phi = 0;
  osao_frame_report report;
  const char* where = NULL;
  int failed = 0;
  failed |= flush(NULL) != OSAO_OK;
  failed |= finalize(NULL) != OSAO_OK;
  failed |= last_error(NULL) == NULL;
  failed |= set_error_callback(NULL, NULL, NULL) != OSAO_ERROR_ARGUMENT;
  failed |= set_log_callback(NULL, NULL, NULL) != OSAO_ERROR_ARGUMENT;
  failed |= execute(NULL, 0, 0.0, NULL, NULL) == OSAO_OK;
  failed |= execute_bonded(NULL, 0, 0.0, NULL, NULL, NULL) == OSAO_OK;
  failed |= initialize(NULL, NULL, OSAO_NO_MPI, NULL) != OSAO_ERROR_ARGUMENT;
  failed |= setting_output(NULL)[0] != '\0' || setting_log(NULL)[0] != '\0';
  failed |= setting_color_by(NULL)[0] != '\0' || setting_notes(NULL)[0] != '\0';
  failed |= setting_every(NULL) != 0 || setting_ao_periodic(NULL) != 0;
  failed |= setting_bonds(NULL) != 0 || setting_label_values(NULL)[0] != '\0';
  failed |= set_value(NULL, "x", 1.0) != OSAO_ERROR_ARGUMENT;
  failed |= set_opacity(NULL, NULL, 4) != OSAO_ERROR_ARGUMENT;
  failed |= setting_view(NULL, &theta, &phi) != OSAO_ERROR_ARGUMENT;
  failed |= setting_type_radius(NULL, 1) != 0;
  failed |= setting_highest_type(NULL, &where) != 0 || where == NULL || where[0] != '\0';
  failed |= last_frame(NULL)[0] != '\0';
  failed |= last_report(NULL, &report) != OSAO_ERROR_ARGUMENT;
  failed |= restart_with_huge_pages == NULL; /* linked; calling it would restart this test */
  if (failed) fprintf(stderr, "abi_test: a function does not do what its header says\n");
  return failed;
}
