// The density volume as the GL passes read it: a 3D R32F texture with its mip pyramid,
// trilinear, repeating on periodic axes and reading zero beyond the others. Filled by an upload
// of a CPU-built volume (at once, or when a GL pass first needs one that the CPU holds) or built
// on the GPU from spheres (compute shaders, fixed-point atomics).
#pragma once

#include <cstddef>

#include <glm/glm.hpp>

#include "density_volume.h"
#include "frame.h"
#include "gl.h"
#include "gl_programs.h"

namespace osao {

// World position to texture coordinate of `grid`'s volume: p * m[a][a] + m[3][a] on axis a.
glm::mat4 world_to_texture(const VolumeGrid& grid);

class VolumeTexture {
 public:
  VolumeTexture();

  // `volume` into the texture now.
  void upload(const DensityVolume& volume);
  // `volume` (kept by the caller, unchanged until the next call here) into the texture when a
  // GL pass first asks for it: a frame the CPU shades never does.
  void upload_later(const DensityVolume* volume);
  // Built on the GPU from `count` spheres, each splatting g times its volume.
  void build(const Sphere* spheres, size_t count, const VolumeGrid& grid, float g);
  void drop() { has_ = false, later_ = nullptr; }

  bool has() const { return has_; }
  const VolumeGrid& grid() const { return grid_; }
  GLuint texture();            // the texture, uploaded first if upload_later left it behind
  VolumeData read(int level);  // a mip level as the GPU holds it (tests); empty if none

 private:
  void allocate(const VolumeGrid& grid);

  GlTexture texture_;
  VolumeGrid grid_;          // the volume's
  VolumeGrid texture_grid_;  // what texture_ was allocated for
  bool has_ = false;
  const DensityVolume* later_ = nullptr;  // upload_later's, not yet uploaded
  SplatProgram splat_;
  ResolveProgram resolve_;
  DownsampleProgram downsample_;
  GlBuffer splat_spheres_, splat_sums_;
};

}  // namespace osao
