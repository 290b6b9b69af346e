// Writes a generated scene as a LAMMPS text dump (id type x y z), so that osao-render, LAMMPS
// (`rerun`, `read_dump`) and other tools can be given the very same atoms.
// Usage: write_scene fcc|random|protein|nial|capsid|droplets|laser|laser_long [N] FILE
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "ao_scenes.h"
#include "scenes.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(
        stderr,
        "usage: write_scene fcc|random|protein|nial|capsid|droplets|laser|laser_long [N] FILE\n");
    return 2;
  }
  std::string kind = argv[1], file = argv[argc - 1];
  size_t n = argc > 3 ? std::strtoull(argv[2], nullptr, 10) : 500000;
  osao::scenes::Scene s;
  try {
    if (kind == "fcc")
      s = osao::scenes::fcc_block(n);
    else if (kind == "random")
      s = osao::scenes::random_gas(n);
    else if (kind == "protein")
      s = osao::scenes::protein_globule();
    else if (kind == "nial")
      s = osao::scenes::nial_slab_with_void();
    else if (kind == "capsid")
      s = osao::scenes::capsid_shell();
    else if (kind == "droplets")
      s = osao::scenes::droplet_slab();
    else if (kind == "laser")
      s = osao::scenes::laser_plume(n, 1);
    else if (kind == "laser_long")
      s = osao::scenes::laser_plume(n, 4);
    else {
      std::fprintf(stderr, "write_scene: unknown scene '%s'\n", kind.c_str());
      return 2;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "write_scene: %s\n", e.what());
    return 2;
  }
  FILE* f = std::fopen(file.c_str(), "w");
  if (!f) {
    std::perror(file.c_str());
    return 1;
  }
  std::fprintf(f, "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n%zu\nITEM: BOX BOUNDS", s.count());
  for (int a = 0; a < 3; ++a) std::fprintf(f, " %s", s.box.periodic[a] ? "pp" : "ff");
  std::fprintf(f, "\n");
  for (int a = 0; a < 3; ++a) std::fprintf(f, "%.9g %.9g\n", s.box.lo[a], s.box.hi[a]);
  std::fprintf(f, "ITEM: ATOMS id type x y z\n");
  for (size_t i = 0; i < s.count(); ++i)
    std::fprintf(f, "%zu %d %.7g %.7g %.7g\n", i + 1, s.type[i], s.position[3 * i],
                 s.position[3 * i + 1], s.position[3 * i + 2]);
  return std::fclose(f) == 0 ? 0 : 1;
}
