#include "frame_writer.h"

#include <exception>
#include <iterator>
#include <utility>

#include "huge_pages.h"

namespace osao {

namespace {

// One step's pictures through the stream; stops at the first view that fails.
StepWritten write_step(ImageStream& stream, long long step, const std::vector<Picture>& pictures) {
  StepWritten done;
  done.step = step;
  for (const Picture& p : pictures) {
    try {
      done.views.emplace_back(p.facts, stream.add(p.image, p.facts, p.movie_frame));
    } catch (const OutputBlocked& e) {
      done.error = e.what(), done.blocked = true;
      break;
    } catch (const NameTaken& e) {
      done.error = e.what(), done.counted = false;
      break;
    } catch (const std::bad_alloc&) {
      done.error = "out of memory while writing the picture (std::bad_alloc)";
      break;
    } catch (const std::exception& e) {
      done.error = e.what();
      break;
    }
  }
  return done;
}

}  // namespace

FrameWriter::FrameWriter(ImageStream* stream, int queue) : stream_(stream), queue_(queue) {
  if (stream_ && queue_ > 0) worker_ = std::thread(&FrameWriter::work, this);
}

FrameWriter::~FrameWriter() {
  if (!worker_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  worker_.join();
}

void FrameWriter::add(const FrameImage& image, const FrameFacts& facts, bool movie_frame) {
  if (!stream_) return;
  if (queue_ > 0) {
    Picture copy{FrameImage(), facts, movie_frame};
    {
      // Into the buffers of a picture already written, where there is one: no fresh pages.
      std::lock_guard<std::mutex> lock(mutex_);
      if (!spare_.empty()) copy.image = std::move(spare_.back()), spare_.pop_back();
    }
    FrameImage& to = copy.image;
    to.width = image.width, to.height = image.height;
    // Only what the stream reads.
    auto copy_if = [](bool read, const auto& from, auto& into) {
      if (!read) return into.clear();
      reserve_on_huge_pages(into, from.size());
      into.assign(from.begin(), from.end());
    };
    copy_if(true, image.rgba, to.rgba);
    copy_if(stream_->reads_depth(), image.depth, to.depth);
    copy_if(stream_->reads_ambient(), image.ambient, to.ambient);
    pictures_.push_back(std::move(copy));
    return;
  }
  if (!now_.error.empty()) return;  // an earlier view of this step failed
  // Written in place: no copy of the picture when there is no queue.
  try {
    now_.views.emplace_back(facts, stream_->add(image, facts, movie_frame));
  } catch (const OutputBlocked& e) {
    now_.error = e.what(), now_.blocked = true;
  } catch (const NameTaken& e) {
    now_.error = e.what(), now_.counted = false;
  } catch (const std::bad_alloc&) {
    now_.error = "out of memory while writing the picture (std::bad_alloc)";
  } catch (const std::exception& e) {
    now_.error = e.what();
  }
}

void FrameWriter::end_step(long long step) {
  if (!stream_) return;
  if (queue_ == 0) {
    now_.step = step;
    done_.push_back(std::move(now_));
    now_ = StepWritten();
    return;
  }
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] { return in_flight_ < queue_; });
  done_.reserve(done_.size() + size_t(in_flight_) + 1);  // the worker's push_back cannot fail
  todo_.emplace_back(step, std::move(pictures_));
  pictures_.clear();
  ++in_flight_;
  changed_.notify_all();
}

std::vector<StepWritten> FrameWriter::collect(int in_flight) {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] { return in_flight_ <= in_flight; });
  // Moved out, not swapped: done_ keeps the room end_step made for the steps still in flight.
  std::vector<StepWritten> done(std::make_move_iterator(done_.begin()),
                                std::make_move_iterator(done_.end()));
  done_.clear();
  return done;
}

// The worker: one step at a time, oldest first, until stopped with nothing left to write.
void FrameWriter::work() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return stop_ || !todo_.empty(); });
    if (todo_.empty()) return;
    auto [step, pictures] = std::move(todo_.front());
    todo_.pop_front();
    lock.unlock();
    // An exception may not leave this thread (std::terminate: the simulation's end). Out of
    // memory while a failure is noted, the step is said failed in a message too short to allocate.
    StepWritten done;
    try {
      done = write_step(*stream_, step, pictures);
    } catch (...) {
      done = StepWritten(), done.step = step, done.error = "out of memory";
    }
    lock.lock();
    // The copies' buffers, before the next step may be handed over: kept for the next copies,
    // at most as many as the queue holds at once (what is in flight at its fullest); one that
    // cannot be kept is freed.
    const size_t keep = size_t(queue_) * pictures.size();
    for (Picture& p : pictures) {
      try {
        if (spare_.size() < keep) spare_.push_back(std::move(p.image));
      } catch (const std::bad_alloc&) {
      }
    }
    pictures.clear();
    done_.push_back(std::move(done));  // room made by end_step
    --in_flight_;
    changed_.notify_all();
  }
}

}  // namespace osao
