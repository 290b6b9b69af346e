/* osao-lammps: Debian's `lmp` with the `osao` fix style added.
 *
 *   osao-lammps -in in.melt              mpirun -n 4 osao-lammps -in in.melt -var x 2
 *
 * It takes every argument that lmp takes and behaves the same way (it is LAMMPS's own main
 * with the style added): Debian's LAMMPS has no PLUGIN package, so the program's
 * LAMMPS::create() (create_hook.cpp) adds the style each time LAMMPS builds its style maps, at
 * start and at every `clear` (stock decks such as hugoniostat set up fix osao after a clear). */
#include "comm.h"
#include "create_hook.h"
#include "input.h"
#include "lammps.h"
#include "osao/osao_process.h"

#include <mpi.h>

#include <cstdio>

using namespace LAMMPS_NS;

int main(int argc, char **argv)
{
  osao_restart_with_huge_pages(argv);    // before MPI_Init (osao/osao_process.h says why)
  MPI_Init(&argc, &argv);
  MPI_Comm comm = MPI_COMM_WORLD;
  auto *lammps = new LAMMPS(argc, argv, comm);
  osao_lammps::add_style(lammps);
  if (osao_lammps::creates_seen() == 0 && lammps->comm->me == 0)
    std::fprintf(stderr, "osao-lammps: WARNING: this liblammps builds its style maps without "
                         "osao-lammps: after a `clear`, fix osao is unknown\n");
  lammps->input->file();
  delete lammps;
  MPI_Barrier(comm);
  MPI_Finalize();
  return 0;
}
