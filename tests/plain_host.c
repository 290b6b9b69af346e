/* A simulation as a C host writes one, for the faults that take a whole process: a limit on
 * threads, a closed pipe on its stdout, an exit without osao_finalize (tests/test_faults.cpp).
 *
 *   plain_host DECK STEPS [MS [exit]]
 *
 * Renders STEPS steps of a drifting lattice, MS milliseconds apart, with the deck in file DECK;
 * prints every error or warning on stderr ("osao status N: ...") and then "finalize N"; with
 * `exit` it returns from main without osao_finalize. Exits 0 unless osao_initialize failed. */
#include <osao/osao.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

enum { kEdge = 6, kAtoms = kEdge * kEdge * kEdge };

static void said(osao_status status, const char* message, void* user) {
  (void)user;
  fprintf(stderr, "osao status %d: %s\n", (int)status, message);
}

int main(int argc, char** argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: plain_host DECK STEPS [MS [exit]]\n");
    return 2;
  }
  const int steps = atoi(argv[2]), ms = argc > 3 ? atoi(argv[3]) : 0;
  const int finalize = !(argc > 4 && strcmp(argv[4], "exit") == 0);
  static double xyz[kAtoms][3];
  static int32_t type[kAtoms];
  for (int i = 0; i < kAtoms; ++i) {
    xyz[i][0] = 0.5 + i % kEdge, xyz[i][1] = 0.5 + (i / kEdge) % kEdge;
    xyz[i][2] = 0.5 + i / (kEdge * kEdge), type[i] = 1 + i % 2;
  }
  osao_particles p;
  memset(&p, 0, sizeof p);
  p.count = kAtoms, p.real = OSAO_FLOAT64, p.position_stride = 3 * sizeof(double);
  p.x = &xyz[0][0], p.y = &xyz[0][1], p.z = &xyz[0][2], p.type = type, p.type_stride = 4;
  const osao_box box = {{0, 0, 0}, {kEdge, kEdge, kEdge}, {1, 1, 1}};
  osao_context* context = NULL;
  if (osao_initialize(argv[1], NULL, OSAO_NO_MPI, &context) != OSAO_OK) {
    fprintf(stderr, "plain_host: %s\n", osao_last_error(NULL));
    return 1;
  }
  osao_set_error_callback(context, said, NULL);
  for (int step = 0; step < steps; ++step) {
    for (int i = 0; i < kAtoms; ++i) xyz[i][0] += 0.02 * (i % 3 - 1);
    osao_execute(context, step, 0.01 * step, &p, &box);
    if (ms) usleep(ms * 1000);
  }
  if (finalize) fprintf(stderr, "finalize %d\n", (int)osao_finalize(context));
  return 0;
}
