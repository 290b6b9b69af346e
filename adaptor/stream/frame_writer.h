// The stream's writer: each step's pictures through an ImageStream, in the caller's thread or
// behind the simulation on a worker thread. Rank 0 only.
#pragma once

#include <condition_variable>
#include <deque>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "frame.h"
#include "image_stream.h"

namespace osao {

// One view's picture of a step and its facts, as the writer holds it.
struct Picture {
  FrameImage image;
  FrameFacts facts;
  bool movie_frame = false;
};

// What became of one step's pictures.
struct StepWritten {
  long long step = 0;
  std::vector<std::pair<FrameFacts, Written>> views;  // written, in view order
  std::string error;     // why the next view was not written (and those after it), else ""
  bool blocked = false;  // the error is an OutputBlocked one
  bool counted = true;   // false for a NameTaken one: not a failed rendering (max_failures)
};

// The steps drawn and not yet on disk. A step whose pictures the renderer still holds (`queue` >
// 0: left on the GPU) is held here, its views' facts with it, until its pictures come; then each
// step's pictures are written through an ImageStream: in the caller's thread (`queue` 0), or on
// a worker thread with at most `queue` steps in flight, in step order, so that the simulation
// waits only when the queue is full. The pictures are copied (the renderer reuses its buffers).
// What became of each step comes back through collect(), in step order. Every rank holds its
// drawn step; only rank 0's writer has a stream and writes.
class FrameWriter {
 public:
  // The step left with the renderer: its number and each drawn view's facts so far.
  struct Held {
    long long step = 0;
    std::vector<FrameFacts> views;
  };

  // `stream`: null on the ranks that write nothing (add, end_step and collect do nothing).
  FrameWriter(ImageStream* stream, int queue);
  ~FrameWriter();  // writes what is in flight
  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;

  // One view of the step being rendered: copied when queued, written now otherwise.
  void add(const FrameImage& image, const FrameFacts& facts, bool movie_frame);
  // The step's views are all there: hands them to the worker, first waiting while `queue`
  // steps are in flight.
  void end_step(long long step);
  // The steps done since the last call, oldest first, once at most `in_flight` steps are still
  // on their way (0: all done; the stream is then the caller's until the next end_step).
  std::vector<StepWritten> collect(int in_flight);

  // The step being drawn, held while its pictures stay with the renderer: begun, then each view
  // drawn, until take_held() when they are fetched, or drop_held().
  void hold(long long step) { held_.step = step; }
  void hold_view(FrameFacts facts) { held_.views.push_back(std::move(facts)); }
  bool holds() const { return !held_.views.empty(); }
  const Held& held() const { return held_; }
  Held take_held() { return std::exchange(held_, Held()); }
  void drop_held() { held_ = Held(); }
  // The step being rendered failed: its views so far are not ended with the next step's (with
  // no queue those already written stay on disk and listed, unreported).
  void drop_step() {
    pictures_.clear();
    now_ = StepWritten();
  }

 private:
  void work();

  ImageStream* stream_;
  const int queue_;
  Held held_;
  std::vector<Picture> pictures_;  // the step being rendered (queued)
  StepWritten now_;                // the step being rendered (written in the caller's thread)
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::pair<long long, std::vector<Picture>>> todo_;
  std::vector<StepWritten> done_;
  std::vector<FrameImage> spare_;  // pictures written, whose buffers the next copies reuse
  int in_flight_ = 0;              // steps handed over and not yet done
  bool stop_ = false;
  std::thread worker_;
};

}  // namespace osao
