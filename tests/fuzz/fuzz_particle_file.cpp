// libFuzzer target: bytes as a particle file (LAMMPS dump, XYZ, data file, .gro, PDB, .xtc, .trr,
// DCD: the reader tells them by content) through the reader, then every
// frame read through the pack pass with its box (wrap, skip, splat). Any outcome but a
// ParseError (a crash, a hang, another exception, undefined behaviour under the sanitizers) is a
// bug.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "particles.h"
#include "tools/particle_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // The reader takes a path: one scratch file per process, rewritten for each input.
  static const std::string path = "/tmp/osao-fuzz-" + std::to_string(getpid()) + ".dump";
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    osao::ParticleFileReader reader(path);
    osao::ParticleFrame frame;
    std::vector<osao::Sphere> spheres;
    osao::DensityVolume volume;
    while (reader.next(frame)) {
      const osao::ParticleView view = osao::particle_view(frame);
      const osao::Box* box = frame.has_box ? &frame.box : nullptr;
      osao::PackCounts counts;
      osao::Bounds bounds =
          osao::pack_spheres(view, osao::Appearance{}, spheres, nullptr, 1, nullptr, box, &counts);
      // The volume over the box (or the bounds), as the frame pipeline builds it; few voxels, so
      // that the time goes to the reader.
      osao::Box domain = box ? *box : osao::Box{};
      if (!box && !bounds.empty()) domain.lo = bounds.lo, domain.hi = bounds.hi;
      volume.grid = osao::make_volume_grid(domain, 0.5, {12, 12, 12});
      osao::pack_spheres(view, osao::Appearance{}, spheres, &volume, 1, nullptr, box);
    }
  } catch (const osao::ParseError&) {
  }
  return 0;
}
