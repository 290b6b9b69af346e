/* osao-lammps: Debian's `lmp` with the `osao` fix style added.
 *
 *   osao-lammps -in in.melt              mpirun -n 4 osao-lammps -in in.melt -var x 2
 *
 * It takes every argument that lmp takes and behaves the same way (it is LAMMPS's own main
 * with one line more): Debian's LAMMPS has no PLUGIN package, so the style is registered in
 * the style map before the input is read. */
#include "fix_osao.h"
#include "huge_pages.h"
#include "input.h"
#include "lammps.h"
#include "modify.h"

#include <mpi.h>

using namespace LAMMPS_NS;

namespace {
Fix *create_fix_osao(LAMMPS *lmp, int narg, char **arg)
{
  return new FixOSAO(lmp, narg, arg);
}
}    // namespace

int main(int argc, char **argv)
{
  // Huge pages for malloc'd memory (render/huge_pages.h): llvmpipe draws 2-3x faster, and
  // LAMMPS's own loop ran 14 % faster at 31,104 atoms (bench/RESULTS.md). Before MPI_Init.
  osao::restart_with_huge_pages(argv);
  MPI_Init(&argc, &argv);
  MPI_Comm comm = MPI_COMM_WORLD;
  auto *lammps = new LAMMPS(argc, argv, comm);
  (*lammps->modify->fix_map)["osao"] = &create_fix_osao;
  lammps->input->file();
  delete lammps;
  MPI_Barrier(comm);
  MPI_Finalize();
  return 0;
}
