/* osao-lammps: Debian's `lmp` with the `osao` fix style added.
 *
 *   osao-lammps -in in.melt              mpirun -n 4 osao-lammps -in in.melt -var x 2
 *
 * It takes every argument that lmp takes and behaves the same way (it is LAMMPS's own main
 * with the style added): Debian's LAMMPS has no PLUGIN package, so the style goes into the style
 * map each time LAMMPS builds one: at start, and again at every `clear`, which throws the old
 * map away with everything else (stock decks such as hugoniostat set up fix osao after a clear). */
#include "comm.h"
#include "fix_osao.h"
#include "huge_pages.h"
#include "input.h"
#include "lammps.h"
#include "modify.h"

#include <dlfcn.h>
#include <mpi.h>

#include <cstdio>

using namespace LAMMPS_NS;

namespace {
Fix *create_fix_osao(LAMMPS *lmp, int narg, char **arg)
{
  return new FixOSAO(lmp, narg, arg);
}
}    // namespace

namespace {
bool created_here = false;    // whether liblammps's calls of create() come to the one below
}

/* LAMMPS::create() builds Modify, and with it the fix style map, both when LAMMPS starts and at
 * `clear`. Debian's liblammps calls it through its PLT, so this definition in the program takes
 * those calls (ELF interposition); it runs the library's own create() and adds the style. A
 * LAMMPS linked with -Bsymbolic-functions (or LTO) calls its own directly: then main's
 * registration below is all there is, and a warning says that `clear` forgets the style. */
void LAMMPS::create()
{
  using Create = void (*)(LAMMPS *);
  static const auto library_create =
      reinterpret_cast<Create>(dlsym(RTLD_NEXT, "_ZN9LAMMPS_NS6LAMMPS6createEv"));
  if (library_create == nullptr) {
    std::fprintf(stderr, "osao-lammps: LAMMPS::create() not found in liblammps: %s\n", dlerror());
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  library_create(this);
  (*modify->fix_map)["osao"] = &create_fix_osao;
  created_here = true;
}

int main(int argc, char **argv)
{
  // Huge pages for malloc'd memory (render/huge_pages.h): llvmpipe draws 2-3x faster, and
  // LAMMPS's own loop ran 14 % faster at 31,104 atoms (bench/RESULTS.md). Before MPI_Init.
  osao::restart_with_huge_pages(argv);
  MPI_Init(&argc, &argv);
  MPI_Comm comm = MPI_COMM_WORLD;
  auto *lammps = new LAMMPS(argc, argv, comm);
  (*lammps->modify->fix_map)["osao"] = &create_fix_osao;
  if (!created_here && lammps->comm->me == 0)
    std::fprintf(stderr, "osao-lammps: WARNING: this liblammps builds its style maps without "
                         "osao-lammps: after a `clear`, fix osao is unknown\n");
  lammps->input->file();
  delete lammps;
  MPI_Barrier(comm);
  MPI_Finalize();
  return 0;
}
