// Draws spheres as ray-cast impostors into an offscreen framebuffer and reads the picture back.
#pragma once

#include <array>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "camera.h"
#include "cones.h"
#include "density_volume.h"
#include "egl_context.h"
#include "frame.h"
#include "gl.h"
#include "occlusion.h"
#include "osao_export.h"
#include "outline.h"
#include "scene.h"
#include "style.h"

namespace osao {

// Milliseconds spent in each stage of the last frame.
struct StageTimes {
  // GPU volume build, or upload of a CPU-built volume; with the CPU cone pass its copy, and a
  // GL pass that reads the volume uploads it within its own stage (ambient or draw).
  double volume = 0;
  double cull = 0, upload = 0;
  double ambient = 0;  // vertex_cones' per-sphere pass, before the draw
  double draw = 0, read_back = 0;
  double total() const { return cull + upload + ambient + draw + read_back; }  // of one view
  size_t drawn = 0;         // spheres and ellipsoids sent to the GPU after culling
  bool cpu_shaded = false;  // the CPU shaded the frame (SphereRenderer::set_cpu_shading)
};

class OSAO_EXPORT SphereRenderer {
 public:
  explicit SphereRenderer(int device_index = 0);
  ~SphereRenderer();

  // Draws `count` spheres and `ellipsoid_count` ellipsoids (bounds: their bounding box, centres
  // grown by bounding radii) and, when `box` is given, the box's edges and axes that the style
  // asks for (outline.h). Ellipsoids are a second program and buffer: without them the sphere
  // path is as it was. The picture stays valid until the next call.
  const FrameImage& render(const Sphere* spheres, size_t count, const Bounds& bounds,
                           const Camera& camera, const RenderStyle& style, const Box* box = nullptr,
                           const Ellipsoid* ellipsoids = nullptr, size_t ellipsoid_count = 0);

  // Draws as render does, but leaves the picture on the GPU: the pixels are copied into pixel
  // pack buffers behind a fence, and the call returns without waiting for the GPU to finish
  // drawing. fetch() takes the pictures drawn so, oldest first; any number may be pending (one
  // per view of a step). times() is this call's: with overlap (set_overlap), draw and read_back
  // are what the CPU spent issuing the commands, and the wait for the GPU comes at fetch.
  void render_later(const Sphere* spheres, size_t count, const Bounds& bounds, const Camera& camera,
                    const RenderStyle& style, const Box* box = nullptr,
                    const Ellipsoid* ellipsoids = nullptr, size_t ellipsoid_count = 0);
  // The oldest pending picture of render_later: waits for its fence, maps its buffers and flips
  // the rows, as render's picture (valid until the next render or fetch). std::logic_error when
  // none is pending; std::runtime_error when the GPU fails it (the picture is dropped).
  const FrameImage& fetch();
  double fetch_ms() const { return fetch_ms_; }  // the last fetch: waiting, mapping, copying
  size_t pending() const { return pending_.size(); }
  // Drops every pending picture (a frame that failed on the way).
  void drop_pending();

  // The density volume that shades the following frames: a CPU-built one, uploaded (with the
  // CPU cone pass: copied, and uploaded only for a frame that a GPU pass shades)...
  void set_volume(const DensityVolume& volume);
  // ...or the same without the copy: with the CPU cone pass the renderer takes `volume`'s
  // buffers and leaves it those of the volume it held (their contents unspecified, their
  // capacity kept for the next frame); otherwise as set_volume...
  void exchange_volume(DensityVolume& volume);
  // ...or one built on the GPU from `count` spheres (compute shader, fixed-point atomics).
  void build_volume(const Sphere* spheres, size_t count, const VolumeGrid& grid, float g = 1);
  // No volume: the following frames have no ambient occlusion until a volume is set again.
  void drop_volume() { has_volume_ = has_cpu_volume_ = texture_stale_ = false; }
  // The volume the CPU cone pass reads (set_volume's copy, exchange_volume's), or null.
  const DensityVolume* cpu_volume() const { return has_cpu_volume_ ? &cpu_volume_ : nullptr; }
  // The current volume's mip level as the GPU holds it (for tests).
  VolumeData read_volume(int level = 0);

  const StageTimes& times() const { return times_; }
  // Occlusion culling on the CPU (orthographic views): on by default for software rasterizers,
  // where it pays; off for GPUs, which draw hidden spheres faster than the CPU finds them.
  void set_culling(bool on) { culling_ = on; }
  bool culling() const { return culling_; }
  // vertex_cones' per-sphere pass on the CPU (cones.h) from the volume given to set_volume: on
  // by default for software rasterizers, whose 3D sampler made it the costliest pass. The
  // factors are the GPU pass's but for float rounding.
  void set_cpu_cones(bool on) { cpu_cones_ = on; }
  bool cpu_cones() const { return cpu_cones_; }
  // The shading pass on the CPU (shading.h) where the culler found the pixels' spheres: on by
  // default for software rasterizers. The pictures are the GPU pass's but for float rounding.
  void set_cpu_shading(bool on) { cpu_shading_ = on; }
  bool cpu_shading() const { return cpu_shading_; }
  // Whether render_later returns while the GPU draws: on by default for GPUs; off for software
  // rasterizers, where the copy into a pixel buffer waits for the rasterizer on the CPU anyway
  // (nothing overlaps, bench/RESULTS.md), so render_later waits at the draw, whose time is then
  // its own. The pictures are the same either way.
  void set_overlap(bool on) { overlap_ = on; }
  bool overlap() const { return overlap_; }
  const EglContext& context() const { return *context_; }
  // GL_MAX_3D_TEXTURE_SIZE: the widest density volume this driver holds.
  int max_volume_edge();

 private:
  void resize(int width, int height);  // the image size; checked against the driver's limit
  void make_targets();
  void draw_outline(const std::vector<Segment>& outline, const Camera& camera,
                    const RenderStyle& style, const glm::mat4& projection);
  void set_lighting(Program& program, const RenderStyle& style);
  void allocate_volume(const VolumeGrid& grid);
  void upload_volume(const DensityVolume& volume);
  void keep_cpu_volume();  // cpu_volume_ is the volume from now on

  std::unique_ptr<EglContext> context_;
  bool culling_ = false;
  bool cpu_cones_ = false;
  bool cpu_shading_ = false;
  DensityVolume cpu_volume_;  // set_volume's, for the CPU cone pass
  bool has_cpu_volume_ = false;
  std::vector<uint32_t> cpu_ambient_;
  bool overlap_ = true;  // render_later: see set_overlap
  OcclusionCuller culler_;
  std::vector<Sphere> visible_;
  struct DepthRange {
    double near, far;
  };
  DepthRange depth_range(const Bounds& bounds, const Camera& camera,
                         const std::vector<Segment>& outline) const;
  size_t cull_and_upload(const Sphere*& spheres, size_t count, const Camera& camera, bool upload);
  void cull_together(const Sphere*& spheres, size_t& count, const Ellipsoid* ellipsoids,
                     size_t ellipsoid_count, const Camera& camera);
  size_t upload_ellipsoids(const Ellipsoid* ellipsoids, size_t count);
  void clear_targets(const RenderStyle& style);
  void set_ray_uniforms(Program& program, const Camera& camera, const glm::mat4& projection);
  // The particles' window rectangle: both passes work only there.
  struct WindowRect {
    int x, y, width, height;
    bool bounded;  // false: the whole picture, for bounds that are empty or reach behind the eye
  };
  WindowRect window_rect(const Bounds& bounds, const Camera& camera,
                         const glm::mat4& projection) const;
  void visibility_pass(size_t count, size_t drawn_ellipsoids, const WindowRect& rect,
                       const Camera& camera, const glm::mat4& projection, DepthRange depth);
  void shading_pass(AoMode ao, size_t count, size_t drawn_ellipsoids, const WindowRect& rect,
                    const Camera& camera, const RenderStyle& style, const glm::mat4& projection);
  Program& shade_program(AoMode ao, bool ellipsoids, const Camera& camera, const RenderStyle& style,
                         const glm::mat4& projection);
  void draw(const Sphere* spheres, size_t count, const Bounds& bounds, const Camera& camera,
            const RenderStyle& style, const Box* box, const Ellipsoid* ellipsoids,
            size_t ellipsoid_count, bool wait);
  // A picture on its way back: the framebuffer copied into pixel pack buffers, behind a fence;
  // or one the CPU shaded (on_cpu), in `picture`.
  struct PendingRead {
    bool on_cpu = false;
    FrameImage picture;
    GlBuffer color, depth, ambient;
    size_t color_bytes = 0, depth_bytes = 0, ambient_bytes = 0;  // their capacities
    GLsync fence = nullptr;
    int width = 0, height = 0;
    // The pixels read (GL's window coordinates); where that is not the whole picture, one pixel
    // of background outside it is read after them, and stands for every pixel outside.
    WindowRect read{0, 0, 0, 0, false};
    bool read_depth = false, read_ambient = false, perspective = false;
    DepthRange range{0, 1};
  };
  bool shades_on_cpu(AoMode ao, const RenderStyle& style, const Camera& camera,
                     size_t ellipsoid_count, const std::vector<Segment>& outline) const;
  void shade_cpu(const Sphere* spheres, size_t count, AoMode ao, const WindowRect& rect,
                 const Camera& camera, const RenderStyle& style);
  void start_read_back(const RenderStyle& style, bool perspective, DepthRange depth,
                       const WindowRect& drawn);
  size_t free_read();                         // of reads_: one that no pending picture uses
  const FrameImage& take(PendingRead& read);  // waits for its fence, then copy_out
  void copy_out(const PendingRead& read);
  template <typename T, typename Convert>
  static void flip_rows(GLuint buffer, const WindowRect& read, int width, int height,
                        size_t channels, std::vector<T>& out, Convert convert);
  glm::mat4 world_to_texture() const;
  void set_volume_uniforms(Program& program, const RenderStyle& style);
  void set_cone_uniforms(Program& program, const RenderStyle& style);
  ConeParams cone_params(const RenderStyle& style) const;
  bool cpu_cone_pass(const RenderStyle& style) const;
  void sphere_ambient(const RenderStyle& style, const Sphere* spheres, size_t count, GLuint buffer,
                      GlBuffer& ambient, size_t& capacity, bool upload);
  void build_mips();

  Program sphere_visibility_, ellipsoid_visibility_;  // the first pass: ids and depth
  Program shade_programs_[2][kAoModes];  // the second, over the picture: [with ellipsoids][AoMode]
  Program splat_program_, resolve_program_, downsample_program_, sphere_ao_program_;
  GlBuffer sphere_ambient_;  // vertex_cones: six unorm8 factors per sphere
  size_t sphere_ambient_capacity_ = 0;
  GlBuffer splat_spheres_, splat_sums_;
  GlTexture volume_;
  VolumeGrid volume_grid_;   // the volume's, for the passes' uniforms
  VolumeGrid texture_grid_;  // what volume_ was allocated for
  // set_volume left its volume in cpu_volume_ only: upload_volume before a GPU pass reads it.
  bool texture_stale_ = false;
  bool has_volume_ = false;
  Program box_program_;
  GlVertexArray sphere_vao_, box_vao_;
  GlBuffer sphere_buffer_, box_buffer_;
  size_t sphere_capacity_ = 0;  // bytes
  // This frame's spheres were culled: the culler's ids and depths replace their visibility
  // pass (window_depth_: the depths as uploaded).
  bool cpu_visibility_ = false;
  std::vector<float> window_depth_;
  size_t outline_capacity_ = 0;  // bytes
  // Ellipsoids: their volume-equivalent spheres (read as spheres by the AO pass), their shapes
  // (two vec4 each), the per-ellipsoid AO factors; capacities in bytes.
  GlBuffer ellipsoid_spheres_, ellipsoid_shapes_, ellipsoid_ambient_;
  size_t ellipsoid_sphere_capacity_ = 0, ellipsoid_shape_capacity_ = 0;
  size_t ellipsoid_ambient_capacity_ = 0;
  std::vector<Sphere> together_;     // spheres, then the ellipsoids' bounding spheres
  std::vector<float> inner_radius_;  // of the ellipsoids in that cull: their smallest semi-axis
  bool culled_together_ = false;     // this frame's spheres and ellipsoids were culled together
  size_t culled_sphere_count_ = 0;   // the spheres before the bounding spheres in that cull
  std::vector<Sphere> ellipsoid_sphere_staging_;  // of the ellipsoids drawn
  std::vector<float> ellipsoid_shape_staging_;
  GlFramebuffer framebuffer_;             // colour, ambient factor, depth: the picture
  GlFramebuffer visibility_framebuffer_;  // ids, the same depth
  GlTexture color_, ambient_, ids_, depth_;
  int width_ = 0, height_ = 0;                  // the image
  int targets_width_ = 0, targets_height_ = 0;  // the GL targets (make_targets)
  StageTimes times_;
  FrameImage image_;
  std::vector<PendingRead> reads_;  // kept from frame to frame, as their buffers
  std::deque<size_t> pending_;      // of reads_, oldest first
  double fetch_ms_ = 0;
};

}  // namespace osao
