// The way back of a drawn picture: the framebuffer copied into pixel pack buffers behind a fence,
// fetched later (a GPU draws on meanwhile), rows flipped into a FrameImage. A picture the CPU
// shaded takes a slot of the same queue, so that pictures come back in the order drawn.
#pragma once

#include <cstddef>
#include <deque>
#include <vector>

#include "egl_context.h"
#include "frame.h"
#include "gl.h"
#include "style.h"

namespace osao {

// A rectangle of the picture in GL's window coordinates (rows from the bottom).
struct WindowRect {
  int x, y, width, height;
  bool bounded;  // false: the whole picture, for bounds that are empty or reach behind the eye
};

// The view distances GL's depth 0 and 1 stand for.
struct DepthRange {
  double near, far;
};

class ReadBack {
 public:
  explicit ReadBack(EglContext& context) : context_(&context) {}
  ~ReadBack();  // while the context is current (the renderer's destructor)
  ReadBack(const ReadBack&) = delete;
  ReadBack& operator=(const ReadBack&) = delete;

  // Queues the copy of the bound framebuffer's colour (and depth, and `ambient`'s texture, as
  // the style asks) behind the draw. Only `drawn` is read where it is a part of the picture: the
  // rest is background, of which one pixel is read.
  void start(const RenderStyle& style, int width, int height, bool perspective, DepthRange depth,
             const WindowRect& drawn, GLuint ambient);
  // A picture the CPU shades: cpu_slot's picture, filled, then queue_cpu_slot, as if drawn
  // (a failure in between leaves nothing queued).
  FrameImage& cpu_slot();
  void queue_cpu_slot();

  // The oldest pending picture (waits for its fence, maps its buffers, flips the rows), valid
  // until the next fetch; std::logic_error when none is pending, std::runtime_error when the GPU
  // fails it (the picture is dropped).
  const FrameImage& fetch();
  // The newest, for a picture wanted at once; those queued before it stay pending.
  const FrameImage& fetch_newest();
  double fetch_ms() const { return fetch_ms_; }  // the last fetch: waiting, mapping, copying
  size_t pending() const { return pending_.size(); }
  // Whether every pending picture is on the CPU already: no fetch would wait for a GPU.
  bool all_ready() const;
  void drop_pending();

 private:
  struct PendingRead {
    bool on_cpu = false;
    FrameImage picture;  // on_cpu: the picture itself
    GlBuffer color, depth, ambient;
    size_t color_bytes = 0, depth_bytes = 0, ambient_bytes = 0;  // their capacities
    GLsync fence = nullptr;
    int width = 0, height = 0;
    // The pixels read; where that is not the whole picture, one pixel of background outside
    // it is read after them, and stands for every pixel outside.
    WindowRect read{0, 0, 0, 0, false};
    bool read_depth = false, read_ambient = false, perspective = false;
    DepthRange range{0, 1};
  };
  size_t free_read();  // of reads_: one that no pending picture uses
  const FrameImage& take(PendingRead& read);
  void copy_out(const PendingRead& read);

  EglContext* context_;
  std::vector<PendingRead> reads_;  // kept from frame to frame, as their buffers
  std::deque<size_t> pending_;      // of reads_, oldest first
  FrameImage image_;
  double fetch_ms_ = 0;
};

}  // namespace osao
