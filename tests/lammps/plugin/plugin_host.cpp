/* plugin_host PLUGIN.so [lmp arguments]: Debian's LAMMPS with `plugin load PLUGIN.so` done
 * before the input is read, the way the PLUGIN package's loader does it: dlopen the file, call
 * its lammpsplugin_init with a registration function, which checks what the plugin says of
 * itself and enters the style in the style map. Nothing of osao is linked into this program:
 * the fix comes from the plugin alone. */
#include "lammpsplugin.h"

#include "input.h"
#include "lammps.h"
#include "modify.h"

#include <mpi.h>

#include <dlfcn.h>

#include <cstdio>
#include <cstring>

using namespace LAMMPS_NS;

namespace {
int registered = 0;

void register_plugin(lammpsplugin_t* plugin, void* ptr) {
  auto* lmp = static_cast<LAMMPS*>(ptr);
  if (std::strcmp(plugin->version, lmp->version) != 0 || std::strcmp(plugin->style, "fix") != 0 ||
      !plugin->creator.v2 || !plugin->handle) {
    std::fprintf(stderr, "plugin_host: bad plugin record: version '%s' (LAMMPS '%s'), style '%s'\n",
                 plugin->version, lmp->version, plugin->style);
    return;
  }
  (*lmp->modify->fix_map)[plugin->name] = reinterpret_cast<Modify::FixCreator>(plugin->creator.v2);
  std::printf("plugin_host: loaded %s style %s (%s)\n", plugin->style, plugin->name, plugin->info);
  ++registered;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: plugin_host PLUGIN.so [lmp arguments]\n");
    return 2;
  }
  const char* path = argv[1];
  void* handle = dlopen(path, RTLD_NOW | RTLD_GLOBAL);
  if (!handle) {
    std::fprintf(stderr, "plugin_host: %s\n", dlerror());
    return 1;
  }
  auto init = reinterpret_cast<lammpsplugin_initfunc>(dlsym(handle, "lammpsplugin_init"));
  if (!init) {
    std::fprintf(stderr, "plugin_host: %s has no lammpsplugin_init\n", path);
    return 1;
  }
  MPI_Init(&argc, &argv);
  argv[1] = argv[0];  // LAMMPS sees the remaining arguments
  auto* lammps = new LAMMPS(argc - 1, argv + 1, MPI_COMM_WORLD);
  init(lammps, handle, reinterpret_cast<void*>(&register_plugin));
  if (registered != 1) {
    std::fprintf(stderr, "plugin_host: %s registered %d styles, expected 1\n", path, registered);
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  lammps->input->file();
  delete lammps;
  MPI_Finalize();
  return 0;
}
