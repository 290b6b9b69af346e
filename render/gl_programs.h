// The GL programs of a frame, one class each, their uniforms' locations found once when the
// program is built (Magnum's manner): a pass sets what it needs through typed calls. The AO
// parameters are not among them: they are one uniform block (ao_shared.h) that every program
// reading the volume shares.
#pragma once

#include <cstddef>

#include <glm/glm.hpp>

#include "camera.h"
#include "density_volume.h"
#include "gl.h"
#include "lights.h"
#include "style.h"

namespace osao {

// Texture units and the AO block's binding, as the programs are told at construction.
constexpr GLuint kDensityUnit = 0, kIdsUnit = 1, kOpaqueDepthUnit = 2, kAoBlockBinding = 0;
constexpr GLuint kTransparentDepthsUnit = 3;

// The pixel's ray (impostor.glsl) and the quads' projection (sphere.vert, ellipsoid.vert).
struct RayUniforms {
  glm::mat4 view, projection;
  bool perspective;
  float pixel_size;
  glm::vec2 pixel_offset;  // window position x + 0.5 at pixel x's centre, to view-space xy
  float center_plane;      // perspective: distance of the plane the pixels lie in
};
RayUniforms ray_uniforms(const Camera& camera, const glm::mat4& projection, int width, int height);

// Where a program keeps the ray's uniforms, and `dump image`'s lights' (lighting.glsl).
struct RayLocations {
  GLint view = -1, projection = -1, perspective = -1, pixel_size = -1, pixel_offset = -1,
        center_plane = -1;
  explicit RayLocations(const Program& p);
  RayLocations() = default;
  void set(const Program& p, const RayUniforms& ray) const;
};
struct LightLocations {
  GLint key_dir = -1, fill_dir = -1, back_dir = -1, key_half = -1, strength = -1, shiny = -1;
  explicit LightLocations(const Program& p);
  LightLocations() = default;
  void set(const Program& p, const Lights& lights) const;
};

enum class Primitive { sphere, ellipsoid, bond };

// Where vertex_cones' contact term finds a sphere's neighbours (shaders/contact.glsl): nowhere
// (the near sample instead), the CPU's lists of the culled spheres, or the grid of all that the
// GPU builds (contact_grid.comp).
enum class ContactSource { none, lists, grid };
struct ContactGrid;
// The grid's uniforms (contact.glsl's CONTACT_GRID) of program p; `range`: RenderStyle::contact.
void set_contact_grid(const Program& p, const ContactGrid& grid, float range);

// The first pass: a quad per sphere or ellipsoid, a box per half bond, the nearest one's id and
// depth per pixel.
class VisibilityProgram {
 public:
  VisibilityProgram() = default;
  explicit VisibilityProgram(Primitive primitive);
  void set_ray(const RayUniforms& ray) { ray_.set(program_, ray); }
  void use() const { program_.use(); }

 private:
  Program program_;
  RayLocations ray_;
};

// The second: one triangle over the picture, each pixel's particle shaded once (shade.frag),
// for one AO mode, with or without the code of ellipsoids and of bonds. A transparent pass:
// instead, sphere.vert's quads of the transparent spheres (`bonds`: bond.vert's of their half
// bonds) over the opaque picture's depth (texture unit kOpaqueDepthUnit), each fragment into
// transparency.h's depths (image unit 0; `span`, `layers`), or shaded into its sums (image unit
// 0) with weights from the depths (texture unit kTransparentDepthsUnit; `sums`).
enum class ShadePass { opaque, span, layers, sums };
class ShadeProgram {
 public:
  ShadeProgram() = default;
  // `contact`: where vertex_cones' contact term finds the spheres' neighbours (buffers 9 to 13).
  ShadeProgram(AoMode ao, bool ellipsoids, bool bonds, ShadePass pass = ShadePass::opaque,
               ContactSource contact = ContactSource::none);
  bool built() const { return program_.get() != 0; }
  void set_ray(const RayUniforms& ray) { ray_.set(program_, ray); }
  void set_lights(const Lights& lights);
  // `shade`: RenderStyle::shade; view_to_texture: view space to the volume's texture coordinate
  void set_view(const glm::mat4& view_to_world, const glm::mat4& view_to_texture, int shade);
  // The transparent programs': the picture's height (the opaque depth's rows run top down).
  void set_picture_height(int height);
  // The contact term's exponent (RenderStyle::contact_strength) and the share of it the cones
  // took.
  void set_contact(float strength, float share);
  const Program& program() const { return program_; }
  void use() const { program_.use(); }

 private:
  Program program_;
  RayLocations ray_;
  LightLocations lights_;
  GLint ao_gain_ = -1, view_to_world_ = -1, view_to_texture_ = -1, shade_ = -1;
  GLint picture_height_ = -1, contact_strength_ = -1, contact_share_ = -1;
};

// vertex_cones' per-sphere pass (sphere_ao.comp): six axis factors per sphere.
class SphereAoProgram {
 public:
  SphereAoProgram();  // built here: a GL context must be current
  // Spheres [first, first + groups x 64) of `count`, bound at binding 0, into binding 2.
  void dispatch(size_t count, size_t first, size_t groups);

 private:
  Program program_;
  GLint count_ = -1, first_ = -1;
};

// The contact term's grid built on the GPU from the spheres drawn (binding 0) and the other
// ranks' near them (binding 16), in stages (contact_grid.comp): into bindings 12 (cell starts)
// and 13 (spheres), through 14 (counts) and 15 (block sums).
class ContactGridProgram {
 public:
  ContactGridProgram();  // built here: a GL context must be current
  void set(const ContactGrid& grid, size_t count, size_t halo_count);
  // Stage `stage` over `items` (spheres, blocks or cells), in rows of at most `max_groups`.
  void dispatch(int stage, size_t items, size_t max_groups);

 private:
  Program program_;
  GLint stage_ = -1, first_ = -1;
};

// The contact term at the six axis points of each sphere (contact_axes.comp) from the grid of
// all spheres, for a frame the CPU did not cull.
class ContactAxesProgram {
 public:
  ContactAxesProgram();  // built here: a GL context must be current
  // Spheres [first, first + groups x 64) of `count`, bound at binding 0, into binding 11, from
  // the grid at bindings 12 and 13.
  void dispatch(const ContactGrid& grid, float range, size_t count, size_t first, size_t groups);

 private:
  Program program_;
  GLint count_ = -1, first_ = -1;
};

// The box's edges and axes (box.vert, box.frag): lit cylinders from view-space strips.
class BoxProgram {
 public:
  BoxProgram();  // built here: a GL context must be current
  void set(const Lights& lights, const glm::mat4& projection);
  void use() const { program_.use(); }

 private:
  Program program_;
  LightLocations lights_;
  GLint projection_ = -1;
};

// The GPU's density volume (volume_texture.cpp): splat.comp adds each sphere into fixed-point
// sums, resolve.comp turns them into level 0, downsample.comp makes each mip level.
class SplatProgram {
 public:
  SplatProgram();  // built here: a GL context must be current
  // Spheres [0, count) at binding 0 into the sums at binding 1, each g times its volume.
  void dispatch(const VolumeGrid& grid, size_t count, float g, float fixed_scale);

 private:
  Program program_;
  GLint count_, cells_, border_, dims_, periodic_, lo_, inv_voxel_, sphere_to_density_,
      fixed_scale_, trilinear_;
};

class ResolveProgram {
 public:
  ResolveProgram();
  // The sums at binding 1 into level 0 of `volume`.
  void dispatch(GLuint volume, const VolumeGrid& grid, float fixed_scale);

 private:
  Program program_;
  GLint dims_, fixed_scale_;
};

class DownsampleProgram {
 public:
  DownsampleProgram();
  // Levels 1.. of `volume`, each from the one below.
  void dispatch(GLuint volume, const VolumeGrid& grid);

 private:
  Program program_;
};

}  // namespace osao
