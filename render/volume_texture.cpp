#include "volume_texture.h"

#include <algorithm>
#include <cmath>

namespace osao {

glm::mat4 world_to_texture(const VolumeGrid& g) {
  auto dims = g.dims();
  glm::mat4 m(1.0f);
  for (int a = 0; a < 3; ++a) {
    m[a][a] = float(1 / (g.voxel[a] * dims[a]));
    m[3][a] = float((g.border[a] - g.lo[a] / g.voxel[a]) / dims[a]);
  }
  return m;
}

VolumeTexture::VolumeTexture() : splat_spheres_(make_buffer()), splat_sums_(make_buffer()) {}

void VolumeTexture::upload_later(const DensityVolume* volume) {
  grid_ = volume->grid;
  has_ = true;
  later_ = volume;
}

GLuint VolumeTexture::texture() {
  if (later_) upload(*later_);
  return texture_.get();
}

void VolumeTexture::allocate(const VolumeGrid& grid) {
  auto dims = grid.dims();
  auto old = texture_grid_.dims();
  if (!texture_ || dims != old || grid.levels != texture_grid_.levels) {
    texture_ = make_texture(GL_TEXTURE_3D);
    glTextureStorage3D(texture_.get(), grid.levels, GL_R32F, dims[0], dims[1], dims[2]);
    glTextureParameteri(texture_.get(), GL_TEXTURE_MIN_FILTER,
                        grid.levels > 1 ? GL_LINEAR_MIPMAP_NEAREST : GL_LINEAR);
    glTextureParameteri(texture_.get(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(texture_.get(), GL_TEXTURE_MAX_LEVEL, grid.levels - 1);
  }
  // Periodic axes repeat, so a particle at a face is occluded by its neighbours across it.
  // Elsewhere the volume ends in empty voxels; with a pyramid, coarse levels hold density up to
  // their edge, so reads beyond it must be zero (the border colour), not the edge voxel.
  const GLenum wrap[3] = {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R};
  const GLenum outside = grid.levels > 1 ? GL_CLAMP_TO_BORDER : GL_CLAMP_TO_EDGE;
  const float zero[4] = {0, 0, 0, 0};
  glTextureParameterfv(texture_.get(), GL_TEXTURE_BORDER_COLOR, zero);
  for (int a = 0; a < 3; ++a)
    glTextureParameteri(texture_.get(), wrap[a], grid.periodic[a] ? GL_REPEAT : outside);
  grid_ = texture_grid_ = grid;
  has_ = true;
}

void VolumeTexture::upload(const DensityVolume& volume) {
  allocate(volume.grid);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (int l = 0; l < volume.grid.levels; ++l) {
    auto d = volume.grid.level_dims(l);
    glTextureSubImage3D(texture_.get(), l, 0, 0, 0, d[0], d[1], d[2], GL_RED, GL_FLOAT,
                        volume.level(l).data());
  }
  check_gl("volume upload");
  later_ = nullptr;
}

// Fixed-point units per unit of density: resolves 1e-6 of a voxel's volume, and a voxel may
// hold up to 4096 times its volume (far beyond any packing, for g up to ~5000).
constexpr float kFixedScale = 1 << 20;

void VolumeTexture::build(const Sphere* spheres, size_t count, const VolumeGrid& grid, float g) {
  // The sums are one shader storage block, which a GL may hold to as little as 16 MB (llvmpipe:
  // 128 MB): the automatic grid of a box of millions of particles with `cone_levels 7` passes it.
  GLint64 block = 0;
  glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &block);
  const double sums = double(grid.size()) * sizeof(uint32_t);
  if (block > 0 && sums > double(block))
    throw std::runtime_error(
        "`volume_gen gpu`: the density volume (" + std::to_string(grid.size()) + " voxels, " +
        std::to_string(int(sums / (1 << 20))) + " MB of sums) is larger than this OpenGL's " +
        "largest shader storage block (" + std::to_string(int(block >> 20)) +
        " MB); write `volume_gen cpu`, a coarser `voxel`, or fewer `cone_levels`");
  later_ = nullptr;
  allocate(grid);
  size_t bytes = std::max<size_t>(count * sizeof(Sphere), sizeof(Sphere));
  glNamedBufferData(splat_spheres_.get(), bytes, nullptr, GL_STREAM_DRAW);
  if (count) glNamedBufferSubData(splat_spheres_.get(), 0, count * sizeof(Sphere), spheres);
  glNamedBufferData(splat_sums_.get(), grid.size() * sizeof(uint32_t), nullptr, GL_STREAM_DRAW);
  const uint32_t zero = 0;
  glClearNamedBufferData(splat_sums_.get(), GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, splat_spheres_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, splat_sums_.get());

  splat_.dispatch(grid, count, g, kFixedScale);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  resolve_.dispatch(texture_.get(), grid, kFixedScale);
  glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
  downsample_.dispatch(texture_.get(), grid);
  glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT | GL_TEXTURE_UPDATE_BARRIER_BIT);
  check_gl("GPU volume");
}

VolumeData VolumeTexture::read(int level) {
  const bool exists = has_ && level >= 0 && level < grid_.levels;
  VolumeData v(exists ? grid_.size(level) : 0);
  if (!v.empty())
    glGetTextureImage(texture(), level, GL_RED, GL_FLOAT, GLsizei(v.size() * sizeof(float)),
                      v.data());
  return v;
}

}  // namespace osao
