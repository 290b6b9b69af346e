#include "ranks.h"

#include <algorithm>
#include <climits>

#include "clock.h"

namespace osao {

std::string unallocatable(size_t count) {
  return "cannot allocate memory for " + std::to_string(count) +
         " particles (osao_particles.count); is the count right? If it is, this process is short "
         "of memory: the frame is dropped";
}

std::string out_of_memory() {
  return "out of memory while drawing (std::bad_alloc): the frame is dropped and the run goes "
         "on; fewer particles on this rank, a smaller `size`, fewer `views` or `ao off` need less";
}

Ranks::Ranks(MPI_Comm comm) {
  if (comm == MPI_COMM_NULL) return;
  on_mpi_ = true;
  int size = 1;
  if (MPI_Comm_rank(comm, &rank_) != MPI_SUCCESS || MPI_Comm_size(comm, &size) != MPI_SUCCESS)
    throw Failure{OSAO_ERROR_MPI, "the communicator passed to osao_initialize is not valid"};
  if (size == 1) return;
  if (MPI_Comm_dup(comm, &comm_) != MPI_SUCCESS)
    throw Failure{OSAO_ERROR_MPI,
                  "MPI_Comm_dup of the communicator passed to osao_initialize "
                  "failed"};
  mpi_ = std::make_unique<MpiCollectives>(comm_);
}

Ranks::~Ranks() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) end_mpi();  // after MPI_Finalize no MPI call may be made, nor is needed
}

void Ranks::end_mpi() {
  renderers_.reset();
  mpi_.reset();
  if (comm_ != MPI_COMM_NULL) MPI_Comm_free(&comm_);
}

bool Ranks::agree(const char*, bool ok, osao_status& status, std::string& why) {
  return mpi_ ? mpi_->agree(ok, status, why) : ok;
}

void Ranks::settle(const char* stage, osao_status status, std::string why, const std::string& at,
                   bool rendered) {
  const auto t = Clock::now();
  const bool ok = agree(stage, status == OSAO_OK, status, why);
  waited_ms_ += ms_since(t);
  if (!ok) throw Failure{status == OSAO_OK ? OSAO_ERROR_MPI : status, at + why, rendered};
}

bool Ranks::broadcast(bool flag) {
  int value = flag;
  if (mpi_) MPI_Bcast(&value, 1, MPI_INT, 0, comm_);
  return value != 0;
}

std::string Ranks::broadcast(std::string bytes) {
  if (!mpi_) return bytes;
  unsigned long long n = bytes.size();
  MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, comm_);
  bytes.resize(n);
  // In pieces that an int counts, however long the deck.
  for (size_t at = 0; at < n; at += INT_MAX)
    MPI_Bcast(bytes.data() + at, int(std::min<size_t>(n - at, INT_MAX)), MPI_CHAR, 0, comm_);
  return bytes;
}

void Ranks::choose_renderers(Renderers how) {
  renderers_.reset();  // collective: every rank passes here
  if (mpi_) renderers_ = std::make_unique<NodeRenderers>(*mpi_, comm_, how);
}

int Ranks::device_index() {
  return renderers_ ? renderers_->device_index() : node_rank_and_size().first;
}

std::pair<int, int> Ranks::node_rank_and_size() {
  return mpi_ ? osao::node_rank_and_size(comm_) : std::pair{0, 1};
}

}  // namespace osao
