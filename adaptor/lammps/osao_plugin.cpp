/* osaoplugin.so: fix osao for a LAMMPS built with the PLUGIN package.
 *
 *   plugin load osaoplugin.so
 *   fix viz all osao 100 frames/melt.*.png size 1280 720
 *
 * LAMMPS calls lammpsplugin_init once when it loads the file; it registers one fix style. */
#include "lammpsplugin.h"

#include "fix_osao.h"
#include "lammps.h"

#if __has_include("version.h")
#include "version.h"
#endif

using namespace LAMMPS_NS;

namespace {
Fix *create_fix_osao(LAMMPS *lmp, int narg, char **arg)
{
  return new FixOSAO(lmp, narg, arg);
}
}    // namespace

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  lammpsplugin_t plugin{};
#ifdef LAMMPS_VERSION
  plugin.version = LAMMPS_VERSION;    // LAMMPS warns when it was built from other sources
#else
  plugin.version = static_cast<LAMMPS *>(lmp)->version;
#endif
  plugin.style = "fix";
  plugin.name = "osao";
  plugin.info = "fix osao: in-situ ambient-occlusion images (see osao's docs/lammps.md)";
  plugin.author = "the osao developers";
  plugin.creator.v2 = reinterpret_cast<lammpsplugin_factory2 *>(&create_fix_osao);
  plugin.handle = handle;
  reinterpret_cast<lammpsplugin_regfunc>(regfunc)(&plugin, lmp);
}
