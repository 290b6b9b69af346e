#include "sphere_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <utility>

#include "clock.h"
#include "huge_pages.h"
#include "lights.h"
#include "outline.h"

namespace osao {

namespace {

// The largest finite limits GL can represent are far beyond MD boxes; this keeps the depth range
// non-degenerate for one particle or a flat layer.
constexpr double kMinDepthRange = 1e-3;

// Work groups per compute dispatch row (GL guarantees at least 65535).
constexpr size_t kMaxGroups = 65535;

// `buffer` grown to at least `bytes` (by half again), its contents left undefined.
void reserve(GlBuffer& buffer, size_t& capacity, size_t bytes, GLenum usage) {
  if (bytes <= capacity) return;
  capacity = std::max(bytes, capacity * 3 / 2);
  glNamedBufferData(buffer.get(), GLsizeiptr(capacity), nullptr, usage);
}

// `bytes` of `data` into `buffer`, grown as reserve grows it.
void upload(GlBuffer& buffer, size_t& capacity, const void* data, size_t bytes) {
  reserve(buffer, capacity, bytes, GL_STREAM_DRAW);
  if (bytes && data) glNamedBufferSubData(buffer.get(), 0, GLsizeiptr(bytes), data);
}

// OSAO_CPU_PASSES=no: a software rasterizer draws every frame with the GL passes, as a GPU does
// (bench/gpu.sh compares those pictures with the CPU passes' when no GPU is at hand).
bool cpu_passes_wanted(const EglContext& context) {
  const char* v = std::getenv("OSAO_CPU_PASSES");
  if (v && std::strcmp(v, "no") == 0) return false;
  if (v && *v && std::strcmp(v, "yes") != 0)
    throw std::runtime_error(std::string("OSAO_CPU_PASSES='") + v +
                             "': give yes (the default: the CPU's passes on a software "
                             "rasterizer) or no (the GL passes only)");
  return context.is_software();
}

}  // namespace

SphereRenderer::SphereRenderer(int device_index)
    : context_(std::make_unique<EglContext>(device_index)),
      cpu_(cpu_passes_wanted(*context_)),
      overlap_(!context_->is_software()),
      read_back_(*context_),
      sphere_visibility_(Primitive::sphere),
      ellipsoid_visibility_(Primitive::ellipsoid),
      bond_visibility_(Primitive::bond),
      ao_block_(make_buffer()),
      sphere_vao_(make_vertex_array()),  // no attributes: the vertex shader pulls from a buffer
      box_vao_(make_vertex_array()),
      sphere_buffer_(make_buffer()),
      box_buffer_(make_buffer()),
      sphere_ambient_(make_buffer()),
      ellipsoid_spheres_(make_buffer()),
      ellipsoid_shapes_(make_buffer()),
      ellipsoid_ambient_(make_buffer()),
      bond_atoms_(make_buffer()),
      bonds_(make_buffer()),
      bond_ambient_(make_buffer()),
      contact_range_(make_buffer()),
      contact_near_(make_buffer()),
      contact_axes_(make_buffer()),
      contact_cells_(make_buffer()),
      contact_spheres_(make_buffer()),
      contact_counts_(make_buffer()),
      contact_blocks_(make_buffer()),
      contact_halo_(make_buffer()),
      contact_opacity_(make_buffer()),
      transparent_spheres_(make_buffer()),
      transparent_ambient_(make_buffer()) {
  glNamedBufferData(ao_block_.get(), sizeof(AoParams), nullptr, GL_DYNAMIC_DRAW);
  static_assert(sizeof(Sphere) == 5 * sizeof(float), "sphere.vert reads five words per sphere");
  static_assert(sizeof(Ellipsoid) == 12 * sizeof(float), "a Sphere, then shape and quaternion");
  static_assert(sizeof(Bond) == 6 * sizeof(float), "bond.glsl reads six words per half bond");
  GLuint vao = box_vao_.get();
  // Per vertex: view position and cap flag, across direction and local (s, t), colour and
  // radius, the normal towards the camera.
  glVertexArrayAttribFormat(vao, 0, 4, GL_FLOAT, GL_FALSE, 0);
  glVertexArrayAttribFormat(vao, 1, 4, GL_FLOAT, GL_FALSE, 4 * sizeof(float));
  glVertexArrayAttribFormat(vao, 2, 4, GL_FLOAT, GL_FALSE, 8 * sizeof(float));
  glVertexArrayAttribFormat(vao, 3, 3, GL_FLOAT, GL_FALSE, 12 * sizeof(float));
  for (GLuint a : {0u, 1u, 2u, 3u}) {
    glVertexArrayAttribBinding(vao, a, 0);
    glEnableVertexArrayAttrib(vao, a);
  }
  glVertexArrayVertexBuffer(vao, 0, box_buffer_.get(), 0, kOutlineFloats * sizeof(float));
  check_gl("SphereRenderer setup");
}

// The members' GL names go after this body, in reverse order, while the context is current; the
// context itself last.
SphereRenderer::~SphereRenderer() {
  context_->make_current();
  read_back_.drop_pending();
}

const FrameImage& SphereRenderer::render(const Sphere* spheres, size_t count, const Bounds& bounds,
                                         const Camera& camera, const RenderStyle& style,
                                         const Box* box, const Ellipsoid* ellipsoids,
                                         size_t ellipsoid_count, const BondSet* bonds) {
  // Through the same pixel buffers as render_later, fetched at once: one read-back path. The
  // pictures that render_later left pending stay so.
  draw(spheres, count, bounds, camera, style, box, ellipsoids, ellipsoid_count, bonds,
       /*wait=*/true);
  const FrameImage& image = read_back_.fetch_newest();
  times_.read_back += read_back_.fetch_ms();
  return image;
}

void SphereRenderer::render_later(const Sphere* spheres, size_t count, const Bounds& bounds,
                                  const Camera& camera, const RenderStyle& style, const Box* box,
                                  const Ellipsoid* ellipsoids, size_t ellipsoid_count,
                                  const BondSet* bonds) {
  draw(spheres, count, bounds, camera, style, box, ellipsoids, ellipsoid_count, bonds, !overlap_);
}

const FrameImage& SphereRenderer::fetch() {
  return read_back_.fetch();
}

void SphereRenderer::drop_pending() {
  read_back_.drop_pending();
}

// `wait`: glFinish after the passes, so that their times are their own (render); without it
// the GPU is left drawing and the time of the draw is what the CPU spent issuing it.
void SphereRenderer::draw(const Sphere* spheres, size_t count, const Bounds& bounds,
                          const Camera& camera, const RenderStyle& style, const Box* box,
                          const Ellipsoid* ellipsoids, size_t ellipsoid_count, const BondSet* bonds,
                          bool wait) {
  context_->make_current();
  resize(camera.width, camera.height);
  const std::vector<Segment> outline = box ? outline_segments(*box, style) : std::vector<Segment>();
  const DepthRange depth = depth_range(bounds, camera, outline);
  const glm::mat4 projection = camera.projection_matrix(depth.near, depth.far);
  const AoMode ao = volume_.has() ? style.ao : AoMode::off;
  const AoParams params = ao != AoMode::off ? ao_params(style, volume_.grid()) : AoParams{};
  const size_t bond_count = bonds ? bonds->halves.size() : 0;
  const CpuPasses::Plan cpu =
      cpu_.plan(ao, style, camera, ellipsoid_count + bond_count, !outline.empty());
  if (!cpu.shade) make_targets();

  auto tc = Clock::now();
  // vertex_cones' contact term, from the spheres' neighbours among all of them (and those of
  // other ranks nearby): listed by the CPU for the spheres it culled, else searched for by the
  // GPU in a grid it builds.
  // A software rasterizer's frames the culler cannot take (perspective views) keep the near
  // sample: searching the grid per pixel costs llvmpipe 2.6x the frame (bench/RESULTS.md).
  const ContactSource contact = ao != AoMode::vertex_cones || style.contact <= 0 || !count
                                    ? ContactSource::none
                                : cpu.cull        ? ContactSource::lists
                                : !cpu_.culling() ? ContactSource::grid
                                                  : ContactSource::none;
  const Sphere* all = spheres;  // before the cull points `spheres` at those it kept
  const size_t all_count = count;
  if (cpu.cull) cpu_.cull(spheres, count, ellipsoids, ellipsoid_count, bonds, camera);
  times_.cull = ms_since(tc);
  times_.drawn = count;
  times_.upload = 0;
  if (!cpu.shade) upload_spheres(spheres, count);
  const size_t drawn_ellipsoids =
      ellipsoid_count ? upload_ellipsoids(ellipsoids, ellipsoid_count, cpu.cull) : 0;
  const size_t drawn_bonds = bond_count ? upload_bonds(bonds, cpu.cull) : 0;

  auto ta = Clock::now();
  if (ao != AoMode::off && !cpu.shade) bind_ao(params);
  if (ao == AoMode::vertex_cones && count)
    sphere_ambient(params, cpu.cones, spheres, count, sphere_buffer_.get(), sphere_ambient_,
                   sphere_ambient_capacity_, !cpu.shade);
  if (ao == AoMode::vertex_cones && drawn_ellipsoids)
    sphere_ambient(params, cpu.cones, ellipsoid_sphere_staging_.data(), drawn_ellipsoids,
                   ellipsoid_spheres_.get(), ellipsoid_ambient_, ellipsoid_ambient_capacity_, true);
  if (ao == AoMode::vertex_cones && drawn_bonds)
    sphere_ambient(params, cpu.cones, bond_atom_staging_.data(), bond_atom_staging_.size(),
                   bond_atoms_.get(), bond_ambient_, bond_ambient_capacity_, true);
  if (contact == ContactSource::lists) {
    cpu_.find_contacts(all, all_count, neighbours_, spheres, count, style.contact, style.max_radius,
                       bounds);
    if (!cpu.shade) upload_contacts();
  } else if (contact == ContactSource::grid) {
    contact_grid(sphere_buffer_.get(), spheres, count, bounds, style);
    contact_axes(sphere_buffer_.get(), count, style);
  }
  if (wait && !cpu.shade && ao == AoMode::vertex_cones &&
      (count || drawn_ellipsoids || drawn_bonds))
    glFinish();  // so that its time is its own, not the draw's
  times_.ambient = ms_since(ta);

  const WindowRect rect = window_rect(bounds, camera, projection);
  auto t1 = Clock::now();
  if (cpu.shade) {
    FrameImage& picture = read_back_.cpu_slot();
    cpu_.shade(spheres, count, ao == AoMode::vertex_cones ? &params : nullptr, rect.x, rect.y,
               rect.width, rect.height, camera, style, picture);
    read_back_.queue_cpu_slot();
    times_.draw = ms_since(t1);
    times_.read_back = 0;
    return;
  }
  const RayUniforms ray = ray_uniforms(camera, projection, width_, height_);
  clear_targets(style);
  const Drawn drawn{count, drawn_ellipsoids, drawn_bonds};
  visibility_pass(drawn, cpu.cull, rect, ray, camera, depth);
  shading_pass(ao, drawn, contact, rect, ray, camera, style);
  if (!outline.empty()) draw_outline(outline, camera, style, projection);
  check_gl("sphere draw");
  if (wait) glFinish();
  times_.draw = ms_since(t1);

  auto t2 = Clock::now();
  // Outside the particles' rectangle the picture is background, but where the outline is drawn.
  read_back_.start(style, width_, height_, camera.projection == Projection::perspective, depth,
                   outline.empty() ? rect : WindowRect{0, 0, width_, height_, false},
                   ambient_.get());
  times_.read_back = ms_since(t2);
}

void SphereRenderer::resize(int width, int height) {
  if (width == width_ && height == height_) return;
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  if (width < 1 || height < 1 || width > max_size || height > max_size)
    throw std::invalid_argument("image size " + std::to_string(width) + "x" +
                                std::to_string(height) + " is outside 1.." +
                                std::to_string(max_size) + " for this GL driver");
  width_ = width;
  height_ = height;
}

// The GL passes' targets at the image size (a frame the CPU shades needs none: llvmpipe's
// 15 MB at 1280x720, page by page, were a third of a first frame).
void SphereRenderer::make_targets() {
  if (targets_width_ == width_ && targets_height_ == height_) return;
  const int width = width_, height = height_;
  framebuffer_ = make_framebuffer();
  visibility_framebuffer_ = make_framebuffer();
  color_ = make_texture(GL_TEXTURE_2D);
  ambient_ = make_texture(GL_TEXTURE_2D);
  ids_ = make_texture(GL_TEXTURE_2D);
  depth_ = make_texture(GL_TEXTURE_2D);
  glTextureStorage2D(color_.get(), 1, GL_RGBA8, width, height);
  glTextureStorage2D(ambient_.get(), 1, GL_R32F, width, height);
  glTextureStorage2D(ids_.get(), 1, GL_R32UI, width, height);
  // An integer texture with a linear filter is incomplete: texelFetch would read zero.
  glTextureParameteri(ids_.get(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTextureParameteri(ids_.get(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTextureStorage2D(depth_.get(), 1, GL_DEPTH_COMPONENT32F, width, height);
  glNamedFramebufferTexture(framebuffer_.get(), GL_COLOR_ATTACHMENT0, color_.get(), 0);
  glNamedFramebufferTexture(framebuffer_.get(), GL_COLOR_ATTACHMENT1, ambient_.get(), 0);
  glNamedFramebufferTexture(framebuffer_.get(), GL_DEPTH_ATTACHMENT, depth_.get(), 0);
  // The visibility pass writes ids and depth; the shading pass samples the ids from a
  // framebuffer they are not attached to (no feedback loop), and the outline is depth-tested
  // against the same depth.
  glNamedFramebufferTexture(visibility_framebuffer_.get(), GL_COLOR_ATTACHMENT0, ids_.get(), 0);
  glNamedFramebufferTexture(visibility_framebuffer_.get(), GL_DEPTH_ATTACHMENT, depth_.get(), 0);
  for (const GlFramebuffer* f : {&framebuffer_, &visibility_framebuffer_})
    if (glCheckNamedFramebufferStatus(f->get(), GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("the offscreen framebuffer is incomplete");
  targets_width_ = width;
  targets_height_ = height;
  check_gl("framebuffer setup");
}

// The view distances of the bounds' corners (and of the outline's ends), padded.
DepthRange SphereRenderer::depth_range(const Bounds& bounds, const Camera& camera,
                                       const std::vector<Segment>& outline) const {
  double near = std::numeric_limits<double>::max(), far = -near;
  auto extend = [&](const std::array<double, 3>& lo, const std::array<double, 3>& hi, double pad) {
    for (int c = 0; c < 8; ++c) {
      glm::dvec3 p(c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]);
      double d = -camera.to_view(p).z;
      near = std::min(near, d - pad);
      far = std::max(far, d + pad);
    }
  };
  if (!bounds.empty()) extend(bounds.lo, bounds.hi, 0);
  for (const Segment& s : outline)
    for (const glm::dvec3& p : {s.from, s.to}) extend({p.x, p.y, p.z}, {p.x, p.y, p.z}, s.radius);
  if (near > far) near = -1, far = 1;
  double pad = std::max(kMinDepthRange, 1e-3 * (far - near));
  near -= pad;
  far += pad;
  if (camera.projection == Projection::perspective) near = std::max(near, 1e-4 * camera.distance);
  if (far <= near) far = near + kMinDepthRange;
  return {near, far};
}

void SphereRenderer::upload_spheres(const Sphere* spheres, size_t count) {
  auto t0 = Clock::now();
  upload(sphere_buffer_, sphere_capacity_, spheres, count * sizeof(Sphere));
  check_gl("sphere upload");
  glFinish();
  times_.upload = ms_since(t0);
}

// The ellipsoids to draw (`culled`: those the cull kept) as two buffers: their spheres and their
// shapes. Returns how many.
size_t SphereRenderer::upload_ellipsoids(const Ellipsoid* ellipsoids, size_t count, bool culled) {
  auto t0 = Clock::now();
  ellipsoid_sphere_staging_.resize(count);
  ellipsoid_shape_staging_.resize(8 * count);
  size_t n = 0;
  for (size_t k = 0; k < count; ++k) {
    if (culled && !cpu_.ellipsoid_shown(k)) continue;
    const Ellipsoid& e = ellipsoids[k];
    ellipsoid_sphere_staging_[n] = e.sphere;
    // Drawn and splatted whole whatever their opacity: so is their own splat in the cones.
    ellipsoid_sphere_staging_[n].rgba |= 0xff000000u;
    float* shape = &ellipsoid_shape_staging_[8 * n++];
    std::memcpy(shape, e.shape, sizeof e.shape);
    shape[3] = 0;
    std::memcpy(shape + 4, e.quat, sizeof e.quat);
  }
  upload(ellipsoid_spheres_, ellipsoid_sphere_capacity_, ellipsoid_sphere_staging_.data(),
         n * sizeof(Sphere));
  upload(ellipsoid_shapes_, ellipsoid_shape_capacity_, ellipsoid_shape_staging_.data(),
         8 * n * sizeof(float));
  check_gl("ellipsoid upload");
  times_.drawn += n;
  times_.upload += ms_since(t0);
  return n;
}

// The half bonds to draw (`culled`: those the cull kept) and the atoms they start at. Returns
// how many halves.
size_t SphereRenderer::upload_bonds(const BondSet* bonds, bool culled) {
  auto t0 = Clock::now();
  bond_staging_.clear();
  bond_atom_staging_.clear();
  // Each atom of a half kept, once, at its index in the staging (-1: none yet).
  bond_atom_index_.assign(bonds->atoms.size(), -1);
  for (size_t k = 0; k < bonds->halves.size(); ++k) {
    if (culled && !cpu_.bond_shown(k)) continue;
    Bond h = bonds->halves[k];
    int32_t& index = bond_atom_index_[h.atom];
    if (index < 0) {
      index = int32_t(bond_atom_staging_.size());
      bond_atom_staging_.push_back(bonds->atoms[h.atom]);
    }
    h.atom = uint32_t(index);
    bond_staging_.push_back(h);
  }
  upload(bond_atoms_, bond_atom_capacity_, bond_atom_staging_.data(),
         bond_atom_staging_.size() * sizeof(Sphere));
  upload(bonds_, bond_capacity_, bond_staging_.data(), bond_staging_.size() * sizeof(Bond));
  check_gl("bond upload");
  times_.drawn += bond_staging_.size();
  times_.upload += ms_since(t0);
  return bond_staging_.size();
}

void SphereRenderer::bind_ao(const AoParams& ao) {
  glNamedBufferSubData(ao_block_.get(), 0, sizeof ao, &ao);
  glBindBufferBase(GL_UNIFORM_BUFFER, kAoBlockBinding, ao_block_.get());
  glBindTextureUnit(kDensityUnit, volume_.texture());
}

// vertex_cones: the six axis factors of every sphere to be drawn (`spheres`, the CPU's copy of
// buffer `buffer`, into `ambient`), before the draw reads them. On the CPU where the plan says
// (`cpu`), uploaded unless the CPU shades the frame too (`upload` false).
void SphereRenderer::sphere_ambient(const AoParams& ao, bool cpu, const Sphere* spheres,
                                    size_t count, GLuint buffer, GlBuffer& ambient,
                                    size_t& capacity, bool upload) {
  const std::vector<uint32_t>* factors = cpu ? &cpu_.sphere_ambient(ao, spheres, count) : nullptr;
  if (!upload) return;
  reserve(ambient, capacity, std::max<size_t>(count, 1) * 2 * sizeof(uint32_t), GL_STREAM_DRAW);
  if (factors) {
    glNamedBufferSubData(ambient.get(), 0, GLsizeiptr(2 * count * sizeof(uint32_t)),
                         factors->data());
    return;
  }
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, buffer);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, ambient.get());
  for (size_t first = 0; first < count; first += kMaxGroups * 64) {
    // Rows of at most kMaxGroups groups; the shader's index is offset by the row's first sphere.
    const size_t n = std::min(count - first, kMaxGroups * 64);
    sphere_ao_program_.dispatch(count, first, (n + 63) / 64);
  }
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
}

void SphereRenderer::clear_targets(const RenderStyle& style) {
  glViewport(0, 0, width_, height_);
  glDisable(GL_BLEND);
  const float background[4] = {style.background[0], style.background[1], style.background[2], 1};
  glClearNamedFramebufferfv(framebuffer_.get(), GL_COLOR, 0, background);
  // The ambient-factor attachment is written only when it is read back: llvmpipe pays per
  // attachment and pixel.
  const GLenum both[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  glNamedFramebufferDrawBuffers(framebuffer_.get(), style.read_ambient ? 2 : 1, both);
  if (style.read_ambient) {
    const float no_sphere = std::numeric_limits<float>::quiet_NaN();
    glClearNamedFramebufferfv(framebuffer_.get(), GL_COLOR, 1, &no_sphere);
  }
}

// The first pass: the nearest particle's id and depth in each pixel. After culling (`culled`)
// the CPU has found them for the spheres (OcclusionCuller::ids): they are uploaded, and only the
// ellipsoids are drawn, depth-tested against them.
void SphereRenderer::visibility_pass(Drawn drawn, bool culled, const WindowRect& r,
                                     const RayUniforms& ray, const Camera& camera,
                                     DepthRange depth) {
  glBindFramebuffer(GL_FRAMEBUFFER, visibility_framebuffer_.get());
  const GLuint none = 0;
  glClearNamedFramebufferuiv(visibility_framebuffer_.get(), GL_COLOR, 0, &none);
  const float far = 1;
  glClearNamedFramebufferfv(visibility_framebuffer_.get(), GL_DEPTH, 0, &far);
  if (culled) {
    // Only the particles' window rectangle: outside it the culler found nothing.
    cpu_.culler().window_depths(camera, depth.near, depth.far, r.x, r.y, r.width, r.height,
                                window_depth_);
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, width_);
    glTextureSubImage2D(ids_.get(), 0, r.x, r.y, r.width, r.height, GL_RED_INTEGER, GL_UNSIGNED_INT,
                        cpu_.culler().ids().data() + size_t(r.y) * width_ + r.x);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    glTextureSubImage2D(depth_.get(), 0, r.x, r.y, r.width, r.height, GL_DEPTH_COMPONENT, GL_FLOAT,
                        window_depth_.data());
  }
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glBindVertexArray(sphere_vao_.get());
  if (drawn.spheres && !culled) {
    sphere_visibility_.set_ray(ray);
    sphere_visibility_.use();
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, sphere_buffer_.get());
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(6 * drawn.spheres));
  }
  if (drawn.ellipsoids) {
    ellipsoid_visibility_.set_ray(ray);
    ellipsoid_visibility_.use();
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, ellipsoid_spheres_.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, ellipsoid_shapes_.get());
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(6 * drawn.ellipsoids));
  }
  if (drawn.bonds) {
    // Perspective: each box's faces towards the eye only, so every covered pixel's hit is found
    // once (an orthographic frame draws a quad per half, which faces the eye).
    if (ray.perspective) glEnable(GL_CULL_FACE), glCullFace(GL_BACK);
    bond_visibility_.set_ray(ray);
    bond_visibility_.use();
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, bond_atoms_.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, bonds_.get());
    glDrawArrays(GL_TRIANGLES, 0, GLsizei((ray.perspective ? 36 : 6) * drawn.bonds));
    glDisable(GL_CULL_FACE);
  }
}

// The window rectangle of `bounds` (a pixel's margin), or the whole picture when the bounds are
// empty or reach behind the eye.
WindowRect SphereRenderer::window_rect(const Bounds& bounds, const Camera& camera,
                                       const glm::mat4& projection) const {
  const WindowRect all{0, 0, width_, height_, false};
  if (bounds.empty()) return all;
  const glm::mat4 to_clip = projection * camera.view_matrix();
  double lo[2] = {1e30, 1e30}, hi[2] = {-1e30, -1e30};
  for (int c = 0; c < 8; ++c) {
    const glm::vec4 p = to_clip * glm::vec4(float(c & 1 ? bounds.hi[0] : bounds.lo[0]),
                                            float(c & 2 ? bounds.hi[1] : bounds.lo[1]),
                                            float(c & 4 ? bounds.hi[2] : bounds.lo[2]), 1.0f);
    if (p.w <= 0) return all;
    const double x = (p.x / p.w * 0.5 + 0.5) * width_, y = (p.y / p.w * 0.5 + 0.5) * height_;
    lo[0] = std::min(lo[0], x), hi[0] = std::max(hi[0], x);
    lo[1] = std::min(lo[1], y), hi[1] = std::max(hi[1], y);
  }
  const int x0 = int(std::clamp(std::floor(lo[0]) - 1, 0.0, double(width_)));
  const int y0 = int(std::clamp(std::floor(lo[1]) - 1, 0.0, double(height_)));
  const int x1 = int(std::clamp(std::ceil(hi[0]) + 1, 0.0, double(width_)));
  const int y1 = int(std::clamp(std::ceil(hi[1]) + 1, 0.0, double(height_)));
  return {x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0), true};
}

// The second: each covered pixel shaded once, over the depth the first left.
ShadeProgram& SphereRenderer::shade_program(AoMode ao, bool ellipsoids, bool bonds, ShadePass pass,
                                            ContactSource contact) {
  ShadeProgram& program = pass == ShadePass::span     ? depths_programs_[0][bonds]
                          : pass == ShadePass::layers ? depths_programs_[1][bonds]
                          : pass == ShadePass::sums
                              ? transparent_programs_[int(contact)][bonds][int(ao)]
                              : shade_programs_[int(contact)][ellipsoids][bonds][int(ao)];
  if (!program.built()) program = ShadeProgram(ao, ellipsoids, bonds, pass, contact);
  return program;
}

void SphereRenderer::contact_grid(GLuint drawn, const Sphere* spheres, size_t count,
                                  const Bounds& bounds, const RenderStyle& style) {
  float r_max = style.max_radius;  // every rank's, from the pipeline; else these spheres'
  if (!(r_max > 0)) {
    for (size_t i = 0; i < count; ++i) r_max = std::max(r_max, spheres[i].radius);
    for (const Sphere& s : neighbours_) r_max = std::max(r_max, s.radius);
  }
  const float lo[3] = {float(bounds.lo[0]), float(bounds.lo[1]), float(bounds.lo[2])};
  const float hi[3] = {float(bounds.hi[0]), float(bounds.hi[1]), float(bounds.hi[2])};
  ContactGrid& g = contact_lattice_;
  set_contact_lattice(lo, hi, style.contact, r_max, g);
  const size_t cells = g.cells(), halo = neighbours_.size(), all = count + halo;
  const size_t blocks = (cells + 1023) / 1024;  // contact_grid.comp's kBlock
  reserve(contact_halo_, contact_halo_capacity_, std::max<size_t>(1, halo) * sizeof(Sphere),
          GL_STREAM_DRAW);
  if (halo)
    glNamedBufferSubData(contact_halo_.get(), 0, GLsizeiptr(halo * sizeof(Sphere)),
                         neighbours_.data());
  reserve(contact_cells_, contact_cells_capacity_, (cells + 1) * sizeof(uint32_t), GL_STREAM_DRAW);
  reserve(contact_counts_, contact_counts_capacity_, cells * sizeof(uint32_t), GL_STREAM_DRAW);
  reserve(contact_blocks_, contact_blocks_capacity_, blocks * sizeof(uint32_t), GL_STREAM_DRAW);
  reserve(contact_spheres_, contact_spheres_capacity_, std::max<size_t>(1, all) * 4 * sizeof(float),
          GL_STREAM_DRAW);
  reserve(contact_opacity_, contact_opacity_capacity_, std::max<size_t>(1, all) * sizeof(float),
          GL_STREAM_DRAW);
  if (!contact_grid_program_) contact_grid_program_ = std::make_unique<ContactGridProgram>();
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, drawn);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 12, contact_cells_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 13, contact_spheres_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 14, contact_counts_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 15, contact_blocks_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 16, contact_halo_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 17, contact_opacity_.get());
  ContactGridProgram& grid = *contact_grid_program_;
  grid.set(g, count, halo);
  const GLuint zero = 0;
  auto clear_counts = [&] {
    glClearNamedBufferSubData(contact_counts_.get(), GL_R32UI, 0,
                              GLsizeiptr(cells * sizeof(uint32_t)), GL_RED_INTEGER, GL_UNSIGNED_INT,
                              &zero);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  };
  clear_counts();
  grid.dispatch(0, all, kMaxGroups);     // count
  grid.dispatch(1, blocks, kMaxGroups);  // the blocks' totals
  grid.dispatch(2, 1, kMaxGroups);       // their offsets
  grid.dispatch(3, blocks, kMaxGroups);  // the cells' starts
  clear_counts();
  grid.dispatch(4, all, kMaxGroups);    // the spheres into their cells
  grid.dispatch(5, cells, kMaxGroups);  // each cell's in position order
}

void SphereRenderer::contact_axes(GLuint shaded, size_t count, const RenderStyle& style) {
  reserve(contact_axes_, contact_axes_capacity_, std::max<size_t>(1, 6 * count) * sizeof(float),
          GL_STREAM_DRAW);
  if (!contact_axes_program_) contact_axes_program_ = std::make_unique<ContactAxesProgram>();
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, shaded);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 11, contact_axes_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 12, contact_cells_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 13, contact_spheres_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 17, contact_opacity_.get());
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  for (size_t first = 0; first < count; first += kMaxGroups * 64) {
    const size_t n = std::min(count - first, kMaxGroups * 64);
    contact_axes_program_->dispatch(contact_lattice_, style.contact, count, first, (n + 63) / 64);
  }
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
}

// The CPU's contact lists as shade.frag's CONTACT reads them: per sphere its range, two vec4
// per neighbour, six axis terms.
void SphereRenderer::upload_contacts() {
  const ContactLists& c = cpu_.contacts();
  const size_t spheres = c.first.size();
  // The parts one after the other: each as far as its spheres' lists reach.
  std::vector<size_t> used(c.parts.size(), 0), at(c.parts.size() + 1, 0);
  for (size_t k = 0; k < spheres; ++k)
    used[c.part[k]] = std::max<size_t>(used[c.part[k]], c.last[k]);
  for (size_t p = 0; p < used.size(); ++p) at[p + 1] = at[p] + used[p];
  contact_range_staging_.resize(2 * spheres);
  for (size_t k = 0; k < spheres; ++k) {
    const uint32_t base = uint32_t(at[c.part[k]]);
    contact_range_staging_[2 * k] = base + c.first[k];
    contact_range_staging_[2 * k + 1] = base + c.last[k];
  }
  contact_near_staging_.resize(8 * at.back());
  for (size_t p = 0; p < used.size(); ++p) {
    const ContactColumns& n = c.parts[p];
    for (size_t j = 0; j < used[p]; ++j) {
      float* v = contact_near_staging_.data() + 8 * (at[p] + j);
      v[0] = n.u[0][j], v[1] = n.u[1][j], v[2] = n.u[2][j], v[3] = n.reach[j];
      v[4] = n.inv_radius[j], v[5] = n.radius[j], v[6] = n.weight[j], v[7] = 0;
    }
  }
  upload(contact_range_, contact_range_capacity_, contact_range_staging_.data(),
         std::max<size_t>(1, contact_range_staging_.size()) * sizeof(uint32_t));
  upload(contact_near_, contact_near_capacity_, contact_near_staging_.data(),
         std::max<size_t>(1, contact_near_staging_.size()) * sizeof(float));
  upload(contact_axes_, contact_axes_capacity_, c.axes.data(),
         std::max<size_t>(1, c.axes.size()) * sizeof(float));
}

void SphereRenderer::make_transparency_targets() {
  if (transparency_width_ == width_ && transparency_height_ == height_) return;
  opaque_depth_ = make_texture(GL_TEXTURE_2D);
  depths_ = make_texture(GL_TEXTURE_2D_ARRAY);
  sums_ = make_texture(GL_TEXTURE_2D_ARRAY);
  transparent_framebuffer_ = make_framebuffer();
  glTextureStorage2D(opaque_depth_.get(), 1, GL_R32F, width_, height_);
  glTextureParameteri(opaque_depth_.get(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTextureParameteri(opaque_depth_.get(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTextureStorage3D(depths_.get(), 1, GL_R32UI, width_, height_, TransparentDepths::kPlanes);
  // Sampled by the sums pass: an integer texture is complete only with nearest filters.
  glTextureParameteri(depths_.get(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTextureParameteri(depths_.get(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTextureStorage3D(sums_.get(), 1, GL_R32UI, width_, height_, TransparentSums::kPlanes);
  // The fragments write only the sums (image stores): the framebuffer is a size, no targets.
  glNamedFramebufferParameteri(transparent_framebuffer_.get(), GL_FRAMEBUFFER_DEFAULT_WIDTH,
                               width_);
  glNamedFramebufferParameteri(transparent_framebuffer_.get(), GL_FRAMEBUFFER_DEFAULT_HEIGHT,
                               height_);
  transparency_width_ = width_, transparency_height_ = height_;
  check_gl("transparency setup");
}

// On a software rasterizer the CPU adds the spheres where it would shade them (CpuPasses::plan):
// llvmpipe runs the program's five image atomics a lane at a time (bench/RESULTS.md,
// "Transparency"); GL draws the half bonds, and the spheres elsewhere.
SphereRenderer::TransparentSplit SphereRenderer::transparent_split(
    size_t count, const BondSet* bonds, const Bounds& bounds, const Camera& camera,
    const RenderStyle& style, const std::vector<float>& depth) {
  context_->make_current();
  resize(camera.width, camera.height);
  if (depth.size() != size_t(width_) * height_)
    throw std::logic_error("transparent pass: the opaque depth is not the picture's size");
  TransparentSplit t;
  t.range = depth_range(bounds, camera, {});
  t.ao = volume_.has() ? style.ao : AoMode::off;
  t.params = t.ao != AoMode::off ? ao_params(style, volume_.grid()) : AoParams{};
  t.cpu = cpu_.plan(t.ao, style, camera, 0, false);
  t.halves = bonds && !bonds->empty() ? bonds->halves.size() : 0;
  t.gl_spheres = t.cpu.shade ? 0 : count;
  return t;
}

// The first two passes: GL's part, then the CPU's taken into the same planes.
void SphereRenderer::transparent_depths(DepthsPass pass, const Sphere* spheres, size_t count,
                                        const BondSet* bonds, const Bounds& bounds,
                                        const Camera& camera, const RenderStyle& style,
                                        const std::vector<float>& depth,
                                        TransparentDepths& depths) {
  const TransparentSplit t = transparent_split(count, bonds, bounds, camera, style, depth);
  // The layers add into the bins that the span's clear left zero (and the span's combination
  // over the ranks leaves alone): no second fill of eight planes.
  if (pass == DepthsPass::span)
    depths.clear(width_, height_);
  else
    check_depths(depths);
  if (t.gl_spheres || t.halves)
    transparent_gl(spheres, t.gl_spheres, bonds, t.cpu.cones, t.range, camera, style, depth,
                   pass == DepthsPass::span ? ShadePass::span : ShadePass::layers, depths,
                   depths.planes);
  if (t.cpu.shade && count)
    cpu_.take_transparent_depths(pass, spheres, count, depth.data(), camera, depths);
}

void SphereRenderer::check_depths(const TransparentDepths& depths) const {
  if (depths.width != width_ || depths.height != height_ ||
      depths.planes.size() != TransparentDepths::kPlanes * depths.pixels())
    throw std::logic_error("transparent pass: the depths are not the picture's size");
}

void SphereRenderer::transparent_sums(const Sphere* spheres, size_t count, const Sphere* opaque,
                                      size_t opaque_count, const BondSet* bonds,
                                      const Bounds& bounds, const Camera& camera,
                                      const RenderStyle& style, const std::vector<float>& depth,
                                      const TransparentDepths& depths, TransparentSums& sums) {
  const TransparentSplit t = transparent_split(count, bonds, bounds, camera, style, depth);
  check_depths(depths);
  sums.width = width_, sums.height = height_;
  sums.planes.assign(TransparentSums::kPlanes * sums.pixels(), 0);
  // The see-through spheres are shaded as the opaque ones: vertex_cones' contact term where the
  // draw took it (from the same occluders: the opaque spheres, the other ranks' and the
  // see-through ones), else the near sample. Listed by the CPU, or searched for in the GPU's
  // grid, whose opaque spheres are the draw's, in its buffer (a GPU draws them all, unculled).
  const ContactSource contact = t.ao != AoMode::vertex_cones || style.contact <= 0 || !count
                                    ? ContactSource::none
                                : t.cpu.cull      ? ContactSource::lists
                                : !cpu_.culling() ? ContactSource::grid
                                                  : ContactSource::none;
  if (contact == ContactSource::lists)
    cpu_.find_contacts(opaque, opaque_count, neighbours_, spheres, count, style.contact,
                       style.max_radius, bounds);
  else if (contact == ContactSource::grid)
    contact_grid(sphere_buffer_.get(), opaque, opaque_count, bounds, style);
  if (t.gl_spheres || t.halves)
    transparent_gl(spheres, t.gl_spheres, bonds, t.cpu.cones, t.range, camera, style, depth,
                   ShadePass::sums, depths, sums.planes, contact);
  if (t.cpu.shade && count) {
    if (t.ao == AoMode::vertex_cones) cpu_.sphere_ambient(t.params, spheres, count);
    cpu_.add_transparent(spheres, count, t.ao == AoMode::vertex_cones ? &t.params : nullptr,
                         depth.data(), depths, camera, style, contact == ContactSource::lists,
                         sums);
  }
}

void SphereRenderer::transparent_gl(const Sphere* spheres, size_t count, const BondSet* bonds,
                                    bool cpu_cones, DepthRange range, const Camera& camera,
                                    const RenderStyle& style, const std::vector<float>& depth,
                                    ShadePass pass, const TransparentDepths& depths,
                                    std::vector<uint32_t>& out, ContactSource contact) {
  make_transparency_targets();
  const bool sums = pass == ShadePass::sums;
  const glm::mat4 projection = camera.projection_matrix(range.near, range.far);
  // The depths need no shading: no AO.
  const AoMode ao = volume_.has() && sums ? style.ao : AoMode::off;
  const AoParams params = ao != AoMode::off ? ao_params(style, volume_.grid()) : AoParams{};
  upload(transparent_spheres_, transparent_capacity_, spheres, count * sizeof(Sphere));
  // The half bonds into the opaque frame's bond buffers (its draw has them already).
  const size_t halves = bonds && !bonds->empty() ? upload_bonds(bonds, false) : 0;
  if (ao != AoMode::off) bind_ao(params);
  if (ao == AoMode::vertex_cones && count)
    sphere_ambient(params, cpu_cones, spheres, count, transparent_spheres_.get(),
                   transparent_ambient_, transparent_ambient_capacity_, true);
  if (ao == AoMode::vertex_cones && halves)
    sphere_ambient(params, cpu_cones, bond_atom_staging_.data(), bond_atom_staging_.size(),
                   bond_atoms_.get(), bond_ambient_, bond_ambient_capacity_, true);
  if (!count) contact = ContactSource::none;
  if (contact == ContactSource::lists)
    upload_contacts();
  else if (contact == ContactSource::grid)  // the grid: transparent_sums built it
    contact_axes(transparent_spheres_.get(), count, style);
  glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glTextureSubImage2D(opaque_depth_.get(), 0, 0, 0, width_, height_, GL_RED, GL_FLOAT,
                      depth.data());
  const size_t plane = size_t(width_) * height_;
  // The depths as the pass starts from (the span's: none yet; the layers': the combined span,
  // no bins yet), or as the sums' weights read them.
  glTextureSubImage3D(depths_.get(), 0, 0, 0, 0, width_, height_, TransparentDepths::kPlanes,
                      GL_RED_INTEGER, GL_UNSIGNED_INT, depths.planes.data());
  GlTexture& target = sums ? sums_ : depths_;
  const int planes = sums ? TransparentSums::kPlanes : TransparentDepths::kPlanes;
  if (sums) {
    const GLuint zero = 0;
    glClearTexImage(sums_.get(), 0, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, transparent_framebuffer_.get());
  glViewport(0, 0, width_, height_);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glBindTextureUnit(kOpaqueDepthUnit, opaque_depth_.get());
  if (sums) glBindTextureUnit(kTransparentDepthsUnit, depths_.get());
  glBindImageTexture(0, target.get(), 0, GL_TRUE, 0, GL_READ_WRITE, GL_R32UI);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, transparent_spheres_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, bond_atoms_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, bonds_.get());
  if (ao == AoMode::vertex_cones) {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, transparent_ambient_.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 8, bond_ambient_.get());
  }
  glBindVertexArray(sphere_vao_.get());
  const RayUniforms ray = ray_uniforms(camera, projection, width_, height_);
  const glm::mat4 view_to_world = glm::inverse(camera.view_matrix());
  const glm::mat4 view_to_texture =
      ao != AoMode::off ? world_to_texture(volume_.grid()) * view_to_world : glm::mat4(1.0f);
  for (const bool of_bonds : {false, true}) {
    const size_t n = of_bonds ? halves : count;
    if (!n) continue;
    const ContactSource source = of_bonds ? ContactSource::none : contact;  // spheres only
    ShadeProgram& program = shade_program(ao, false, of_bonds, pass, source);
    program.set_ray(ray);
    program.set_lights(dump_image_lights(style));
    program.set_view(view_to_world, view_to_texture, int(style.shade));
    program.set_picture_height(height_);
    set_contact(program, source, style);
    program.use();
    // Perspective bonds are boxes: their faces towards the eye only, so that each covered
    // pixel adds a half once (as visibility_pass draws them).
    if (of_bonds && ray.perspective) glEnable(GL_CULL_FACE), glCullFace(GL_BACK);
    glDrawArrays(GL_TRIANGLES, 0, GLsizei((of_bonds && ray.perspective ? 36 : 6) * n));
    glDisable(GL_CULL_FACE);
  }
  glEnable(GL_DEPTH_TEST);
  glMemoryBarrier(GL_TEXTURE_UPDATE_BARRIER_BIT);
  glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  out.resize(planes * plane);
  for (int k = 0; k < planes; ++k)  // a plane at a time: GLsizei counts bytes
    glGetTextureSubImage(target.get(), 0, 0, 0, k, width_, height_, 1, GL_RED_INTEGER,
                         GL_UNSIGNED_INT, GLsizei(plane * sizeof(uint32_t)),
                         out.data() + k * plane);
  check_gl("transparent spheres");
}

void SphereRenderer::set_contact(ShadeProgram& program, ContactSource contact,
                                 const RenderStyle& style) {
  if (contact == ContactSource::none) return;
  program.set_contact(style.contact_strength, kContactShare);
  if (contact == ContactSource::grid)
    set_contact_grid(program.program(), contact_lattice_, style.contact);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 9, contact_range_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 10, contact_near_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 11, contact_axes_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 12, contact_cells_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 13, contact_spheres_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 17, contact_opacity_.get());
}

void SphereRenderer::shading_pass(AoMode ao, Drawn drawn, ContactSource contact,
                                  const WindowRect& rect, const RayUniforms& ray,
                                  const Camera& camera, const RenderStyle& style) {
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_.get());
  if (drawn.spheres || drawn.ellipsoids || drawn.bonds) {
    // Only where the first pass left a particle (nearer than the far plane): the test comes
    // before the shader (it writes no depth), and llvmpipe skips blocks that it fails whole.
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GREATER);
    glDepthMask(GL_FALSE);
    // Only over the particles' window rectangle: a pixel costs llvmpipe a shader run even where
    // nothing was drawn (a small cell in a large picture: most of it).
    const bool scissor = rect.bounded;
    if (scissor) {
      glEnable(GL_SCISSOR_TEST);
      glScissor(rect.x, rect.y, rect.width, rect.height);
    }
    ShadeProgram& program =
        shade_program(ao, drawn.ellipsoids > 0, drawn.bonds > 0, ShadePass::opaque, contact);
    program.set_ray(ray);
    set_contact(program, contact, style);
    program.set_lights(dump_image_lights(style));
    const glm::mat4 view_to_world = glm::inverse(camera.view_matrix());
    const glm::mat4 view_to_texture =
        ao != AoMode::off ? world_to_texture(volume_.grid()) * view_to_world : glm::mat4(1.0f);
    program.set_view(view_to_world, view_to_texture, int(style.shade));
    program.use();
    glBindTextureUnit(kIdsUnit, ids_.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, sphere_buffer_.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, ellipsoid_shapes_.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, ellipsoid_spheres_.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, bond_atoms_.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, bonds_.get());
    if (ao == AoMode::vertex_cones) {
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, sphere_ambient_.get());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, ellipsoid_ambient_.get());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 8, bond_ambient_.get());
    }
    glDrawArrays(GL_TRIANGLES, 0, 3);
    if (scissor) glDisable(GL_SCISSOR_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
  }
}

void SphereRenderer::set_volume(const DensityVolume& volume) {
  context_->make_current();
  auto t = Clock::now();
  if (const DensityVolume* kept = cpu_.keep(volume))
    volume_.upload_later(kept);
  else
    volume_.upload(volume);
  times_.volume = ms_since(t);
}

void SphereRenderer::exchange_volume(DensityVolume& volume) {
  if (!cpu_.cones()) return set_volume(volume);
  auto t = Clock::now();
  volume_.upload_later(cpu_.exchange(volume));
  times_.volume = ms_since(t);
}

void SphereRenderer::build_volume(const Sphere* spheres, size_t count, const VolumeGrid& grid,
                                  float g) {
  context_->make_current();
  auto t = Clock::now();
  cpu_.drop_volume();
  volume_.build(spheres, count, grid, g);
  glFinish();
  times_.volume = ms_since(t);
}

std::string SphereRenderer::speed_hint() const {
  // llvmpipe's render targets are Mesa's malloc'd memory, which only glibc's tunable puts on huge
  // pages (huge_pages.h).
  if (context_->renderer().find("llvmpipe") == std::string::npos || huge_pages_for_malloc())
    return "";
  return "on llvmpipe frames draw 2-3x faster with transparent huge pages for malloc'd memory: "
         "export GLIBC_TUNABLES=glibc.malloc.hugetlb=1 before the run";
}

int SphereRenderer::max_volume_edge() {
  context_->make_current();
  GLint edge = 0;
  glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &edge);
  return edge;
}

VolumeData SphereRenderer::read_volume(int level) {
  context_->make_current();
  return volume_.read(level);
}

void SphereRenderer::draw_outline(const std::vector<Segment>& outline, const Camera& camera,
                                  const RenderStyle& style, const glm::mat4& projection) {
  const std::vector<float> vertices = outline_vertices(outline, camera);
  const size_t bytes = vertices.size() * sizeof(float);
  if (bytes > outline_capacity_) {
    outline_capacity_ = bytes;
    glNamedBufferData(box_buffer_.get(), GLsizeiptr(bytes), nullptr, GL_DYNAMIC_DRAW);
  }
  glNamedBufferSubData(box_buffer_.get(), 0, GLsizeiptr(bytes), vertices.data());
  box_program_.set(dump_image_lights(style), projection);
  box_program_.use();
  glBindVertexArray(box_vao_.get());
  glDrawArrays(GL_TRIANGLES, 0, GLsizei(vertices.size() / kOutlineFloats));
}

}  // namespace osao
