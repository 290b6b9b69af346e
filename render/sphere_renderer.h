// Draws spheres as ray-cast impostors into an offscreen framebuffer and reads the picture back.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "ao_params.h"
#include "camera.h"
#include "cpu/cpu_passes.h"
#include "density_volume.h"
#include "egl_context.h"
#include "frame.h"
#include "gl.h"
#include "gl_programs.h"
#include "osao_export.h"
#include "outline.h"
#include "read_back.h"
#include "scene.h"
#include "style.h"
#include "transparency.h"
#include "volume_texture.h"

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
  size_t drawn = 0;  // spheres and ellipsoids sent to the GPU after culling
};

class OSAO_EXPORT SphereRenderer {
 public:
  explicit SphereRenderer(int device_index = 0);
  ~SphereRenderer();

  // Draws `count` spheres and `ellipsoid_count` ellipsoids (bounds: their bounding box, centres
  // grown by bounding radii) and, when `box` is given, the box's edges and axes that the style
  // asks for (outline.h). Ellipsoids are a second program and buffer: without them the sphere
  // path is as it was. `bonds`: half bonds, a third program and buffers of their own (their
  // atoms should be among the spheres, and within `bounds`). The picture stays valid until the
  // next call.
  const FrameImage& render(const Sphere* spheres, size_t count, const Bounds& bounds,
                           const Camera& camera, const RenderStyle& style, const Box* box = nullptr,
                           const Ellipsoid* ellipsoids = nullptr, size_t ellipsoid_count = 0,
                           const BondSet* bonds = nullptr);

  // The transparent spheres and half bonds (transparency.h) over a finished opaque picture of
  // this camera, whose view distances are `depth` (FrameImage::depth: rows top down, the
  // camera's size), in its three passes: their span into `depths` (cleared first), then with
  // the span of every rank's (combined: MPI_MIN, MPI_MAX) their layers into its bins (as the
  // span left them: zero), then with the
  // layers of every rank's (MPI_SUM) their fixed-point sums into `sums`. `bounds` are those the
  // opaque picture was drawn with, the volume and the AO those it was shaded with.
  void transparent_depths(DepthsPass pass, const Sphere* spheres, size_t count,
                          const BondSet* bonds, const Bounds& bounds, const Camera& camera,
                          const RenderStyle& style, const std::vector<float>& depth,
                          TransparentDepths& depths);
  // The sums' contact term (vertex_cones) takes the see-through spheres' neighbours among the
  // frame's `opaque` ones (all of them, as drawn) and the other occluders (set_neighbours).
  void transparent_sums(const Sphere* spheres, size_t count, const Sphere* opaque,
                        size_t opaque_count, const BondSet* bonds, const Bounds& bounds,
                        const Camera& camera, const RenderStyle& style,
                        const std::vector<float>& depth, const TransparentDepths& depths,
                        TransparentSums& sums);

  // Draws as render does, but leaves the picture on the GPU: the pixels are copied into pixel
  // pack buffers behind a fence, and the call returns without waiting for the GPU to finish
  // drawing. fetch() takes the pictures drawn so, oldest first; any number may be pending (one
  // per view of a step). times() is this call's: with overlap (set_overlap), draw and read_back
  // are what the CPU spent issuing the commands, and the wait for the GPU comes at fetch.
  void render_later(const Sphere* spheres, size_t count, const Bounds& bounds, const Camera& camera,
                    const RenderStyle& style, const Box* box = nullptr,
                    const Ellipsoid* ellipsoids = nullptr, size_t ellipsoid_count = 0,
                    const BondSet* bonds = nullptr);
  // The oldest pending picture of render_later: waits for its fence, maps its buffers and flips
  // the rows, as render's picture (valid until the next render or fetch). std::logic_error when
  // none is pending; std::runtime_error when the GPU fails it (the picture is dropped).
  const FrameImage& fetch();
  double fetch_ms() const { return read_back_.fetch_ms(); }  // the last fetch: waiting, mapping
  size_t pending() const { return read_back_.pending(); }
  // Whether every pending picture is on the CPU already (the CPU shaded it): fetching them would
  // not wait for a GPU, so a caller gains nothing by leaving them pending.
  bool pending_ready() const { return read_back_.all_ready(); }
  // Drops every pending picture (a frame that failed on the way).
  void drop_pending();

  // The contact term's occluders (RenderStyle::contact) besides the opaque spheres drawn: other
  // ranks' spheres near this one's, and this rank's see-through ones (the frame's own, which
  // transparent_sums draws). Each occludes by its opacity. Copied; they stay until set again.
  void set_neighbours(const std::vector<Sphere>& spheres) { neighbours_ = spheres; }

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
  void drop_volume() { volume_.drop(), cpu_.drop_volume(); }
  // The volume the CPU cone pass reads (set_volume's copy, exchange_volume's), or null.
  const DensityVolume* cpu_volume() const { return cpu_.volume(); }
  // The current volume's mip level as the GPU holds it (for tests).
  VolumeData read_volume(int level = 0);

  const StageTimes& times() const { return times_; }
  // Occlusion culling on the CPU (orthographic views): on by default for software rasterizers,
  // where it pays; off for GPUs, which draw hidden spheres faster than the CPU finds them.
  void set_culling(bool on) { cpu_.set_culling(on); }
  bool culling() const { return cpu_.culling(); }
  // vertex_cones' per-sphere pass on the CPU (cones.h) from the volume given to set_volume: on
  // by default for software rasterizers, whose 3D sampler made it the costliest pass. The
  // factors are the GPU pass's but for float rounding.
  void set_cpu_cones(bool on) { cpu_.set_cones(on); }
  bool cpu_cones() const { return cpu_.cones(); }
  // The shading pass on the CPU (shading.h) where the culler found the pixels' spheres: on by
  // default for software rasterizers. The pictures are the GPU pass's but for float rounding.
  void set_cpu_shading(bool on) { cpu_.set_shading(on); }
  bool cpu_shading() const { return cpu_.shading(); }
  // Whether render_later returns while the GPU draws: on by default for GPUs; off for software
  // rasterizers, where the copy into a pixel buffer waits for the rasterizer on the CPU anyway
  // (nothing overlaps, bench/RESULTS.md), so render_later waits at the draw, whose time is then
  // its own. The pictures are the same either way.
  void set_overlap(bool on) { overlap_ = on; }
  bool overlap() const { return overlap_; }
  const EglContext& context() const { return *context_; }
  // What the run could do to draw faster here, for its log; empty if nothing.
  std::string speed_hint() const;
  // GL_MAX_3D_TEXTURE_SIZE: the widest density volume this driver holds.
  int max_volume_edge();

 private:
  // The frame's passes, in order (sphere_renderer.cpp; the read-back is read_back.h's).
  void draw(const Sphere* spheres, size_t count, const Bounds& bounds, const Camera& camera,
            const RenderStyle& style, const Box* box, const Ellipsoid* ellipsoids,
            size_t ellipsoid_count, const BondSet* bonds, bool wait);
  void resize(int width, int height);  // the image size; checked against the driver's limit
  void make_targets();
  DepthRange depth_range(const Bounds& bounds, const Camera& camera,
                         const std::vector<Segment>& outline) const;
  WindowRect window_rect(const Bounds& bounds, const Camera& camera,
                         const glm::mat4& projection) const;
  void upload_spheres(const Sphere* spheres, size_t count);
  size_t upload_ellipsoids(const Ellipsoid* ellipsoids, size_t count, bool culled);
  size_t upload_bonds(const BondSet* bonds, bool culled);
  void bind_ao(const AoParams& ao);  // the AO block and the volume, for the GL passes
  void sphere_ambient(const AoParams& ao, bool cpu, const Sphere* spheres, size_t count,
                      GLuint buffer, GlBuffer& ambient, size_t& capacity, bool upload);
  void clear_targets(const RenderStyle& style);
  // What a frame draws after culling: spheres, ellipsoids, half bonds.
  struct Drawn {
    size_t spheres, ellipsoids, bonds;
  };
  void visibility_pass(Drawn drawn, bool culled, const WindowRect& rect, const RayUniforms& ray,
                       const Camera& camera, DepthRange depth);
  void shading_pass(AoMode ao, Drawn drawn, ContactSource contact, const WindowRect& rect,
                    const RayUniforms& ray, const Camera& camera, const RenderStyle& style);
  // The shading program of a frame, built when first asked for (a transparent pass: spheres or
  // half bonds, no ellipsoids).
  ShadeProgram& shade_program(AoMode ao, bool ellipsoids, bool bonds,
                              ShadePass pass = ShadePass::opaque,
                              ContactSource contact = ContactSource::none);
  void upload_contacts();  // the CPU's contact lists, for the GL shading pass
  // For the GL shading of a frame the CPU did not cull: the grid of the `count` opaque spheres
  // drawn (`spheres`, uploaded into buffer `drawn`) and the other occluders (set_neighbours),
  // built on the GPU over `bounds`; then from it the six axis terms of the `count` spheres in
  // buffer `shaded` (the opaque ones, or the see-through ones).
  void contact_grid(GLuint drawn, const Sphere* spheres, size_t count, const Bounds& bounds,
                    const RenderStyle& style);
  void contact_axes(GLuint shaded, size_t count, const RenderStyle& style);
  // The contact term's uniforms and buffers (the lists' or the grid's) for program's next draw.
  void set_contact(ShadeProgram& program, ContactSource contact, const RenderStyle& style);
  void make_transparency_targets();
  // Which of the transparent pass the CPU takes (transparent_depths and _sums split alike).
  struct TransparentSplit {
    DepthRange range;
    AoMode ao;
    AoParams params;
    CpuPasses::Plan cpu;
    size_t gl_spheres, halves;
  };
  TransparentSplit transparent_split(size_t count, const BondSet* bonds, const Bounds& bounds,
                                     const Camera& camera, const RenderStyle& style,
                                     const std::vector<float>& depth);
  void check_depths(const TransparentDepths& depths) const;  // the picture's size, or throws
  // A transparent pass's GL part: `count` spheres and the half bonds, from `depths` into the
  // depths' planes (span, layers: `out` is depths.planes) or the sums' (`out`, overwritten).
  // `contact`: the sums' contact term, from the CPU's lists (uploaded) or the GPU's grid.
  void transparent_gl(const Sphere* spheres, size_t count, const BondSet* bonds, bool cpu_cones,
                      DepthRange range, const Camera& camera, const RenderStyle& style,
                      const std::vector<float>& depth, ShadePass pass,
                      const TransparentDepths& depths, std::vector<uint32_t>& out,
                      ContactSource contact = ContactSource::none);
  void draw_outline(const std::vector<Segment>& outline, const Camera& camera,
                    const RenderStyle& style, const glm::mat4& projection);

  // Built first, gone last: every GL name below goes while it is current (the destructor).
  std::unique_ptr<EglContext> context_;
  CpuPasses cpu_;
  bool overlap_;  // render_later: see set_overlap
  VolumeTexture volume_;
  ReadBack read_back_;
  // The first pass: ids and depth.
  VisibilityProgram sphere_visibility_, ellipsoid_visibility_, bond_visibility_;
  // The second, over the picture: [ContactSource][ellipsoids][bonds][AoMode], built when first
  // used.
  ShadeProgram shade_programs_[3][2][2][kAoModes];
  ShadeProgram transparent_programs_[3][2][kAoModes];  // [ContactSource][bonds][AoMode]: the sums
  ShadeProgram depths_programs_[2][2];                 // [span, layers][bonds]: no AO
  SphereAoProgram sphere_ao_program_;
  BoxProgram box_program_;
  GlBuffer ao_block_;  // AoParams, as the programs read them
  GlVertexArray sphere_vao_, box_vao_;
  GlBuffer sphere_buffer_, box_buffer_;
  size_t sphere_capacity_ = 0, outline_capacity_ = 0;  // bytes
  GlBuffer sphere_ambient_;  // vertex_cones: six unorm8 factors per sphere
  size_t sphere_ambient_capacity_ = 0;
  // Ellipsoids: their volume-equivalent spheres (read as spheres by the AO pass), their shapes
  // (two vec4 each), the per-ellipsoid AO factors; capacities in bytes.
  GlBuffer ellipsoid_spheres_, ellipsoid_shapes_, ellipsoid_ambient_;
  size_t ellipsoid_sphere_capacity_ = 0, ellipsoid_shape_capacity_ = 0;
  size_t ellipsoid_ambient_capacity_ = 0;
  std::vector<Sphere> ellipsoid_sphere_staging_;  // of the ellipsoids drawn
  std::vector<float> ellipsoid_shape_staging_;
  // Half bonds: their atoms (spheres), the halves, the atoms' AO factors; capacities in bytes.
  GlBuffer bond_atoms_, bonds_, bond_ambient_;
  size_t bond_atom_capacity_ = 0, bond_capacity_ = 0, bond_ambient_capacity_ = 0;
  std::vector<Sphere> bond_atom_staging_;  // the atoms of the halves drawn, each once
  std::vector<Bond> bond_staging_;         // the halves drawn, their atoms' indices in it
  std::vector<int32_t> bond_atom_index_;   // per atom of the frame: its index there, or -1
  std::vector<float> window_depth_;        // a culled frame's depths, as uploaded
  // The contact term: other ranks' spheres near this one's, and the CPU's lists as the GL pass
  // reads them (contact.glsl).
  std::vector<Sphere> neighbours_;
  GlBuffer contact_range_, contact_near_, contact_axes_, contact_cells_, contact_spheres_;
  GlBuffer contact_counts_, contact_blocks_, contact_halo_, contact_opacity_;
  size_t contact_range_capacity_ = 0, contact_near_capacity_ = 0, contact_axes_capacity_ = 0;
  size_t contact_cells_capacity_ = 0, contact_spheres_capacity_ = 0;
  size_t contact_counts_capacity_ = 0, contact_blocks_capacity_ = 0, contact_halo_capacity_ = 0;
  size_t contact_opacity_capacity_ = 0;
  std::vector<uint32_t> contact_range_staging_;
  std::vector<float> contact_near_staging_;
  ContactGrid contact_lattice_;  // the GPU grid's lattice, of a frame the CPU did not cull
  std::unique_ptr<ContactGridProgram> contact_grid_program_;  // built when first used
  std::unique_ptr<ContactAxesProgram> contact_axes_program_;
  // Transparent spheres: theirs and their AO factors (capacities in bytes); the opaque depth
  // they are tested against, their depths and sums (a layer per plane), a framebuffer without
  // attachments.
  GlBuffer transparent_spheres_, transparent_ambient_;
  size_t transparent_capacity_ = 0, transparent_ambient_capacity_ = 0;
  GlTexture opaque_depth_, depths_, sums_;
  GlFramebuffer transparent_framebuffer_;
  int transparency_width_ = 0, transparency_height_ = 0;
  GlFramebuffer framebuffer_;             // colour, ambient factor, depth: the picture
  GlFramebuffer visibility_framebuffer_;  // ids, the same depth
  GlTexture color_, ambient_, ids_, depth_;
  int width_ = 0, height_ = 0;                  // the image
  int targets_width_ = 0, targets_height_ = 0;  // the GL targets (make_targets)
  StageTimes times_;
};

}  // namespace osao
