/* minimal.c: the smallest complete osao caller, in C11.
 *
 * A few hundred particles on a simple cubic lattice drift for three steps; every step is
 * rendered into the directory given as argv[1] (default "minimal-frames"). Every status is
 * checked; on failure the program prints osao_last_error and returns 1.
 *
 *   osao_minimal_c [DIRECTORY] */
#include <osao/osao.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { CELLS = 8, COUNT = CELLS * CELLS * CELLS, STEPS = 3 };

static int failed(osao_status status, const osao_context* context, const char* what) {
  if (status == OSAO_OK || status == OSAO_SKIPPED) return 0;
  fprintf(stderr, "osao_minimal_c: %s failed (status %d): %s\n", what, (int)status,
          osao_last_error(context));
  return 1;
}

int main(int argc, char** argv) {
  const char* directory = argc > 1 ? argv[1] : "minimal-frames";
  if (strlen(directory) > 3900) {
    fprintf(stderr, "osao_minimal_c: the directory name is too long\n");
    return 1;
  }
  char deck[4096];
  snprintf(deck, sizeof deck,
           "every 1\n"
           "size 320 240\n"
           "view 60 30\n"
           "color 1 skyblue\n"
           "color 2 orange\n"
           "output %s/minimal.*.png\n",
           directory);

  static double xyz[COUNT][3]; /* AoS, as LAMMPS x[i][3] */
  static int32_t type[COUNT];
  for (int i = 0; i < COUNT; ++i) {
    xyz[i][0] = 0.5 + i % CELLS;
    xyz[i][1] = 0.5 + (i / CELLS) % CELLS;
    xyz[i][2] = 0.5 + i / (CELLS * CELLS);
    type[i] = 1 + (i / (CELLS * CELLS)) % 2; /* alternating layers in z */
  }

  osao_particles particles;
  memset(&particles, 0, sizeof particles);
  particles.count = COUNT;
  particles.real = OSAO_FLOAT64;
  particles.x = &xyz[0][0];
  particles.y = &xyz[0][1];
  particles.z = &xyz[0][2];
  particles.position_stride = sizeof xyz[0];
  particles.type = type;
  particles.type_stride = sizeof type[0];

  const osao_box box = {{0.0, 0.0, 0.0}, {CELLS, CELLS, CELLS}, {1, 1, 1}};

  osao_context* context = NULL;
  if (failed(osao_initialize(NULL, deck, OSAO_NO_MPI, &context), NULL, "osao_initialize")) return 1;

  int frames = 0;
  for (int step = 0; step < STEPS; ++step) {
    for (int i = 0; i < COUNT; ++i) xyz[i][0] += 0.05 * (i % 3 - 1); /* a little motion */
    const osao_status status = osao_execute(context, step, 0.01 * step, &particles, &box);
    if (failed(status, context, "osao_execute")) {
      osao_finalize(context);
      return 1;
    }
    if (status == OSAO_OK) ++frames;
  }
  if (failed(osao_finalize(context), NULL, "osao_finalize")) return 1;
  if (frames != STEPS) {
    fprintf(stderr, "osao_minimal_c: %d of %d steps were rendered\n", frames, STEPS);
    return 1;
  }
  printf("osao_minimal_c: %d particles, %d frames in %s/\n", COUNT, frames, directory);
  return 0;
}
