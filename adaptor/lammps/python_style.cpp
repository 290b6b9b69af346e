/* _lammps_style.so: fix osao for LAMMPS's Python module (python3-lammps). osao.lammps loads it
 * with RTLD_GLOBAL before liblammps, so that its LAMMPS::create() (create_hook.cpp) takes
 * liblammps's calls; these functions are what osao.lammps calls through ctypes. */
#include "create_hook.h"

#define OSAO_PYTHON_API extern "C" __attribute__((visibility("default")))

OSAO_PYTHON_API int osao_lammps_creates_seen()
{
  return osao_lammps::creates_seen();
}

/* `lmp` is the LAMMPS* handle of a lammps.lammps object (its .lmp). */
OSAO_PYTHON_API void osao_lammps_add_style(void *lmp)
{
  osao_lammps::add_style(static_cast<LAMMPS_NS::LAMMPS *>(lmp));
}

OSAO_PYTHON_API int osao_lammps_has_style(void *lmp)
{
  return osao_lammps::has_style(static_cast<LAMMPS_NS::LAMMPS *>(lmp)) ? 1 : 0;
}
