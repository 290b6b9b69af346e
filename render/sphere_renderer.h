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

namespace osao {

enum class AoMode { off, fragment, vertex };  // `ao`
enum class ShadeMode { lit, color, ao };      // `shade`: lit x AO, colour x AO, AO as grey

struct RenderStyle {
  std::array<float, 3> background{0, 0, 0};
  bool box_outline = false;                 // `box yes|no`
  double box_diameter = 0.02;               // fraction of the shortest box edge
  std::array<float, 3> box_color{1, 1, 0};  // yellow, as in `dump image`
  float ambient = 0;                        // light that reaches every point
  bool read_depth = false;                  // fill FrameImage::depth
  bool read_ambient = false;                // fill FrameImage::ambient
  AoMode ao = AoMode::fragment;             // needs a volume (set_volume or build_volume)
  ShadeMode shade = ShadeMode::lit;
  // `strength`: ambient = 1 - clamp(s * density). At 1 a bulk liquid (density ~0.4) keeps
  // ~0.6 of its light and a crystal (~0.7) ~0.3; 2 matches ray-traced occlusion within four
  // diameters in level too, but turns periodic boxes, whose faces are bulk, nearly black.
  float ao_strength = 1;
  float ao_offset = 0.5f;  // `offset`: fetch distance in voxel edges
};

// Milliseconds spent in each stage of the last frame.
struct StageTimes {
  double volume = 0;  // GPU volume build, or upload of a CPU-built volume
  double cull = 0, upload = 0, draw = 0, read_back = 0;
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
  // The current volume as the GPU holds it (for tests).
  std::vector<float> read_volume();

  const StageTimes& times() const { return times_; }
  // Occlusion culling on the CPU (orthographic views): on by default for software rasterizers,
  // where it pays; off for GPUs, which draw hidden spheres faster than the CPU finds them.
  void set_culling(bool on) { culling_ = on; }
  bool culling() const { return culling_; }
  const EglContext& context() const { return *context_; }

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
  Program sphere_programs_[3];  // by AoMode
  Program splat_program_, resolve_program_;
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
