/* LAMMPS::create(), taking liblammps's calls so that every style map has fix osao
 * (create_hook.h says when it does). */
#include "create_hook.h"

#include "fix_osao.h"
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
int creates = 0;    // LAMMPS::create() calls that came here
}    // namespace

/* Called by LAMMPS's constructor and by `clear`: the library's own, then the style. */
void LAMMPS::create()
{
  using Create = void (*)(LAMMPS *);
  static const auto library_create =
      reinterpret_cast<Create>(dlsym(RTLD_NEXT, "_ZN9LAMMPS_NS6LAMMPS6createEv"));
  if (library_create == nullptr) {
    // Nothing else can build LAMMPS's classes: the run cannot go on.
    std::fprintf(stderr, "osao: LAMMPS::create() not found in liblammps: %s\n", dlerror());
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  library_create(this);
  osao_lammps::add_style(this);
  ++creates;
}

namespace osao_lammps {
void add_style(LAMMPS *lmp)
{
  (*lmp->modify->fix_map)["osao"] = &create_fix_osao;
}

bool has_style(LAMMPS *lmp)
{
  return lmp->modify->fix_map->count("osao") != 0;
}

int creates_seen()
{
  return creates;
}
}    // namespace osao_lammps
