#include "sphere_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "clock.h"
#include "outline.h"
#include "shading.h"

namespace osao {

namespace {

// The largest finite limits GL can represent are far beyond MD boxes; this keeps the depth range
// non-degenerate for one particle or a flat layer.
constexpr double kMinDepthRange = 1e-3;

// The cone modes' attenuation at `strength 1`, relative to a random packing's 3 / (4 r).
constexpr double kConeStrength = 0.6;

// Work groups per compute dispatch row (GL guarantees at least 65535).
constexpr size_t kMaxGroups = 65535;

// Floats per vertex of the box and axes strips and caps (box.vert).
constexpr int kOutlineFloats = 15;

}  // namespace

SphereRenderer::SphereRenderer(int device_index)
    : context_(std::make_unique<EglContext>(device_index)),
      culling_(context_->is_software()),
      cpu_cones_(context_->is_software()),
      cpu_shading_(context_->is_software()),
      overlap_(!context_->is_software()) {
  // The visibility pass (docs/design.md, "Deferred shading"), then one shading program per AO
  // mode over the whole picture.
  sphere_visibility_ = Program({{GL_VERTEX_SHADER, {"sphere.vert"}},
                                {GL_FRAGMENT_SHADER, {"impostor.glsl", "sphere.frag"}}});
  ellipsoid_visibility_ = Program({{GL_VERTEX_SHADER, {"ellipsoid.glsl", "ellipsoid.vert"}},
                                   {GL_FRAGMENT_SHADER, {"impostor.glsl", "ellipsoid.frag"}}});
  const char* ao_defines[kAoModes] = {"AO_OFF", "AO_FRAGMENT", "AO_VERTEX", "AO_FRAGMENT_CONES",
                                      "AO_VERTEX_CONES"};
  for (int e = 0; e < 2; ++e)
    for (int m = 0; m < kAoModes; ++m) {
      std::vector<std::string> defines = {ao_defines[m]};
      if (e) defines.push_back("ELLIPSOIDS");
      shade_programs_[e][m] = Program(
          {{GL_VERTEX_SHADER, {"fullscreen.vert"}},
           {GL_FRAGMENT_SHADER,
            {"lighting.glsl", "ambient.glsl", "impostor.glsl", "ellipsoid.glsl", "shade.frag"}}},
          defines);
    }
  splat_program_ = Program({{GL_COMPUTE_SHADER, {"splat.comp"}}});
  resolve_program_ = Program({{GL_COMPUTE_SHADER, {"resolve.comp"}}});
  downsample_program_ = Program({{GL_COMPUTE_SHADER, {"downsample.comp"}}});
  sphere_ao_program_ =
      Program({{GL_COMPUTE_SHADER, {"ambient.glsl", "sphere_ao.comp"}}}, {"AO_VERTEX_CONES"});
  sphere_ambient_ = make_buffer();
  splat_spheres_ = make_buffer();
  splat_sums_ = make_buffer();
  box_program_ = Program(
      {{GL_VERTEX_SHADER, {"box.vert"}}, {GL_FRAGMENT_SHADER, {"lighting.glsl", "box.frag"}}});

  static_assert(sizeof(Sphere) == 5 * sizeof(float), "sphere.vert reads five words per sphere");
  sphere_vao_ = make_vertex_array();  // no attributes: the vertex shader pulls from a buffer
  sphere_buffer_ = make_buffer();
  static_assert(sizeof(Ellipsoid) == 12 * sizeof(float), "a Sphere, then shape and quaternion");
  ellipsoid_spheres_ = make_buffer();
  ellipsoid_shapes_ = make_buffer();
  ellipsoid_ambient_ = make_buffer();

  box_vao_ = make_vertex_array();
  box_buffer_ = make_buffer();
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

SphereRenderer::~SphereRenderer() {
  // GL names must go while the context is current, before the context itself.
  context_->make_current();
  drop_pending();
  reads_.clear();
  sphere_visibility_ = Program();
  ellipsoid_visibility_ = Program();
  for (auto& programs : shade_programs_)
    for (auto& p : programs) p = Program();
  ellipsoid_spheres_.reset();
  ellipsoid_shapes_.reset();
  ellipsoid_ambient_.reset();
  splat_program_ = Program();
  resolve_program_ = Program();
  downsample_program_ = Program();
  sphere_ao_program_ = Program();
  sphere_ambient_.reset();
  splat_spheres_.reset();
  splat_sums_.reset();
  volume_.reset();
  ambient_.reset();
  box_program_ = Program();
  sphere_vao_.reset();
  box_vao_.reset();
  sphere_buffer_.reset();
  box_buffer_.reset();
  framebuffer_.reset();
  visibility_framebuffer_.reset();
  color_.reset();
  ids_.reset();
  depth_.reset();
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

void SphereRenderer::set_lighting(Program& p, const RenderStyle& style) {
  const Lights L = dump_image_lights(style);
  glProgramUniform3fv(p.get(), p.uniform("key_dir"), 1, L.key);
  glProgramUniform3fv(p.get(), p.uniform("fill_dir"), 1, L.fill);
  glProgramUniform3fv(p.get(), p.uniform("back_dir"), 1, L.back);
  glProgramUniform3fv(p.get(), p.uniform("key_half"), 1, L.key_half);
  glProgramUniform3fv(p.get(), p.uniform("light_strength"), 1, L.strength);
  glProgramUniform1f(p.get(), p.uniform("ambient"), L.ambient);
  glProgramUniform1f(p.get(), p.uniform("shiny"), L.shiny);
}

// The view distances of the bounds' corners (and of the outline's ends), padded.
SphereRenderer::DepthRange SphereRenderer::depth_range(const Bounds& bounds, const Camera& camera,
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

// Culls (software rasterizers, orthographic views) and uploads the spheres to draw (unless the
// CPU shades them: `upload` false); returns how many there are, and points `spheres` at them.
// After cull_together, the spheres are culled already.
size_t SphereRenderer::cull_and_upload(const Sphere*& spheres, size_t count, const Camera& camera,
                                       bool upload) {
  auto tc = Clock::now();
  if (culling_ && camera.projection == Projection::orthographic && !culled_together_) {
    culler_.cull(spheres, count, camera, visible_);
    spheres = visible_.data();
    count = visible_.size();
  }
  cpu_visibility_ = culled_together_ || (culling_ && camera.projection == Projection::orthographic);
  times_.cull += ms_since(tc);
  times_.drawn = count;

  times_.upload = 0;
  if (!upload) return count;
  auto t0 = Clock::now();
  size_t bytes = count * sizeof(Sphere);
  if (bytes > sphere_capacity_) {
    sphere_capacity_ = std::max(bytes, sphere_capacity_ * 3 / 2);
    glNamedBufferData(sphere_buffer_.get(), sphere_capacity_, nullptr, GL_STREAM_DRAW);
  }
  if (bytes) glNamedBufferSubData(sphere_buffer_.get(), 0, bytes, spheres);
  check_gl("sphere upload");
  glFinish();
  times_.upload = ms_since(t0);
  return count;
}

// With ellipsoids: spheres and the ellipsoids' bounding spheres in one cull, the latter hiding
// only what their inscribed spheres hide (a bounding sphere is larger than what it bounds).
// Leaves the visible spheres in visible_ and marks the visible ellipsoids for upload_ellipsoids.
void SphereRenderer::cull_together(const Sphere*& spheres, size_t& count,
                                   const Ellipsoid* ellipsoids, size_t ellipsoid_count,
                                   const Camera& camera) {
  if (!culling_ || camera.projection != Projection::orthographic) return;
  auto tc = Clock::now();
  together_.assign(spheres, spheres + count);
  inner_radius_.clear();
  for (size_t k = 0; k < ellipsoid_count; ++k) {
    const Ellipsoid& e = ellipsoids[k];
    Sphere b = e.sphere;
    b.radius = e.bounding_radius();
    together_.push_back(b);
    inner_radius_.push_back(std::min({e.shape[0], e.shape[1], e.shape[2]}));
  }
  culler_.cull(together_.data(), together_.size(), camera, visible_, count, inner_radius_.data());
  // The spheres keep their order: those shown come first, then the ellipsoids' bounds.
  size_t shown = visible_.size();
  for (size_t k = 0; k < ellipsoid_count; ++k) shown -= culler_.shown(count + k);
  visible_.resize(shown);
  culled_together_ = true;
  culled_sphere_count_ = count;
  spheres = visible_.data();
  count = visible_.size();
  times_.cull += ms_since(tc);
}

// The ellipsoids to draw (after cull_together: those it kept) as two buffers: their spheres
// and their shapes. Returns how many.
size_t SphereRenderer::upload_ellipsoids(const Ellipsoid* ellipsoids, size_t count) {
  auto t0 = Clock::now();
  ellipsoid_sphere_staging_.resize(count);
  ellipsoid_shape_staging_.resize(8 * count);
  size_t n = 0;
  for (size_t k = 0; k < count; ++k) {
    if (culled_together_ && !culler_.shown(culled_sphere_count_ + k)) continue;
    const Ellipsoid& e = ellipsoids[k];
    ellipsoid_sphere_staging_[n] = e.sphere;
    float* shape = &ellipsoid_shape_staging_[8 * n++];
    std::memcpy(shape, e.shape, sizeof e.shape);
    shape[3] = 0;
    std::memcpy(shape + 4, e.quat, sizeof e.quat);
  }
  auto upload = [](GlBuffer& buffer, size_t& capacity, const void* data, size_t bytes) {
    if (bytes > capacity) {
      capacity = std::max(bytes, capacity * 3 / 2);
      glNamedBufferData(buffer.get(), capacity, nullptr, GL_STREAM_DRAW);
    }
    if (bytes) glNamedBufferSubData(buffer.get(), 0, bytes, data);
  };
  upload(ellipsoid_spheres_, ellipsoid_sphere_capacity_, ellipsoid_sphere_staging_.data(),
         n * sizeof(Sphere));
  upload(ellipsoid_shapes_, ellipsoid_shape_capacity_, ellipsoid_shape_staging_.data(),
         8 * n * sizeof(float));
  check_gl("ellipsoid upload");
  times_.drawn += n;
  times_.upload += ms_since(t0);
  return n;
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

// The uniforms of the pixel's ray (impostor.glsl) for this camera.
void SphereRenderer::set_ray_uniforms(Program& p, const Camera& camera,
                                      const glm::mat4& projection) {
  const GLuint id = p.get();
  const glm::mat4 view = camera.view_matrix();
  glProgramUniformMatrix4fv(id, p.uniform("view"), 1, GL_FALSE, &view[0][0]);
  glProgramUniformMatrix4fv(id, p.uniform("projection"), 1, GL_FALSE, &projection[0][0]);
  glProgramUniform1i(id, p.uniform("perspective"), camera.projection == Projection::perspective);
  // Window position (x + 0.5 at pixel x's centre) to view-space xy in the centre plane.
  float scale = float(camera.pixel_size);
  glProgramUniform2f(id, p.uniform("pixel_to_view_scale"), scale, scale);
  glProgramUniform2f(id, p.uniform("pixel_to_view_offset"),
                     -float((width_ / 2 + 0.5) * camera.pixel_size),
                     -float((height_ / 2 + 0.5) * camera.pixel_size));
  glProgramUniform1f(id, p.uniform("center_plane"), float(camera.distance));
}

// The shading program of `ao` (for frames with ellipsoids, or without) with every uniform of
// this camera and style set.
Program& SphereRenderer::shade_program(AoMode ao, bool ellipsoids, const Camera& camera,
                                       const RenderStyle& style, const glm::mat4& projection) {
  Program& sp = shade_programs_[ellipsoids][int(ao)];
  set_lighting(sp, style);
  set_ray_uniforms(sp, camera, projection);
  const GLuint id = sp.get();
  glm::mat4 view_to_world = glm::inverse(camera.view_matrix());
  glProgramUniformMatrix4fv(id, sp.uniform("view_to_world"), 1, GL_FALSE, &view_to_world[0][0]);
  glProgramUniform1i(id, sp.uniform("shade"), int(style.shade));
  glProgramUniform1f(id, sp.uniform("ao_gain"), style.ao_gain);
  glProgramUniform1i(id, sp.uniform("ids"), 1);
  if (ao != AoMode::off) {
    set_volume_uniforms(sp, style);
    glm::mat4 view_to_texture = world_to_texture() * view_to_world;
    glProgramUniformMatrix4fv(id, sp.uniform("view_to_texture"), 1, GL_FALSE,
                              &view_to_texture[0][0]);
    if (uses_cones(ao)) set_cone_uniforms(sp, style);
  }
  return sp;
}

const FrameImage& SphereRenderer::render(const Sphere* spheres, size_t count, const Bounds& bounds,
                                         const Camera& camera, const RenderStyle& style,
                                         const Box* box, const Ellipsoid* ellipsoids,
                                         size_t ellipsoid_count) {
  // Through the same pixel buffers as render_later, fetched at once: one read-back path. The
  // pictures that render_later left pending stay so.
  draw(spheres, count, bounds, camera, style, box, ellipsoids, ellipsoid_count, /*wait=*/true);
  const size_t read = pending_.back();
  pending_.pop_back();
  const FrameImage& image = take(reads_[read]);
  times_.read_back += fetch_ms_;
  return image;
}

void SphereRenderer::render_later(const Sphere* spheres, size_t count, const Bounds& bounds,
                                  const Camera& camera, const RenderStyle& style, const Box* box,
                                  const Ellipsoid* ellipsoids, size_t ellipsoid_count) {
  draw(spheres, count, bounds, camera, style, box, ellipsoids, ellipsoid_count, !overlap_);
}

// The first pass: the nearest particle's id and depth in each pixel. After culling the CPU
// has found them for the spheres (OcclusionCuller::ids): they are uploaded, and only the
// ellipsoids are drawn, depth-tested against them.
void SphereRenderer::visibility_pass(size_t count, size_t drawn_ellipsoids, const WindowRect& r,
                                     const Camera& camera, const glm::mat4& projection,
                                     DepthRange depth) {
  glBindFramebuffer(GL_FRAMEBUFFER, visibility_framebuffer_.get());
  const GLuint none = 0;
  glClearNamedFramebufferuiv(visibility_framebuffer_.get(), GL_COLOR, 0, &none);
  const float far = 1;
  glClearNamedFramebufferfv(visibility_framebuffer_.get(), GL_DEPTH, 0, &far);
  if (cpu_visibility_) {
    // Only the particles' window rectangle: outside it the culler found nothing.
    culler_.window_depths(camera, depth.near, depth.far, r.x, r.y, r.width, r.height,
                          window_depth_);
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, width_);
    glTextureSubImage2D(ids_.get(), 0, r.x, r.y, r.width, r.height, GL_RED_INTEGER, GL_UNSIGNED_INT,
                        culler_.ids().data() + size_t(r.y) * width_ + r.x);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    glTextureSubImage2D(depth_.get(), 0, r.x, r.y, r.width, r.height, GL_DEPTH_COMPONENT, GL_FLOAT,
                        window_depth_.data());
  }
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glBindVertexArray(sphere_vao_.get());
  if (count && !cpu_visibility_) {
    set_ray_uniforms(sphere_visibility_, camera, projection);
    sphere_visibility_.use();
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, sphere_buffer_.get());
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(6 * count));
  }
  if (drawn_ellipsoids) {
    set_ray_uniforms(ellipsoid_visibility_, camera, projection);
    ellipsoid_visibility_.use();
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, ellipsoid_spheres_.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, ellipsoid_shapes_.get());
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(6 * drawn_ellipsoids));
  }
}

// The window rectangle of `bounds` (a pixel's margin), or the whole picture when the bounds are
// empty or reach behind the eye.
SphereRenderer::WindowRect SphereRenderer::window_rect(const Bounds& bounds, const Camera& camera,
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
void SphereRenderer::shading_pass(AoMode ao, size_t count, size_t drawn_ellipsoids,
                                  const WindowRect& rect, const Camera& camera,
                                  const RenderStyle& style, const glm::mat4& projection) {
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_.get());
  if (count || drawn_ellipsoids) {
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
    shade_program(ao, drawn_ellipsoids > 0, camera, style, projection).use();
    glBindTextureUnit(1, ids_.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, sphere_buffer_.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, ellipsoid_shapes_.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, ellipsoid_spheres_.get());
    if (ao == AoMode::vertex_cones) {
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, sphere_ambient_.get());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, ellipsoid_ambient_.get());
    }
    glDrawArrays(GL_TRIANGLES, 0, 3);
    if (scissor) glDisable(GL_SCISSOR_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
  }
}

// `wait`: glFinish after the passes, so that their times are their own (render); without it
// the GPU is left drawing and the time of the draw is what the CPU spent issuing it.
void SphereRenderer::draw(const Sphere* spheres, size_t count, const Bounds& bounds,
                          const Camera& camera, const RenderStyle& style, const Box* box,
                          const Ellipsoid* ellipsoids, size_t ellipsoid_count, bool wait) {
  context_->make_current();
  resize(camera.width, camera.height);
  const std::vector<Segment> outline = box ? outline_segments(*box, style) : std::vector<Segment>();
  const DepthRange depth = depth_range(bounds, camera, outline);
  const glm::mat4 projection = camera.projection_matrix(depth.near, depth.far);
  times_.cull = 0;
  culled_together_ = false;
  const AoMode ao = has_volume_ ? style.ao : AoMode::off;
  const bool on_cpu = shades_on_cpu(ao, style, camera, ellipsoid_count, outline);
  times_.cpu_shaded = on_cpu;
  if (!on_cpu) make_targets();
  if (ellipsoid_count)  // culled with the spheres; the spheres' own path has no such step
    cull_together(spheres, count, ellipsoids, ellipsoid_count, camera);
  count = cull_and_upload(spheres, count, camera, !on_cpu);
  const size_t drawn_ellipsoids =
      ellipsoid_count ? upload_ellipsoids(ellipsoids, ellipsoid_count) : 0;

  auto ta = Clock::now();
  if (ao == AoMode::vertex_cones && count)
    sphere_ambient(style, spheres, count, sphere_buffer_.get(), sphere_ambient_,
                   sphere_ambient_capacity_, !on_cpu);
  if (ao == AoMode::vertex_cones && drawn_ellipsoids)
    sphere_ambient(style, ellipsoid_sphere_staging_.data(), drawn_ellipsoids,
                   ellipsoid_spheres_.get(), ellipsoid_ambient_, ellipsoid_ambient_capacity_, true);
  if (wait && !on_cpu && ao == AoMode::vertex_cones && (count || drawn_ellipsoids))
    glFinish();  // so that its time is its own, not the draw's
  times_.ambient = ms_since(ta);

  const WindowRect rect = window_rect(bounds, camera, projection);
  if (on_cpu) {
    shade_cpu(spheres, count, ao, rect, camera, style);
    return;
  }
  auto t1 = Clock::now();
  clear_targets(style);
  visibility_pass(count, drawn_ellipsoids, rect, camera, projection, depth);
  shading_pass(ao, count, drawn_ellipsoids, rect, camera, style, projection);
  if (!outline.empty()) draw_outline(outline, camera, style, projection);
  check_gl("sphere draw");
  if (wait) glFinish();
  times_.draw = ms_since(t1);

  auto t2 = Clock::now();
  // Outside the particles' rectangle the picture is background, but where the outline is drawn.
  start_read_back(style, camera.projection == Projection::perspective, depth,
                  outline.empty() ? rect : WindowRect{0, 0, width_, height_, false});
  times_.read_back = ms_since(t2);
}

// Whether the CPU shades this frame (shading.h): a software rasterizer's culled spheres, with
// no ellipsoids and no outline (which the GPU draws, depth-tested), and an AO the CPU has.
bool SphereRenderer::shades_on_cpu(AoMode ao, const RenderStyle& style, const Camera& camera,
                                   size_t ellipsoid_count,
                                   const std::vector<Segment>& outline) const {
  return cpu_shading_ && culling_ && camera.projection == Projection::orthographic &&
         ellipsoid_count == 0 && outline.empty() &&
         (ao == AoMode::off || (ao == AoMode::vertex_cones && cpu_cone_pass(style)));
}

// The culled spheres' pixels shaded on the CPU into a pending slot, as the GPU's passes and
// start_read_back would have left them.
void SphereRenderer::shade_cpu(const Sphere* spheres, size_t count, AoMode ao,
                               const WindowRect& rect, const Camera& camera,
                               const RenderStyle& style) {
  auto t = Clock::now();
  ShadingInput in;
  in.spheres = spheres;
  in.ids = culler_.ids().data();
  in.front = culler_.fronts().data();
  in.x = rect.x, in.y = rect.y, in.width = rect.width, in.height = rect.height;
  if (count == 0) in.width = in.height = 0;  // nothing to look up
  if (ao == AoMode::vertex_cones) {
    in.sphere_ambient = cpu_ambient_.data();
    in.volume = &cpu_volume_;
    in.cones = cone_params(style);
    in.cone_near = float(style.cone_near * std::cbrt(volume_grid_.voxel_volume()));
  }
  const size_t slot = free_read();
  PendingRead& r = reads_[slot];
  r.on_cpu = true;
  shade_on_cpu(in, camera, style, dump_image_lights(style), r.picture);
  pending_.push_back(slot);
  times_.draw = ms_since(t);
  times_.read_back = 0;
}

// ---- read-back: pixel pack buffers behind a fence -------------------------------------------

// The slots and their buffers are kept from frame to frame: fresh multi-megabyte allocations are
// mapped anew and page-faulted in, which cost ~18 ms a frame.
size_t SphereRenderer::free_read() {
  for (size_t k = 0; k < reads_.size(); ++k)
    if (std::find(pending_.begin(), pending_.end(), k) == pending_.end()) return k;
  reads_.emplace_back();
  return reads_.size() - 1;
}

namespace {

// Binds `buffer` as the pixel pack buffer, grown to `bytes`.
void pack_into(GlBuffer& buffer, size_t& capacity, size_t bytes) {
  if (!buffer) buffer = make_buffer();
  if (bytes > capacity) {
    glNamedBufferData(buffer.get(), GLsizeiptr(bytes), nullptr, GL_STREAM_READ);
    capacity = bytes;
  }
  glBindBuffer(GL_PIXEL_PACK_BUFFER, buffer.get());
}

}  // namespace

// The copies into the buffers are queued behind the draw; the fence tells when they are done.
void SphereRenderer::start_read_back(const RenderStyle& style, bool perspective, DepthRange depth,
                                     const WindowRect& drawn) {
  const size_t read = free_read();
  PendingRead& r = reads_[read];
  r.on_cpu = false;
  r.width = width_, r.height = height_;
  r.read_depth = style.read_depth, r.read_ambient = style.read_ambient;
  r.perspective = perspective, r.range = depth;
  // The ambient texture is read whole (glGetTextureImage has no rectangle).
  const bool part = drawn.bounded && !r.read_ambient &&
                    size_t(drawn.width) * drawn.height < size_t(width_) * height_;
  const WindowRect& a = r.read = part ? drawn : WindowRect{0, 0, width_, height_, false};
  // The background pixel: a corner outside the rectangle.
  const bool low_corner = a.x > 0 || a.y > 0;
  const int bx = low_corner ? 0 : width_ - 1, by = low_corner ? 0 : height_ - 1;
  const size_t pixels = size_t(a.width) * a.height + part;
  auto read_pixels = [&](GLenum format, GLenum type, size_t size) {
    glReadPixels(a.x, a.y, a.width, a.height, format, type, nullptr);
    if (part)
      glReadPixels(bx, by, 1, 1, format, type,
                   reinterpret_cast<void*>(size * a.width * a.height));  // NOLINT: a PBO offset
  };
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  pack_into(r.color, r.color_bytes, pixels * 4);
  read_pixels(GL_RGBA, GL_UNSIGNED_BYTE, 4);
  if (r.read_ambient) {
    pack_into(r.ambient, r.ambient_bytes, pixels * sizeof(float));
    glGetTextureImage(ambient_.get(), 0, GL_RED, GL_FLOAT, GLsizei(pixels * sizeof(float)),
                      nullptr);
  }
  if (r.read_depth) {
    pack_into(r.depth, r.depth_bytes, pixels * sizeof(float));
    read_pixels(GL_DEPTH_COMPONENT, GL_FLOAT, sizeof(float));
  }
  glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
  check_gl("read back");
  r.fence = glFenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0);
  glFlush();  // the GPU starts now, not when the fence is waited for
  if (!r.fence) throw std::runtime_error("read back: glFenceSync gave no fence");
  pending_.push_back(read);
}

const FrameImage& SphereRenderer::fetch() {
  if (pending_.empty()) throw std::logic_error("SphereRenderer::fetch: no picture is pending");
  const size_t read = pending_.front();
  pending_.pop_front();
  return take(reads_[read]);
}

const FrameImage& SphereRenderer::take(PendingRead& r) {
  const auto t = Clock::now();
  if (r.on_cpu) {  // shaded already (shade_cpu): the slot keeps the last picture's buffers
    std::swap(image_, r.picture);
    fetch_ms_ = ms_since(t);
    return image_;
  }
  context_->make_current();
  // A GPU that hangs must not hang the simulation with it.
  constexpr GLuint64 kTimeout = 60'000'000'000;  // ns
  const GLenum waited = glClientWaitSync(r.fence, GL_SYNC_FLUSH_COMMANDS_BIT, kTimeout);
  glDeleteSync(r.fence);
  r.fence = nullptr;
  if (waited == GL_TIMEOUT_EXPIRED)
    throw std::runtime_error("read back: the GPU did not finish the frame within 60 s");
  if (waited == GL_WAIT_FAILED) {
    check_gl("read back: waiting for the GPU");
    throw std::runtime_error("read back: waiting for the GPU failed (glClientWaitSync)");
  }
  copy_out(r);
  fetch_ms_ = ms_since(t);
  return image_;
}

void SphereRenderer::drop_pending() {
  if (pending_.empty()) return;
  context_->make_current();
  for (size_t k : pending_) glDeleteSync(std::exchange(reads_[k].fence, nullptr));
  pending_.clear();
}

// GL's first row is the bottom one; images are stored top row first. `channels` values a
// pixel; `convert(src, dst, n)` writes n values. The buffer holds the rows of `read`, then, where
// that is a part of the picture (bounded), the background pixel that every pixel outside it gets.
template <typename T, typename Convert>
void SphereRenderer::flip_rows(GLuint buffer, const WindowRect& read, int width, int height,
                               size_t channels, std::vector<T>& out, Convert convert) {
  const size_t part = size_t(read.width) * channels, row = size_t(width) * channels;
  const bool whole = !read.bounded;
  const size_t bytes = (part * read.height + (whole ? 0 : channels)) * sizeof(T);
  const T* in =
      static_cast<const T*>(glMapNamedBufferRange(buffer, 0, GLsizeiptr(bytes), GL_MAP_READ_BIT));
  if (!in) {
    check_gl("read back: mapping the pixel buffer");
    throw std::runtime_error("read back: the pixel buffer could not be mapped");
  }
  out.resize(row * height);
  std::vector<T> background;
  if (!whole) {
    T pixel[4];
    convert(in + part * read.height, pixel, channels);
    background.resize(row);
    for (size_t x = 0; x < row; ++x) background[x] = pixel[x % channels];
  }
  for (int y = 0; y < height; ++y) {
    T* dst = &out[y * row];
    const int gl_row = height - 1 - y - read.y;
    if (gl_row < 0 || gl_row >= read.height) {
      std::copy(background.begin(), background.end(), dst);
      continue;
    }
    const size_t left = size_t(read.x) * channels;
    convert(in + gl_row * part, dst + left, part);
    if (whole) continue;
    std::copy(background.begin(), background.begin() + left, dst);
    std::copy(background.begin() + left + part, background.end(), dst + left + part);
  }
  if (!glUnmapNamedBuffer(buffer))
    throw std::runtime_error("read back: the pixel buffer was lost while mapped; frame dropped");
}

void SphereRenderer::copy_out(const PendingRead& r) {
  FrameImage& image = image_;
  image.width = r.width;
  image.height = r.height;
  auto copy = [](const auto* src, auto* dst, size_t n) { std::memcpy(dst, src, n * sizeof *src); };
  const WindowRect& read = r.read;
  flip_rows(r.color.get(), read, r.width, r.height, 4, image.rgba, copy);
  image.ambient.clear();
  if (r.read_ambient) flip_rows(r.ambient.get(), read, r.width, r.height, 1, image.ambient, copy);
  image.depth.clear();
  if (!r.read_depth) return;
  const double near = r.range.near, far = r.range.far;
  const bool perspective = r.perspective;
  flip_rows(r.depth.get(), read, r.width, r.height, 1, image.depth,
            [&](const float* src, float* dst, size_t n) {
              for (size_t x = 0; x < n; ++x) {
                const double window = src[x];  // GL's depth, 0 at near and 1 at far
                double dist;
                if (window >= 1.0)
                  dist = std::numeric_limits<double>::infinity();
                else if (perspective)
                  dist = 2 * far * near / ((far + near) - (2 * window - 1) * (far - near));
                else
                  dist = near + window * (far - near);
                dst[x] = float(dist);
              }
            });
  check_gl("read back");
}

glm::mat4 SphereRenderer::world_to_texture() const {
  const VolumeGrid& g = volume_grid_;
  auto dims = g.dims();
  glm::mat4 m(1.0f);
  for (int a = 0; a < 3; ++a) {
    m[a][a] = float(1 / (g.voxel[a] * dims[a]));
    m[3][a] = float((g.border[a] - g.lo[a] / g.voxel[a]) / dims[a]);
  }
  return m;
}

void SphereRenderer::set_volume_uniforms(Program& p, const RenderStyle& style) {
  if (texture_stale_) upload_volume(cpu_volume_);
  glm::mat4 m = world_to_texture();
  const float scale[3] = {m[0][0], m[1][1], m[2][2]}, offset[3] = {m[3][0], m[3][1], m[3][2]};
  const GLuint id = p.get();
  glProgramUniform3fv(id, p.uniform("density_scale"), 1, scale);
  glProgramUniform3fv(id, p.uniform("density_offset"), 1, offset);
  glProgramUniform1f(id, p.uniform("ao_strength"), style.ao_strength);
  const double edge = std::cbrt(volume_grid_.voxel_volume());
  glProgramUniform1f(id, p.uniform("ao_offset"), float(style.ao_offset * edge));
  glBindTextureUnit(0, volume_.get());
  glProgramUniform1i(id, p.uniform("density"), 0);
}

ConeParams SphereRenderer::cone_params(const RenderStyle& style) const {
  const VolumeGrid& g = volume_grid_;
  const double edge = std::cbrt(g.voxel_volume());
  ConeParams c;
  c.levels = std::clamp(style.cone_levels, 1, g.levels);
  c.start = float(style.cone_start * edge);
  c.spread = float(style.cone_spread * edge);
  // 3 / (4 r) of a random packing, times kConeStrength, the level that matched the ray-traced
  // reference best over the AO suite (bench/RESULTS.md).
  c.attenuation =
      float(style.ao_strength * kConeStrength * 0.75 / std::max(style.mean_radius, 1e-6f));
  c.sphere_to_density = float(4.0 / 3.0 * M_PI / g.voxel_volume());
  c.tilt_weight = style.cone_tilt_weight;
  const glm::mat4 m = world_to_texture();
  for (int a = 0; a < 3; ++a) c.scale[a] = m[a][a], c.offset[a] = m[3][a];
  return c;
}

void SphereRenderer::set_cone_uniforms(Program& p, const RenderStyle& style) {
  const VolumeGrid& g = volume_grid_;
  const GLuint id = p.get();
  const double edge = std::cbrt(g.voxel_volume());
  const ConeParams c = cone_params(style);
  glProgramUniform1i(id, p.uniform("cone_levels"), c.levels);
  glProgramUniform1f(id, p.uniform("cone_start"), c.start);
  glProgramUniform1f(id, p.uniform("cone_spread"), c.spread);
  glProgramUniform1f(id, p.uniform("cone_near"), float(style.cone_near * edge));
  glProgramUniform1f(id, p.uniform("cone_attenuation"), c.attenuation);
  glProgramUniform1f(id, p.uniform("sphere_to_density"), c.sphere_to_density);
  glProgramUniform3i(id, p.uniform("density_periodic"), g.periodic[0], g.periodic[1],
                     g.periodic[2]);
  glProgramUniform1i(id, p.uniform("splat_trilinear"), g.splat == Splat::trilinear);
  glProgramUniform1i(id, p.uniform("cone_count"), style.cone_count);
  glProgramUniform1f(id, p.uniform("cone_tilt"), float(style.cone_tilt * M_PI / 180));
  glProgramUniform1f(id, p.uniform("cone_tilt_weight"), c.tilt_weight);
}

bool SphereRenderer::cpu_cone_pass(const RenderStyle& style) const {
  return cpu_cones_ && has_cpu_volume_ && style.cone_count == 4 &&
         std::abs(style.cone_tilt - 45) < 1e-3f;
}

// vertex_cones: the six axis factors of every sphere to be drawn (`spheres`, the CPU's copy of
// buffer `buffer`, into `ambient`), before the draw reads them. On the CPU where it has the
// volume and the cones are axis_ambient's eighteen (see set_cpu_cones), into cpu_ambient_,
// uploaded unless the CPU shades the frame too (`upload` false).
void SphereRenderer::sphere_ambient(const RenderStyle& style, const Sphere* spheres, size_t count,
                                    GLuint buffer, GlBuffer& ambient, size_t& capacity,
                                    bool upload) {
  const bool cpu_pass = cpu_cone_pass(style);
  if (cpu_pass) {
    cpu_ambient_.resize(2 * count);
    cone_ambient(cpu_volume_, cone_params(style), spheres, count, cpu_ambient_.data());
    if (!upload) return;
  }
  const size_t bytes = std::max<size_t>(count, 1) * 2 * sizeof(uint32_t);
  if (bytes > capacity) {
    capacity = std::max(bytes, capacity * 3 / 2);
    glNamedBufferData(ambient.get(), capacity, nullptr, GL_STREAM_DRAW);
  }
  if (cpu_pass) {
    glNamedBufferSubData(ambient.get(), 0, GLsizeiptr(2 * count * sizeof(uint32_t)),
                         cpu_ambient_.data());
    return;
  }
  Program& p = sphere_ao_program_;
  set_volume_uniforms(p, style);
  set_cone_uniforms(p, style);
  glProgramUniform1ui(p.get(), p.uniform("count"), GLuint(count));
  glProgramUniform1i(p.get(), p.uniform("axis_cone_count"), 18);
  p.use();
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, buffer);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, ambient.get());
  for (size_t first = 0; first < count; first += kMaxGroups * 64) {
    // Rows of at most kMaxGroups groups; the shader's index is offset by the row's first sphere.
    const size_t n = std::min(count - first, kMaxGroups * 64);
    glProgramUniform1ui(p.get(), p.uniform("first"), GLuint(first));
    glDispatchCompute(GLuint((n + 63) / 64), 1, 1);
  }
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
}

void SphereRenderer::allocate_volume(const VolumeGrid& grid) {
  auto dims = grid.dims();
  auto old = texture_grid_.dims();
  if (!volume_ || dims != old || grid.levels != texture_grid_.levels) {
    volume_ = make_texture(GL_TEXTURE_3D);
    glTextureStorage3D(volume_.get(), grid.levels, GL_R32F, dims[0], dims[1], dims[2]);
    glTextureParameteri(volume_.get(), GL_TEXTURE_MIN_FILTER,
                        grid.levels > 1 ? GL_LINEAR_MIPMAP_NEAREST : GL_LINEAR);
    glTextureParameteri(volume_.get(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(volume_.get(), GL_TEXTURE_MAX_LEVEL, grid.levels - 1);
  }
  // Periodic axes repeat, so a particle at a face is occluded by its neighbours across it.
  // Elsewhere the volume ends in empty voxels; with a pyramid, coarse levels hold density up to
  // their edge, so reads beyond it must be zero (the border colour), not the edge voxel.
  const GLenum wrap[3] = {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R};
  const GLenum outside = grid.levels > 1 ? GL_CLAMP_TO_BORDER : GL_CLAMP_TO_EDGE;
  const float zero[4] = {0, 0, 0, 0};
  glTextureParameterfv(volume_.get(), GL_TEXTURE_BORDER_COLOR, zero);
  for (int a = 0; a < 3; ++a)
    glTextureParameteri(volume_.get(), wrap[a], grid.periodic[a] ? GL_REPEAT : outside);
  volume_grid_ = texture_grid_ = grid;
  has_volume_ = true;
}

void SphereRenderer::set_volume(const DensityVolume& volume) {
  context_->make_current();
  auto t = Clock::now();
  if (cpu_cones_) {
    cpu_volume_ = volume;
    keep_cpu_volume();
  } else {
    has_cpu_volume_ = false;
    upload_volume(volume);
  }
  times_.volume = ms_since(t);
}

void SphereRenderer::exchange_volume(DensityVolume& volume) {
  if (!cpu_cones_) return set_volume(volume);
  auto t = Clock::now();
  std::swap(cpu_volume_, volume);
  keep_cpu_volume();
  times_.volume = ms_since(t);
}

// The CPU's passes read cpu_volume_; the GPU gets it only when a GPU pass reads the volume
// (upload_volume): a frame the CPU shades does not.
void SphereRenderer::keep_cpu_volume() {
  volume_grid_ = cpu_volume_.grid;
  has_cpu_volume_ = has_volume_ = texture_stale_ = true;
}

void SphereRenderer::upload_volume(const DensityVolume& volume) {
  allocate_volume(volume.grid);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (int l = 0; l < volume.grid.levels; ++l) {
    auto d = volume.grid.level_dims(l);
    glTextureSubImage3D(volume_.get(), l, 0, 0, 0, d[0], d[1], d[2], GL_RED, GL_FLOAT,
                        volume.level(l).data());
  }
  check_gl("volume upload");
  texture_stale_ = false;
}

// The pyramid of a GPU-built volume, level by level, as build_mip_pyramid does on the CPU.
void SphereRenderer::build_mips() {
  Program& p = downsample_program_;
  p.use();
  for (int l = 1; l < volume_grid_.levels; ++l) {
    auto d = volume_grid_.level_dims(l);
    glBindImageTexture(0, volume_.get(), l - 1, GL_TRUE, 0, GL_READ_ONLY, GL_R32F);
    glBindImageTexture(1, volume_.get(), l, GL_TRUE, 0, GL_WRITE_ONLY, GL_R32F);
    glDispatchCompute(GLuint((d[0] + 3) / 4), GLuint((d[1] + 3) / 4), GLuint((d[2] + 3) / 4));
    glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
  }
}

// Fixed-point units per unit of density: resolves 1e-6 of a voxel's volume, and a voxel may
// hold up to 4096 times its volume (far beyond any packing, for g up to ~5000).
constexpr float kFixedScale = 1 << 20;

void SphereRenderer::build_volume(const Sphere* spheres, size_t count, const VolumeGrid& grid,
                                  float g) {
  context_->make_current();
  auto t = Clock::now();
  has_cpu_volume_ = texture_stale_ = false;
  allocate_volume(grid);
  size_t bytes = std::max<size_t>(count * sizeof(Sphere), sizeof(Sphere));
  glNamedBufferData(splat_spheres_.get(), bytes, nullptr, GL_STREAM_DRAW);
  if (count) glNamedBufferSubData(splat_spheres_.get(), 0, count * sizeof(Sphere), spheres);
  glNamedBufferData(splat_sums_.get(), grid.size() * sizeof(uint32_t), nullptr, GL_STREAM_DRAW);
  const uint32_t zero = 0;
  glClearNamedBufferData(splat_sums_.get(), GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, splat_spheres_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, splat_sums_.get());

  auto dims = grid.dims();
  Program& sp = splat_program_;
  sp.use();
  glUniform1ui(sp.uniform("count"), GLuint(count));
  glUniform3i(sp.uniform("cells"), grid.cells[0], grid.cells[1], grid.cells[2]);
  glUniform3i(sp.uniform("border"), grid.border[0], grid.border[1], grid.border[2]);
  glUniform3i(sp.uniform("dims"), dims[0], dims[1], dims[2]);
  glUniform3i(sp.uniform("periodic"), grid.periodic[0], grid.periodic[1], grid.periodic[2]);
  glUniform3f(sp.uniform("lo"), float(grid.lo[0]), float(grid.lo[1]), float(grid.lo[2]));
  glUniform3f(sp.uniform("inv_voxel"), float(1 / grid.voxel[0]), float(1 / grid.voxel[1]),
              float(1 / grid.voxel[2]));
  glUniform1f(sp.uniform("sphere_to_density"), float(4.0 / 3.0 * M_PI * g / grid.voxel_volume()));
  glUniform1f(sp.uniform("fixed_scale"), kFixedScale);
  glUniform1i(sp.uniform("trilinear"), grid.splat == Splat::trilinear);
  // One invocation per sphere, in rows of at most 65535 groups of 256.
  if (count) glDispatchCompute(GLuint((count + 255) / 256), 1, 1);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);

  Program& rp = resolve_program_;
  rp.use();
  glUniform3i(rp.uniform("dims"), dims[0], dims[1], dims[2]);
  glUniform1f(rp.uniform("fixed_scale"), kFixedScale);
  glBindImageTexture(0, volume_.get(), 0, GL_TRUE, 0, GL_WRITE_ONLY, GL_R32F);
  glDispatchCompute(GLuint((dims[0] + 3) / 4), GLuint((dims[1] + 3) / 4),
                    GLuint((dims[2] + 3) / 4));
  glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
  build_mips();
  glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT | GL_TEXTURE_UPDATE_BARRIER_BIT);
  check_gl("GPU volume");
  glFinish();
  times_.volume = ms_since(t);
}

int SphereRenderer::max_volume_edge() {
  context_->make_current();
  GLint edge = 0;
  glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &edge);
  return edge;
}

VolumeData SphereRenderer::read_volume(int level) {
  context_->make_current();
  if (has_volume_ && texture_stale_) upload_volume(cpu_volume_);
  const bool exists = has_volume_ && level >= 0 && level < volume_grid_.levels;
  VolumeData v(exists ? volume_grid_.size(level) : 0);
  if (!v.empty())
    glGetTextureImage(volume_.get(), level, GL_RED, GL_FLOAT, GLsizei(v.size() * sizeof(float)),
                      v.data());
  return v;
}

void SphereRenderer::draw_outline(const std::vector<Segment>& outline, const Camera& camera,
                                  const RenderStyle& style, const glm::mat4& projection) {
  std::vector<float> vertices;
  vertices.reserve(outline.size() * 18 * kOutlineFloats);
  for (const Segment& seg : outline) {
    const glm::dvec3 end[2] = {camera.to_view(seg.from), camera.to_view(seg.to)};
    glm::dvec2 along(end[1].x - end[0].x, end[1].y - end[0].y);
    glm::dvec2 side =
        glm::length(along) > 0 ? glm::normalize(glm::dvec2(-along.y, along.x)) : glm::dvec2(1, 0);
    // The normal across the axis towards the camera (view z when the axis lies across the view).
    glm::dvec3 facing = glm::cross(glm::dvec3(side, 0), end[1] - end[0]);
    facing = glm::length(facing) > 0 ? glm::normalize(facing) : glm::dvec3(0, 0, 1);
    if (facing.z < 0) facing = -facing;
    const double r = seg.radius;
    // A vertex at p + r (s side + t up'), where up' is view y for caps, none for the strip.
    auto push = [&](const glm::dvec3& p, double s, double t, bool cap) {
      const glm::dvec2 off = cap ? glm::dvec2(s, t) : s * side;
      for (float v : {float(p.x + r * off.x), float(p.y + r * off.y), float(p.z), cap ? 1.f : 0.f,
                      float(side.x), float(side.y), float(s), float(t), seg.color[0], seg.color[1],
                      seg.color[2], float(r), float(facing.x), float(facing.y), float(facing.z)})
        vertices.push_back(v);
    };
    push(end[0], -1, 0, false), push(end[0], 1, 0, false), push(end[1], 1, 0, false);
    push(end[0], -1, 0, false), push(end[1], 1, 0, false), push(end[1], -1, 0, false);
    for (const glm::dvec3& e : end) {
      push(e, -1, -1, true), push(e, 1, -1, true), push(e, 1, 1, true);
      push(e, -1, -1, true), push(e, 1, 1, true), push(e, -1, 1, true);
    }
  }
  const size_t bytes = vertices.size() * sizeof(float);
  if (bytes > outline_capacity_) {
    outline_capacity_ = bytes;
    glNamedBufferData(box_buffer_.get(), GLsizeiptr(bytes), nullptr, GL_DYNAMIC_DRAW);
  }
  glNamedBufferSubData(box_buffer_.get(), 0, GLsizeiptr(bytes), vertices.data());
  Program& bp = box_program_;
  bp.use();
  set_lighting(bp, style);
  glUniformMatrix4fv(bp.uniform("projection"), 1, GL_FALSE, &projection[0][0]);
  glBindVertexArray(box_vao_.get());
  glDrawArrays(GL_TRIANGLES, 0, GLsizei(vertices.size() / kOutlineFloats));
}

}  // namespace osao
