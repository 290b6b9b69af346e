// Every rank agrees on each stage of a run: an error with the status it maps to at the C
// boundary, and the ranks that settle on the lowest failing rank's one.
#pragma once

#include <mpi.h>

#include <exception>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <utility>

#include "osao/osao.h"
#include "parallel.h"
#include "pipeline.h"
#include "renderers.h"

namespace osao {

// An error with the status it maps to at the C boundary.
struct Failure {
  osao_status status;
  std::string message;
  // false: not a failure of rendering, so not counted toward max_failures (a frame skipped
  // before rendering, one whose name holds a directory)
  bool rendered = true;
};

// "Did every rank succeed": each stage ends in one settle() on every rank, so a rank that fails
// never leaves the others waiting in a collective. Without MPI (or on one rank) no MPI call is
// made. Tests derive from it to make one rank fail at one stage.
class Ranks {
 public:
  // `comm`: MPI_COMM_NULL without MPI. Throws Failure for a communicator that is not valid.
  explicit Ranks(MPI_Comm comm = MPI_COMM_NULL);
  virtual ~Ranks();
  Ranks(const Ranks&) = delete;
  Ranks& operator=(const Ranks&) = delete;
  // Frees every MPI object of the run while MPI still works (MPI_Finalize's start); from here on
  // this rank is alone and no MPI call is made. Collective.
  void end_mpi();
  bool on_mpi() const { return on_mpi_; }  // made with a communicator (one rank's too)

  // Returns if every rank's `status` for `stage` is OSAO_OK; else throws, on every rank, the
  // Failure of the lowest failing rank (its status, and `at` before its message).
  void settle(const char* stage, osao_status status, std::string why, const std::string& at = "",
              bool rendered = true);
  // settle's agreement: false, with the lowest failing rank's status and message, if one failed.
  virtual bool agree(const char* stage, bool ok, osao_status& status, std::string& why);
  // What the frame pipeline reduces through; null for one rank.
  virtual Collectives* collectives() {
    return renderers_ ? static_cast<Collectives*>(renderers_.get()) : mpi_.get();
  }
  // Which ranks draw (`renderers`); collective. Until then every rank draws.
  void choose_renderers(Renderers how);
  bool renders() const { return !renderers_ || renderers_->renders(); }
  // The rendering ranks' compositing: null on the others and where one rank draws for all.
  MpiCollectives* compositor() { return renderers_ ? renderers_->compositor() : mpi_.get(); }
  // This rank's EGL device: its run's index on the node (a rank each: its index on the node).
  int device_index();

  int rank() const { return rank_; }
  MpiCollectives* mpi() { return mpi_.get(); }
  const NodeRenderers* renderers() const { return renderers_.get(); }
  bool broadcast(bool flag);                 // rank 0's flag, on every rank
  std::string broadcast(std::string bytes);  // rank 0's bytes, on every rank
  std::pair<int, int> node_rank_and_size();  // this rank among the ranks of its node
  // Milliseconds spent in settle (waiting for the slowest rank) since the last
  // call.
  double take_waited_ms() { return std::exchange(waited_ms_, 0.0); }

 private:
  // The caller's communicator duplicated (more than one rank): osao's collectives never match
  // the simulation's own, even where a bug made one rank's calls differ from the others'.
  MPI_Comm comm_ = MPI_COMM_NULL;
  bool on_mpi_ = false;
  int rank_ = 0;
  std::unique_ptr<MpiCollectives> mpi_;  // more than one rank
  std::unique_ptr<NodeRenderers> renderers_;
  double waited_ms_ = 0;
};

// The message of a particle count that cannot be allocated (the caller's mistake).
std::string unallocatable(size_t count);
std::string out_of_memory();  // a std::bad_alloc of drawing: what to do

// Who a stage's exception blames, which decides the status it maps to at the C boundary.
enum class Blame {
  driver,     // any exception: OSAO_ERROR_GL (drawing, reading back)
  settings,   // std::invalid_argument: OSAO_ERROR_ARGUMENT (settings the driver cannot hold)
  particles,  // std::invalid_argument and a count that cannot be allocated: OSAO_ERROR_ARGUMENT
};

// What a stage's work did on this rank, as a status and message for its settle().
struct Attempt {
  osao_status status = OSAO_OK;
  std::string why;
  bool other_rank = false;  // a collective inside it found that another rank failed
};

// Runs one stage's work on this rank and maps what it throws, so that every stage settles the
// same way. `count`: the particles, named when they cannot be allocated.
template <typename Work>
Attempt attempt(Blame blame, size_t count, Work&& work) {
  const bool caller = blame != Blame::driver;
  const bool particles = blame == Blame::particles;
  Attempt a;
  try {
    work();
  } catch (const OtherRankFailed& e) {
    // the failing rank brings the message to the agreement
    if (particles)
      a.other_rank = true;
    else
      a.status = OSAO_ERROR_GL, a.why = e.what();
  } catch (const std::invalid_argument& e) {
    a.status = caller ? OSAO_ERROR_ARGUMENT : OSAO_ERROR_GL, a.why = e.what();
  } catch (const std::length_error& e) {  // a count that cannot be allocated: the caller's
    a.status = particles ? OSAO_ERROR_ARGUMENT : OSAO_ERROR_GL;
    a.why = particles ? unallocatable(count) : e.what();
  } catch (const std::bad_alloc&) {
    a.status = particles ? OSAO_ERROR_ARGUMENT : OSAO_ERROR_GL;
    a.why = particles ? unallocatable(count) : out_of_memory();
  } catch (const std::exception& e) {
    a.status = OSAO_ERROR_GL, a.why = e.what();
  }
  return a;
}

}  // namespace osao
