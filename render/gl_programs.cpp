#include "gl_programs.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "cpu/contact.h"
#include "transparency.h"

namespace osao {

namespace {

// The volume's sampler and the AO block, where the program reads them.
void bind_ao(Program& p) {
  const GLint density = p.uniform("density");
  if (density >= 0) glProgramUniform1i(p.get(), density, GLint(kDensityUnit));
  const GLuint block = glGetUniformBlockIndex(p.get(), "AoParams");
  if (block != GL_INVALID_INDEX) glUniformBlockBinding(p.get(), block, kAoBlockBinding);
}

}  // namespace

RayLocations::RayLocations(const Program& p)
    : view(p.uniform("view")),
      projection(p.uniform("projection")),
      perspective(p.uniform("perspective")),
      pixel_size(p.uniform("pixel_to_view_scale")),
      pixel_offset(p.uniform("pixel_to_view_offset")),
      center_plane(p.uniform("center_plane")) {}

void RayLocations::set(const Program& p, const RayUniforms& ray) const {
  const GLuint id = p.get();
  glProgramUniformMatrix4fv(id, view, 1, GL_FALSE, &ray.view[0][0]);
  glProgramUniformMatrix4fv(id, projection, 1, GL_FALSE, &ray.projection[0][0]);
  glProgramUniform1i(id, perspective, ray.perspective);
  glProgramUniform2f(id, pixel_size, ray.pixel_size, ray.pixel_size);
  glProgramUniform2f(id, pixel_offset, ray.pixel_offset.x, ray.pixel_offset.y);
  glProgramUniform1f(id, center_plane, ray.center_plane);
}

LightLocations::LightLocations(const Program& p)
    : key_dir(p.uniform("key_dir")),
      fill_dir(p.uniform("fill_dir")),
      back_dir(p.uniform("back_dir")),
      key_half(p.uniform("key_half")),
      strength(p.uniform("light_strength")),
      shiny(p.uniform("shiny")) {}

void LightLocations::set(const Program& p, const Lights& L) const {
  const GLuint id = p.get();
  glProgramUniform3fv(id, key_dir, 1, L.key);
  glProgramUniform3fv(id, fill_dir, 1, L.fill);
  glProgramUniform3fv(id, back_dir, 1, L.back);
  glProgramUniform3fv(id, key_half, 1, L.key_half);
  glProgramUniform3fv(id, strength, 1, L.strength);
  glProgramUniform1f(id, shiny, L.shiny);
}

RayUniforms ray_uniforms(const Camera& camera, const glm::mat4& projection, int width, int height) {
  RayUniforms r;
  r.view = camera.view_matrix();
  r.projection = projection;
  r.perspective = camera.projection == Projection::perspective;
  r.pixel_size = float(camera.pixel_size);
  r.pixel_offset = glm::vec2(-float((width / 2 + 0.5) * camera.pixel_size),
                             -float((height / 2 + 0.5) * camera.pixel_size));
  r.center_plane = float(camera.distance);
  return r;
}

VisibilityProgram::VisibilityProgram(Primitive primitive) {
  switch (primitive) {
    case Primitive::sphere:
      program_ = Program({{GL_VERTEX_SHADER, {"sphere.vert"}},
                          {GL_FRAGMENT_SHADER, {"impostor.glsl", "sphere.frag"}}});
      break;
    case Primitive::ellipsoid:
      program_ = Program({{GL_VERTEX_SHADER, {"ellipsoid.glsl", "ellipsoid.vert"}},
                          {GL_FRAGMENT_SHADER, {"impostor.glsl", "ellipsoid.frag"}}});
      break;
    case Primitive::bond:
      program_ = Program({{GL_VERTEX_SHADER, {"bond.glsl", "bond.vert"}},
                          {GL_FRAGMENT_SHADER, {"impostor.glsl", "bond.frag"}}});
      break;
  }
  ray_ = RayLocations(program_);
}

void set_contact_grid(const Program& p, const ContactGrid& g, float range) {
  const GLuint id = p.get();
  glProgramUniform3i(id, p.uniform("contact_first"), g.first[0], g.first[1], g.first[2]);
  glProgramUniform1f(id, p.uniform("contact_inv_cell"), g.inv_cell);
  glProgramUniform3i(id, p.uniform("contact_counts"), g.n[0], g.n[1], g.n[2]);
  glProgramUniform1i(id, p.uniform("contact_span"), kContactSpan);
  glProgramUniform1f(id, p.uniform("contact_range"), range);
  glProgramUniform1f(id, p.uniform("contact_fade"), kContactFade);
}

ShadeProgram::ShadeProgram(AoMode ao, bool ellipsoids, bool bonds, ShadePass pass,
                           ContactSource contact) {
  const bool transparent = pass != ShadePass::opaque;
  static const char* const kDefines[kAoModes] = {"AO_OFF", "AO_FRAGMENT", "AO_VERTEX",
                                                 "AO_FRAGMENT_CONES", "AO_VERTEX_CONES"};
  std::vector<std::string> defines = {kDefines[int(ao)]};
  if (ellipsoids) defines.push_back("ELLIPSOIDS");
  std::vector<std::string> files = {"lighting.glsl", "ao_shared.h", "ambient.glsl", "impostor.glsl",
                                    "ellipsoid.glsl"};
  if (bonds) defines.push_back("BONDS"), files.push_back("bond.glsl");
  if (contact != ContactSource::none) {
    defines.push_back(contact == ContactSource::lists ? "CONTACT_LISTS" : "CONTACT_GRID");
    files.push_back("contact.glsl");
  }
  files.push_back("shade.frag");
  if (transparent) {
    // transparency.h's fixed point, in the shader's words.
    auto constant = [](const char* name, double v) {
      return std::string(name) + " " + std::to_string(v);
    };
    defines.insert(defines.end(), {"TRANSPARENT", constant("kWeightUnit", kWeightUnit),
                                   constant("kRevealUnit", kRevealUnit),
                                   "kLayerBins " + std::to_string(kLayerBins)});
    if (pass == ShadePass::span) defines.push_back("SPAN");
    if (pass == ShadePass::layers) defines.push_back("LAYERS");
  }
  program_ =
      Program({{GL_VERTEX_SHADER, !transparent ? std::vector<std::string>{"fullscreen.vert"}
                                  : bonds      ? std::vector<std::string>{"bond.glsl", "bond.vert"}
                                               : std::vector<std::string>{"sphere.vert"}},
               {GL_FRAGMENT_SHADER, files}},
              defines);
  picture_height_ = program_.uniform("picture_height");
  contact_strength_ = program_.uniform("contact_strength");
  contact_share_ = program_.uniform("contact_share");
  if (transparent)
    glProgramUniform1i(program_.get(), program_.uniform("opaque_depth"), GLint(kOpaqueDepthUnit));
  if (pass == ShadePass::sums)
    glProgramUniform1i(program_.get(), program_.uniform("depths"), GLint(kTransparentDepthsUnit));
  ray_ = RayLocations(program_);
  lights_ = LightLocations(program_);
  ao_gain_ = program_.uniform("ao_gain");
  view_to_world_ = program_.uniform("view_to_world");
  view_to_texture_ = program_.uniform("view_to_texture");
  shade_ = program_.uniform("shade");
  glProgramUniform1i(program_.get(), program_.uniform("ids"), GLint(kIdsUnit));
  bind_ao(program_);
}

void ShadeProgram::set_lights(const Lights& lights) {
  lights_.set(program_, lights);
  glProgramUniform1f(program_.get(), ao_gain_, lights.ao_gain);
}

void ShadeProgram::set_view(const glm::mat4& view_to_world, const glm::mat4& view_to_texture,
                            int shade) {
  const GLuint id = program_.get();
  glProgramUniformMatrix4fv(id, view_to_world_, 1, GL_FALSE, &view_to_world[0][0]);
  glProgramUniformMatrix4fv(id, view_to_texture_, 1, GL_FALSE, &view_to_texture[0][0]);
  glProgramUniform1i(id, shade_, shade);
}

void ShadeProgram::set_contact(float strength, float share) {
  glProgramUniform1f(program_.get(), contact_strength_, strength);
  glProgramUniform1f(program_.get(), contact_share_, share);
}

void ShadeProgram::set_picture_height(int height) {
  glProgramUniform1i(program_.get(), picture_height_, height);
}

SphereAoProgram::SphereAoProgram()
    : program_({{GL_COMPUTE_SHADER, {"ao_shared.h", "ambient.glsl", "sphere_ao.comp"}}},
               {"AO_VERTEX_CONES"}) {
  count_ = program_.uniform("count");
  first_ = program_.uniform("first");
  // 18, the count of ambient.glsl's axis_cones, as a uniform: llvmpipe unrolls a loop of known
  // count and inlines the texture fetch at every one of its call sites.
  glProgramUniform1i(program_.get(), program_.uniform("axis_cone_count"), 18);
  bind_ao(program_);
}

void SphereAoProgram::dispatch(size_t count, size_t first, size_t groups) {
  glProgramUniform1ui(program_.get(), count_, GLuint(count));
  glProgramUniform1ui(program_.get(), first_, GLuint(first));
  program_.use();
  glDispatchCompute(GLuint(groups), 1, 1);
}

ContactGridProgram::ContactGridProgram() : program_({{GL_COMPUTE_SHADER, {"contact_grid.comp"}}}) {
  stage_ = program_.uniform("stage");
  first_ = program_.uniform("first");
}

void ContactGridProgram::set(const ContactGrid& g, size_t count, size_t halo_count) {
  set_contact_grid(program_, g, 0);  // the lattice (the search's range and fade: not read here)
  const GLuint id = program_.get();
  glProgramUniform1ui(id, program_.uniform("count"), GLuint(count));
  glProgramUniform1ui(id, program_.uniform("halo_count"), GLuint(halo_count));
  glProgramUniform1ui(id, program_.uniform("cells"), GLuint(g.cells()));
}

void ContactGridProgram::dispatch(int stage, size_t items, size_t max_groups) {
  glProgramUniform1i(program_.get(), stage_, stage);
  program_.use();
  for (size_t first = 0; first < items; first += max_groups * 64) {
    const size_t n = std::min(items - first, max_groups * 64);
    glProgramUniform1ui(program_.get(), first_, GLuint(first));
    glDispatchCompute(GLuint((n + 63) / 64), 1, 1);
  }
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
}

ContactAxesProgram::ContactAxesProgram()
    : program_({{GL_COMPUTE_SHADER, {"contact.glsl", "contact_axes.comp"}}}, {"CONTACT_GRID"}) {
  count_ = program_.uniform("count");
  first_ = program_.uniform("first");
}

void ContactAxesProgram::dispatch(const ContactGrid& grid, float range, size_t count, size_t first,
                                  size_t groups) {
  set_contact_grid(program_, grid, range);
  glProgramUniform1ui(program_.get(), count_, GLuint(count));
  glProgramUniform1ui(program_.get(), first_, GLuint(first));
  program_.use();
  glDispatchCompute(GLuint(groups), 1, 1);
}

BoxProgram::BoxProgram()
    : program_(
          {{GL_VERTEX_SHADER, {"box.vert"}}, {GL_FRAGMENT_SHADER, {"lighting.glsl", "box.frag"}}}) {
  lights_ = LightLocations(program_);
  projection_ = program_.uniform("projection");
}

void BoxProgram::set(const Lights& lights, const glm::mat4& projection) {
  lights_.set(program_, lights);
  glProgramUniformMatrix4fv(program_.get(), projection_, 1, GL_FALSE, &projection[0][0]);
}

SplatProgram::SplatProgram() : program_({{GL_COMPUTE_SHADER, {"splat.comp"}}}) {
  Program& p = program_;
  count_ = p.uniform("count"), cells_ = p.uniform("cells"), border_ = p.uniform("border");
  dims_ = p.uniform("dims"), periodic_ = p.uniform("periodic"), lo_ = p.uniform("lo");
  inv_voxel_ = p.uniform("inv_voxel"), sphere_to_density_ = p.uniform("sphere_to_density");
  fixed_scale_ = p.uniform("fixed_scale"), trilinear_ = p.uniform("trilinear");
}

void SplatProgram::dispatch(const VolumeGrid& grid, size_t count, float g, float fixed_scale) {
  const GLuint id = program_.get();
  const auto dims = grid.dims();
  glProgramUniform1ui(id, count_, GLuint(count));
  glProgramUniform3i(id, cells_, grid.cells[0], grid.cells[1], grid.cells[2]);
  glProgramUniform3i(id, border_, grid.border[0], grid.border[1], grid.border[2]);
  glProgramUniform3i(id, dims_, dims[0], dims[1], dims[2]);
  glProgramUniform3i(id, periodic_, grid.periodic[0], grid.periodic[1], grid.periodic[2]);
  glProgramUniform3f(id, lo_, float(grid.lo[0]), float(grid.lo[1]), float(grid.lo[2]));
  glProgramUniform3f(id, inv_voxel_, float(1 / grid.voxel[0]), float(1 / grid.voxel[1]),
                     float(1 / grid.voxel[2]));
  glProgramUniform1f(id, sphere_to_density_, float(4.0 / 3.0 * M_PI * g / grid.voxel_volume()));
  glProgramUniform1f(id, fixed_scale_, fixed_scale);
  glProgramUniform1i(id, trilinear_, grid.splat == Splat::trilinear);
  program_.use();
  // One invocation per sphere, in groups of 256.
  if (count) glDispatchCompute(GLuint((count + 255) / 256), 1, 1);
}

ResolveProgram::ResolveProgram() : program_({{GL_COMPUTE_SHADER, {"resolve.comp"}}}) {
  dims_ = program_.uniform("dims");
  fixed_scale_ = program_.uniform("fixed_scale");
}

void ResolveProgram::dispatch(GLuint volume, const VolumeGrid& grid, float fixed_scale) {
  const auto dims = grid.dims();
  glProgramUniform3i(program_.get(), dims_, dims[0], dims[1], dims[2]);
  glProgramUniform1f(program_.get(), fixed_scale_, fixed_scale);
  program_.use();
  glBindImageTexture(0, volume, 0, GL_TRUE, 0, GL_WRITE_ONLY, GL_R32F);
  glDispatchCompute(GLuint((dims[0] + 3) / 4), GLuint((dims[1] + 3) / 4),
                    GLuint((dims[2] + 3) / 4));
}

DownsampleProgram::DownsampleProgram() : program_({{GL_COMPUTE_SHADER, {"downsample.comp"}}}) {}

// Level by level, as build_mip_pyramid does on the CPU.
void DownsampleProgram::dispatch(GLuint volume, const VolumeGrid& grid) {
  program_.use();
  for (int l = 1; l < grid.levels; ++l) {
    auto d = grid.level_dims(l);
    glBindImageTexture(0, volume, l - 1, GL_TRUE, 0, GL_READ_ONLY, GL_R32F);
    glBindImageTexture(1, volume, l, GL_TRUE, 0, GL_WRITE_ONLY, GL_R32F);
    glDispatchCompute(GLuint((d[0] + 3) / 4), GLuint((d[1] + 3) / 4), GLuint((d[2] + 3) / 4));
    glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
  }
}

}  // namespace osao
