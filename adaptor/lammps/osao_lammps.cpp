/* osao-lammps: Debian's `lmp` with the `osao` fix style added.
 *
 *   osao-lammps -in in.melt              mpirun -n 4 osao-lammps -in in.melt -var x 2
 *
 * It takes every argument that lmp takes and behaves the same way (it is LAMMPS's own main
 * with the style added), also built against a LAMMPS from source (docs/lammps.md, "Your own
 * LAMMPS build"). Debian's LAMMPS has no PLUGIN package, so the program's
 * LAMMPS::create() (create_hook.cpp) adds the style each time LAMMPS builds its style maps, at
 * start and at every `clear` (stock decks such as hugoniostat set up fix osao after a clear). */
#include "comm.h"
#include "create_hook.h"
#include "input.h"
#include "lammps.h"
#include "osao/osao_process.h"
#include "timer.h"

#include <mpi.h>
#include <signal.h>
#include <unistd.h>

#include <cstdio>

// The one difference between LAMMPS versions that osao's code meets. LAMMPS since 2023
// (exceptions.h) reports an error by throwing, once it has printed it, and its main catches;
// Debian's 29 Sep 2021, built without LAMMPS_EXCEPTIONS, ends the process in error->all itself.
#if __has_include("exceptions.h")
#include "exceptions.h"
#define OSAO_LAMMPS_THROWS 1
#endif

using namespace LAMMPS_NS;

namespace {
// SIGTERM (a batch system's walltime, `kill`): killed by it, a run leaves fix osao's movie
// hidden as a temporary and its stream's lock. Caught in a run of one process, the run stops at
// its next step as at a `timer timeout` (LAMMPS's own check, every step), the script goes on and
// ends, and fix osao finishes its frames and movie as at any end. A second SIGTERM ends the
// process at once. Several ranks are left to the default: each would stop at its own step.
Timer *volatile timer_to_stop = nullptr;
volatile sig_atomic_t terminated = 0;

extern "C" void on_terminate(int signal)
{
  if (terminated || !timer_to_stop) {
    ::signal(signal, SIG_DFL);
    raise(signal);
    return;
  }
  terminated = 1;
  timer_to_stop->force_timeout();
  const char message[] = "\nosao-lammps: SIGTERM: the run stops at its next step (as at a timer "
                         "timeout), fix osao finishes its frames and movie; again to stop at "
                         "once\n";
  [[maybe_unused]] const ssize_t n = write(STDERR_FILENO, message, sizeof message - 1);
}

void stop_runs_at_sigterm(LAMMPS *lammps, MPI_Comm comm)
{
  int size = 0;
  MPI_Comm_size(comm, &size);
  struct sigaction old {};
  sigaction(SIGTERM, nullptr, &old);
  if (size != 1 || old.sa_handler == SIG_IGN) return;
  timer_to_stop = lammps->timer;
  struct sigaction a {};
  a.sa_handler = on_terminate;
  a.sa_flags = SA_RESTART;
  sigemptyset(&a.sa_mask);
  sigaction(SIGTERM, &a, nullptr);
}

void run(int argc, char **argv, MPI_Comm comm)
{
  auto *lammps = new LAMMPS(argc, argv, comm);
  osao_lammps::add_style(lammps);
  stop_runs_at_sigterm(lammps, comm);
  if (osao_lammps::creates_seen() == 0 && lammps->comm->me == 0)
    std::fprintf(stderr, "osao-lammps: WARNING: this liblammps builds its style maps without "
                         "osao-lammps: after a `clear`, fix osao is unknown\n");
  lammps->input->file();
  timer_to_stop = nullptr;    // from here a SIGTERM ends the process
  delete lammps;
}
}    // namespace

int main(int argc, char **argv)
{
  osao_restart_with_huge_pages(argv);    // before MPI_Init (osao/osao_process.h says why)
  MPI_Init(&argc, &argv);
  MPI_Comm comm = MPI_COMM_WORLD;
#ifdef OSAO_LAMMPS_THROWS
  try {
    run(argc, argv, comm);
  } catch (LAMMPSAbortException &e) {    // error->one, or an error in one of -partition's worlds
    MPI_Abort(e.get_universe(), 1);
  } catch (LAMMPSException &) {    // error->all: every rank is here
    MPI_Barrier(comm);
    MPI_Finalize();
    return 1;
  }
#else
  run(argc, argv, comm);
#endif
  MPI_Barrier(comm);
  MPI_Finalize();
  return 0;
}
