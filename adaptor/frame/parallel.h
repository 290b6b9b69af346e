// MPI for a frame: the global bounds and density volume (Collectives), agreement on failures,
// and sort-last depth compositing of the ranks' pictures onto rank 0.
#pragma once

#include <mpi.h>

#include <string>
#include <utility>
#include <vector>

#include "frame.h"
#include "osao/osao.h"
#include "pipeline.h"

namespace osao {

class MpiCollectives : public Collectives {
 public:
  explicit MpiCollectives(MPI_Comm comm);
  ~MpiCollectives() override;
  MpiCollectives(const MpiCollectives&) = delete;
  MpiCollectives& operator=(const MpiCollectives&) = delete;
  bool reduce_bounds(bool ok, Bounds& bounds, RadiusSum& radius, PackCounts& counts,
                     const Box* box) override;
  bool reduce_volume(bool ok, VolumeData& density) override;
  bool reduce_range(bool ok, double& lo, double& hi, std::vector<double>& counts) override;
  bool exchange_neighbours(bool ok, const std::vector<Sphere>& own, float reach, float& max_radius,
                           std::vector<Sphere>& near) override;

  // Every rank says whether its part succeeded; if one did not, every rank gets the status and
  // message of the lowest failing rank and false. One allreduce when all is well.
  bool agree(bool ok, osao_status& status, std::string& message);

  // Depth compositing: every rank holds a picture of its own particles with depth (and the
  // ambient factor when `ambient`); afterwards rank 0 holds the picture of all, the nearest
  // fragment winning at each pixel (ties: the smaller packed colour, so the result does not
  // depend on the number or order of ranks). Each other rank sends only the bounding rectangle
  // of its covered pixels (colour and depth) in one gather, and rank 0 merges them into its own;
  // when the rectangles overlap so much that rank 0 would take in more than two union rectangles,
  // the union is reduced in pieces over all ranks instead (MPI_Reduce_scatter_block), then
  // gathered. When every rank is on one node, nothing is sent: the rows of the other ranks' union
  // rectangle are split into one band per rank, and each rank merges its band of every picture
  // in a window of shared memory (rank 0 then copies the bands into its picture).
  void composite(FrameImage& image, bool ambient);

  // Transparency (transparency.h), after composite: rank 0's depth to every rank (resized), so
  // that each tests its transparent spheres against the whole opaque picture...
  void broadcast_depth(std::vector<float>& depth);
  // ...every rank's depths of them (TransparentDepths' planes) combined on every rank after
  // each of the first two passes: the least front and the greatest back, then the sums of the
  // bins...
  void combine_depths(DepthsPass pass, std::vector<uint32_t>& planes);
  // ...and every rank's sums added onto rank 0's (integer sums: the same on any ranks).
  void sum_onto_root(std::vector<uint32_t>& sums);

  // How composite moves pixels: `automatic` takes `shared` when every rank is on one node (the
  // fastest way there, bench/RESULTS.md), else `reduce` when the rectangles overlap much and
  // `gather` when not. The others are for tests and benchmarks.
  enum class Compositing { automatic, gather, reduce, shared };
  Compositing method = Compositing::automatic;

  // Milliseconds of the last reductions.
  double volume_ms = 0, composite_ms = 0;
  int rank = 0, size = 1;

 private:
  template <typename Fragment>
  void composite_as(FrameImage& image);
  template <typename Fragment>
  void composite_shared(FrameImage& image, const std::vector<Rect>& rects);
  unsigned char* shared_window(size_t bytes);
  MPI_Comm comm_, node_ = MPI_COMM_NULL;  // node_: set when every rank shares this node
  MPI_Win window_ = MPI_WIN_NULL;
  size_t window_bytes_ = 0;
  std::vector<unsigned char*> segments_;  // each rank's part of the window
  std::vector<unsigned char> send_, piece_, gathered_;
};

// The rank's index among the ranks on its node (to pick one GPU each), and their number.
std::pair<int, int> node_rank_and_size(MPI_Comm comm);

}  // namespace osao
