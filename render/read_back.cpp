#include "read_back.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <utility>

#include "clock.h"

namespace osao {

ReadBack::~ReadBack() {
  drop_pending();
  reads_.clear();
}

FrameImage& ReadBack::cpu_slot() {
  PendingRead& r = reads_[free_read()];
  r.on_cpu = true;
  return r.picture;
}

void ReadBack::queue_cpu_slot() {
  pending_.push_back(free_read());
}

bool ReadBack::all_ready() const {
  return std::all_of(pending_.begin(), pending_.end(), [&](size_t k) { return reads_[k].on_cpu; });
}

const FrameImage& ReadBack::fetch_newest() {
  if (pending_.empty()) throw std::logic_error("ReadBack::fetch_newest: no picture is pending");
  const size_t read = pending_.back();
  pending_.pop_back();
  return take(reads_[read]);
}

// The slots and their buffers are kept from frame to frame: fresh multi-megabyte allocations are
// mapped anew and page-faulted in, page by page, every frame.
size_t ReadBack::free_read() {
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
void ReadBack::start(const RenderStyle& style, int width, int height, bool perspective,
                     DepthRange depth, const WindowRect& drawn, GLuint ambient) {
  const size_t read = free_read();
  PendingRead& r = reads_[read];
  r.on_cpu = false;
  r.width = width, r.height = height;
  r.read_depth = style.read_depth, r.read_ambient = style.read_ambient;
  r.perspective = perspective, r.range = depth;
  // The ambient texture is read whole (glGetTextureImage has no rectangle).
  const bool part = drawn.bounded && !r.read_ambient &&
                    size_t(drawn.width) * drawn.height < size_t(width) * height;
  const WindowRect& a = r.read = part ? drawn : WindowRect{0, 0, width, height, false};
  // The background pixel: a corner outside the rectangle.
  const bool low_corner = a.x > 0 || a.y > 0;
  const int bx = low_corner ? 0 : width - 1, by = low_corner ? 0 : height - 1;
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
    glGetTextureImage(ambient, 0, GL_RED, GL_FLOAT, GLsizei(pixels * sizeof(float)), nullptr);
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

const FrameImage& ReadBack::fetch() {
  if (pending_.empty()) throw std::logic_error("ReadBack::fetch: no picture is pending");
  const size_t read = pending_.front();
  pending_.pop_front();
  return take(reads_[read]);
}

const FrameImage& ReadBack::take(PendingRead& r) {
  const auto t = Clock::now();
  if (r.on_cpu) {  // shaded already (shade_on_cpu): the slot keeps the last picture's buffers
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

void ReadBack::drop_pending() {
  if (pending_.empty()) return;
  context_->make_current();
  for (size_t k : pending_) glDeleteSync(std::exchange(reads_[k].fence, nullptr));
  pending_.clear();
}

// GL's first row is the bottom one; images are stored top row first. `channels` values a
// pixel; `convert(src, dst, n)` writes n values. The buffer holds the rows of `read`, then, where
// that is a part of the picture (bounded), the background pixel that every pixel outside it gets.
namespace {

template <typename T, typename Convert>
void flip_rows(GLuint buffer, const WindowRect& read, int width, int height, size_t channels,
               std::vector<T>& out, Convert convert) {
  const size_t part = size_t(read.width) * channels, row = size_t(width) * channels;
  const bool whole = !read.bounded;
  const size_t bytes = (part * read.height + (whole ? 0 : channels)) * sizeof(T);
  // Allocated before the buffer is mapped: nothing below throws while it is, so it is never
  // left mapped for the next frame's read-back into it.
  out.resize(row * height);
  std::vector<T> background(whole ? 0 : row);
  const T* in =
      static_cast<const T*>(glMapNamedBufferRange(buffer, 0, GLsizeiptr(bytes), GL_MAP_READ_BIT));
  if (!in) {
    check_gl("read back: mapping the pixel buffer");
    throw std::runtime_error("read back: the pixel buffer could not be mapped");
  }
  if (!whole) {
    T pixel[4];
    convert(in + part * read.height, pixel, channels);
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

}  // namespace

void ReadBack::copy_out(const PendingRead& r) {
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

}  // namespace osao
