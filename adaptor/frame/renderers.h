// Which ranks draw (`renderers`): the ranks of a node hand their packed particles to the node's
// rendering rank (or one rank per GPU), which splats, culls and draws them all. Only rendering
// ranks hold a GL context, pictures and a volume; the volume is summed and the pictures are
// composited over them alone. The bounds, the scalar range and the agreements stay over every
// rank.
#pragma once

#include <mpi.h>

#include <memory>
#include <vector>

#include "parallel.h"
#include "pipeline.h"

namespace osao {

class NodeRenderers : public Collectives {
 public:
  // Collective over `comm` (`all`'s). A node's ranks are split into runs of consecutive ranks
  // (neighbours in a simulation's decomposition), each drawn by its first rank: one run for the
  // node, one per GPU (EGL devices that are not software; none: one run), or a rank each.
  NodeRenderers(MpiCollectives& all, MPI_Comm comm, Renderers how);
  ~NodeRenderers() override;
  NodeRenderers(const NodeRenderers&) = delete;
  NodeRenderers& operator=(const NodeRenderers&) = delete;

  bool reduce_bounds(bool ok, Bounds& bounds, RadiusSum& radius, PackCounts& counts,
                     const Box* box) override {
    return all_.reduce_bounds(ok, bounds, radius, counts, box);
  }
  bool reduce_range(bool ok, double& lo, double& hi, std::vector<double>& counts) override {
    return all_.reduce_range(ok, lo, hi, counts);
  }
  // Over the rendering ranks only.
  bool reduce_volume(bool ok, VolumeData& density) override {
    return compositor_ ? compositor_->reduce_volume(ok, density) : ok;
  }
  void hand_over(std::vector<Sphere>& spheres, std::vector<Ellipsoid>& ellipsoids,
                 BondSet& bonds) override;
  bool exchange_neighbours(bool ok, const std::vector<Sphere>& own, float reach, float& max_radius,
                           std::vector<Sphere>& near) override {
    if (compositor_) return compositor_->exchange_neighbours(ok, own, reach, max_radius, near);
    near.clear();
    return ok;
  }
  bool composites() const override { return compositor_ != nullptr; }
  // Whether this rank draws (false: its particles go to its run's first rank).
  bool renders() const { return renders_; }

  // The rendering ranks' volume sum and compositing; null on the others and where one rank
  // renders for all.
  MpiCollectives* compositor() { return compositor_.get(); }
  // Which run of its node this rank is in: its rendering rank's EGL device.
  int device_index() const { return group_index_; }
  int renderers_on_node() const { return groups_; }
  int rendering_ranks() const { return rendering_ranks_; }

 private:
  MpiCollectives& all_;
  MPI_Comm group_ = MPI_COMM_NULL;      // this rank's run, its rendering rank first
  MPI_Comm rendering_ = MPI_COMM_NULL;  // the rendering ranks (null on the others)
  int group_rank_ = 0, group_size_ = 1, group_index_ = 0, groups_ = 1, rendering_ranks_ = 1;
  bool renders_ = true;
  std::unique_ptr<MpiCollectives> compositor_;  // more than one rendering rank
};

}  // namespace osao
