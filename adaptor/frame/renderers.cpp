#include "renderers.h"

#include <algorithm>
#include <climits>
#include <exception>
#include <stdexcept>
#include <string>

#include "egl_context.h"

namespace osao {

namespace {

// Each rank's `records` appended on the group's rank 0, in rank order, where `records` already
// has room for all (`counts`: each rank's number, known there).
template <typename T>
void gather_records(std::vector<T>& records, const std::vector<int>& counts, MPI_Comm group,
                    bool root) {
  MPI_Datatype type;
  MPI_Type_contiguous(int(sizeof(T)), MPI_BYTE, &type);
  MPI_Type_commit(&type);
  if (root) {
    std::vector<int> displs(counts.size(), 0);
    for (size_t q = 1; q < counts.size(); ++q) displs[q] = displs[q - 1] + counts[q - 1];
    MPI_Gatherv(MPI_IN_PLACE, 0, type, records.data(), counts.data(), displs.data(), type, 0,
                group);
  } else {
    MPI_Gatherv(records.data(), int(records.size()), type, nullptr, nullptr, nullptr, type, 0,
                group);
  }
  MPI_Type_free(&type);
}

}  // namespace

NodeRenderers::NodeRenderers(MpiCollectives& all, MPI_Comm comm, Renderers how) : all_(all) {
  int rank = 0, node_rank = 0, node_size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm node = MPI_COMM_NULL;
  MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  MPI_Comm_rank(node, &node_rank);
  MPI_Comm_size(node, &node_size);
  int per_node = how == Renderers::every_rank ? node_size : 1;
  if (how == Renderers::per_gpu) {
    // The node's first rank draws in any case: it alone asks EGL (no context is made).
    int gpus = node_rank == 0 ? egl_gpu_count() : 0;
    MPI_Bcast(&gpus, 1, MPI_INT, 0, node);
    per_node = std::max(1, gpus);
  }
  groups_ = std::min(per_node, node_size);
  group_index_ = int(static_cast<long long>(node_rank) * groups_ / node_size);
  MPI_Comm_split(node, group_index_, node_rank, &group_);
  MPI_Comm_free(&node);
  MPI_Comm_rank(group_, &group_rank_);
  MPI_Comm_size(group_, &group_size_);
  renders_ = group_rank_ == 0;
  // Rank 0 draws (its node's first rank), so it stays rank 0 of the rendering ranks, where the
  // compositing leaves the picture.
  MPI_Comm_split(comm, renders_ ? 0 : MPI_UNDEFINED, rank, &rendering_);
  rendering_ranks_ = renders_ ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &rendering_ranks_, 1, MPI_INT, MPI_SUM, comm);
  if (renders_ && rendering_ranks_ > 1) compositor_ = std::make_unique<MpiCollectives>(rendering_);
}

NodeRenderers::~NodeRenderers() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (finalized) return;  // as MpiCollectives: no MPI call after MPI_Finalize
  compositor_.reset();
  if (rendering_ != MPI_COMM_NULL) MPI_Comm_free(&rendering_);
  if (group_ != MPI_COMM_NULL) MPI_Comm_free(&group_);
}

void NodeRenderers::hand_over(std::vector<Sphere>& spheres, std::vector<Ellipsoid>& ellipsoids,
                              BondSet& bonds) {
  if (group_size_ == 1) return;
  constexpr int kKinds = 4;  // spheres, ellipsoids, bonds' atoms, their halves
  const unsigned long long mine[kKinds] = {spheres.size(), ellipsoids.size(), bonds.atoms.size(),
                                           bonds.halves.size()};
  std::vector<unsigned long long> all(renders_ ? size_t(kKinds) * group_size_ : 0);
  MPI_Gather(mine, kKinds, MPI_UNSIGNED_LONG_LONG, all.data(), kKinds, MPI_UNSIGNED_LONG_LONG, 0,
             group_);
  // The rendering rank makes room for every record first; if it cannot, its ranks learn so
  // before any record moves, and no rank is left in a gather.
  std::vector<std::vector<int>> counts(kKinds, std::vector<int>(group_size_, 0));
  std::exception_ptr failure;
  int room = 1;
  if (renders_) {
    try {
      unsigned long long total[kKinds] = {};
      for (int q = 0; q < group_size_; ++q)
        for (int k = 0; k < kKinds; ++k) total[k] += all[size_t(kKinds) * q + k];
      for (int k = 0; k < kKinds; ++k)
        if (total[k] > static_cast<unsigned long long>(INT_MAX))
          throw std::runtime_error(
              "the " + std::to_string(total[k]) +
              " particles (or bonds) of the ranks that one rank draws are more than it takes "
              "(2^31 - 1): write `renderers per_gpu` or `renderers every_rank`");
      for (int q = 0; q < group_size_; ++q)
        for (int k = 0; k < kKinds; ++k) counts[k][q] = int(all[size_t(kKinds) * q + k]);
      spheres.resize(total[0]);
      ellipsoids.resize(total[1]);
      bonds.atoms.resize(total[2]);
      bonds.halves.resize(total[3]);
    } catch (...) {
      failure = std::current_exception();
      room = 0;
    }
  }
  MPI_Bcast(&room, 1, MPI_INT, 0, group_);
  if (!room) {
    if (failure) std::rethrow_exception(failure);
    throw OtherRankFailed();
  }
  gather_records(spheres, counts[0], group_, renders_);
  gather_records(ellipsoids, counts[1], group_, renders_);
  gather_records(bonds.atoms, counts[2], group_, renders_);
  gather_records(bonds.halves, counts[3], group_, renders_);
  if (!renders_) return;
  // Each rank's halves index its own atoms: past those of the ranks before it now.
  size_t half = size_t(counts[3][0]), atoms_before = size_t(counts[2][0]);
  for (int q = 1; q < group_size_; ++q) {
    for (int i = 0; i < counts[3][q]; ++i) bonds.halves[half + i].atom += uint32_t(atoms_before);
    half += size_t(counts[3][q]), atoms_before += size_t(counts[2][q]);
  }
}

}  // namespace osao
