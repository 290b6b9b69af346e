// Draws spheres as ray-cast impostors into an offscreen framebuffer and reads the picture back.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "camera.h"
#include "density_volume.h"
#include "egl_context.h"
#include "frame.h"
#include "gl.h"
#include "occlusion.h"
#include "osao_export.h"
#include "scene.h"
#include "style.h"

namespace osao {

// Milliseconds spent in each stage of the last frame.
struct StageTimes {
  double volume = 0;  // GPU volume build, or upload of a CPU-built volume
  double cull = 0, upload = 0;
  double ambient = 0;  // vertex_cones' per-sphere pass, before the draw
  double draw = 0, read_back = 0;
  double total() const { return cull + upload + ambient + draw + read_back; }  // of one view
  size_t drawn = 0;  // spheres sent to the GPU after culling
};

class OSAO_EXPORT SphereRenderer {
 public:
  explicit SphereRenderer(int device_index = 0);
  ~SphereRenderer();

  // Draws `count` spheres (bounds: their bounding box, centres grown by radii) and, when
  // `box` is given and style.box_outline is set, the box's edges.
  // The picture stays valid until the next call.
  const FrameImage& render(const Sphere* spheres, size_t count, const Bounds& bounds,
                           const Camera& camera, const RenderStyle& style,
                           const Box* box = nullptr);

  // The density volume that shades the following frames: a CPU-built one, uploaded...
  void set_volume(const DensityVolume& volume);
  // ...or one built on the GPU from `count` spheres (compute shader, fixed-point atomics).
  void build_volume(const Sphere* spheres, size_t count, const VolumeGrid& grid, float g = 1);
  // No volume: the following frames have no ambient occlusion until a volume is set again.
  void drop_volume() { has_volume_ = false; }
  // The current volume's mip level as the GPU holds it (for tests).
  std::vector<float> read_volume(int level = 0);

  const StageTimes& times() const { return times_; }
  // Occlusion culling on the CPU (orthographic views): on by default for software rasterizers,
  // where it pays; off for GPUs, which draw hidden spheres faster than the CPU finds them.
  void set_culling(bool on) { culling_ = on; }
  bool culling() const { return culling_; }
  const EglContext& context() const { return *context_; }
  // GL_MAX_3D_TEXTURE_SIZE: the widest density volume this driver holds.
  int max_volume_edge();

 private:
  void resize(int width, int height);
  void draw_box(const Box& box, float radius, const Camera& camera, const RenderStyle& style,
                const glm::mat4& projection);
  void set_lighting(Program& program, float ambient);
  void allocate_volume(const VolumeGrid& grid);

  std::unique_ptr<EglContext> context_;
  bool culling_ = false;
  OcclusionCuller culler_;
  std::vector<Sphere> visible_;
  struct DepthRange {
    double near, far;
  };
  DepthRange depth_range(const Bounds& bounds, const Camera& camera, const Box* box,
                         double box_radius) const;
  size_t cull_and_upload(const Sphere*& spheres, size_t count, const Camera& camera);
  void clear_targets(const RenderStyle& style);
  Program& sphere_program(AoMode ao, const Camera& camera, const RenderStyle& style,
                          const glm::mat4& projection);
  void read_back(const RenderStyle& style, bool perspective, DepthRange depth);
  glm::mat4 world_to_texture() const;
  void set_volume_uniforms(Program& program, const RenderStyle& style);
  void set_cone_uniforms(Program& program, const RenderStyle& style);
  void sphere_ambient(const RenderStyle& style, size_t count);
  void build_mips();

  Program sphere_programs_[kAoModes];  // by AoMode
  Program splat_program_, resolve_program_, downsample_program_, sphere_ao_program_;
  GlBuffer sphere_ambient_;  // vertex_cones: six unorm8 factors per sphere
  size_t sphere_ambient_capacity_ = 0;
  GlBuffer splat_spheres_, splat_sums_;
  GlTexture volume_;
  VolumeGrid volume_grid_;
  bool has_volume_ = false;
  Program box_program_;
  GlVertexArray sphere_vao_, box_vao_;
  GlBuffer sphere_buffer_, box_buffer_;
  size_t sphere_capacity_ = 0;  // bytes
  GlFramebuffer framebuffer_;
  GlTexture color_, ambient_, depth_;
  int width_ = 0, height_ = 0;
  StageTimes times_;
  FrameImage image_;
  std::vector<uint8_t> staging_bytes_;
  std::vector<float> staging_floats_;
};

}  // namespace osao
