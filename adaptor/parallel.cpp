#include "parallel.h"

#include <climits>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include "clock.h"

namespace osao {

namespace {

// One pixel as it travels: depth first, so the operator can compare it; the ambient factor only
// when that channel is written.
struct Fragment {
  float depth;    // +infinity: background
  uint32_t rgba;  // packed as the picture stores it
};
struct FragmentWithAmbient : Fragment {
  float ambient;
};

// Nearer wins; equal depths fall to the smaller colour: commutative and associative.
template <typename F>
void closest(void* in, void* inout, int* len, MPI_Datatype*) {
  auto* a = static_cast<const F*>(in);
  auto* b = static_cast<F*>(inout);
  for (int i = 0; i < *len; ++i)
    if (a[i].depth < b[i].depth || (a[i].depth == b[i].depth && a[i].rgba < b[i].rgba)) b[i] = a[i];
}

// A byte buffer kept between frames, viewed as records.
template <typename F>
F* records(std::vector<unsigned char>& bytes, size_t n) {
  bytes.resize(n * sizeof(F));
  return reinterpret_cast<F*>(bytes.data());
}

}  // namespace

MpiCollectives::MpiCollectives(MPI_Comm comm) : comm_(comm) {
  MPI_Comm_rank(comm_, &rank);
  MPI_Comm_size(comm_, &size);
}

bool MpiCollectives::reduce_bounds(bool ok, Bounds& b, double radius[2], PackCounts& counts,
                                   const Box* box) {
  // One MAX reduction: the failure flag, -lo (for the minimum) and hi of the bounds, and the box
  // with and without its sign, whose maximum and minimum must agree.
  double m[21] = {ok ? 0.0 : 1.0, -b.lo[0], -b.lo[1], -b.lo[2], b.hi[0], b.hi[1], b.hi[2]};
  double given[7] = {box ? 1.0 : 0.0};
  for (int a = 0; a < 3 && box; ++a) given[1 + a] = box->lo[a], given[4 + a] = box->hi[a];
  for (int k = 0; k < 7; ++k) m[7 + k] = given[k], m[14 + k] = -given[k];
  MPI_Allreduce(MPI_IN_PLACE, m, 21, MPI_DOUBLE, MPI_MAX, comm_);
  // One SUM reduction: the radius sample and the particles left out (doubles are exact for
  // counts below 2^53).
  double sums[6] = {radius[0],
                    radius[1],
                    double(counts.nonfinite),
                    double(counts.radius),
                    double(counts.outside),
                    double(counts.unknown_type)};
  MPI_Allreduce(MPI_IN_PLACE, sums, 6, MPI_DOUBLE, MPI_SUM, comm_);
  radius[0] = sums[0], radius[1] = sums[1];
  counts.nonfinite = size_t(sums[2]), counts.radius = size_t(sums[3]);
  counts.outside = size_t(sums[4]), counts.unknown_type = size_t(sums[5]);
  for (int a = 0; a < 3; ++a) b.lo[a] = -m[1 + a], b.hi[a] = m[4 + a];
  for (int k = 0; k < 7; ++k)
    if (m[7 + k] != -m[14 + k])
      throw std::invalid_argument(
          "the MPI ranks passed different boxes to osao_execute: pass the whole simulation "
          "box on every rank (in LAMMPS: domain->boxlo and boxhi, not sublo and subhi)");
  return m[0] == 0;
}

bool MpiCollectives::reduce_volume(bool ok, std::vector<float>& density) {
  auto t = Clock::now();
  int failed = ok ? 0 : 1;
  MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, comm_);
  if (failed) return false;
  // Every rank built the same grid from the same global bounds and radius: same size.
  MPI_Allreduce(MPI_IN_PLACE, density.data(), int(density.size()), MPI_FLOAT, MPI_SUM, comm_);
  volume_ms = ms_since(t);
  return true;
}

bool MpiCollectives::agree(bool ok, osao_status& status, std::string& message) {
  int first = ok ? INT_MAX : rank;
  MPI_Allreduce(MPI_IN_PLACE, &first, 1, MPI_INT, MPI_MIN, comm_);
  if (first == INT_MAX) return true;
  int s = int(status);
  unsigned long long n = message.size();
  MPI_Bcast(&s, 1, MPI_INT, first, comm_);
  MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, first, comm_);
  message.resize(n);
  if (n) MPI_Bcast(message.data(), int(n), MPI_CHAR, first, comm_);
  status = osao_status(s);
  if (first != rank && rank == 0) message = "rank " + std::to_string(first) + ": " + message;
  return false;
}

void MpiCollectives::composite(FrameImage& image, bool ambient) {
  if (ambient)
    composite_as<FragmentWithAmbient>(image);
  else
    composite_as<Fragment>(image);
}

template <typename F>
void MpiCollectives::composite_as(FrameImage& image) {
  constexpr bool kAmbient = std::is_same_v<F, FragmentWithAmbient>;
  auto t = Clock::now();
  const size_t pixels = size_t(image.width) * image.height;
  const size_t per_rank = (pixels + size - 1) / size;  // the last piece is padded
  F* send = records<F>(send_, per_rank * size);
  F* piece = records<F>(piece_, per_rank);
  F* all = rank == 0 ? records<F>(gathered_, per_rank * size) : nullptr;
  for (size_t i = 0; i < per_rank * size; ++i) {
    F& f = send[i];
    f.depth = i < pixels ? image.depth[i] : std::numeric_limits<float>::infinity();
    f.rgba = 0;
    if (i < pixels) std::memcpy(&f.rgba, &image.rgba[4 * i], 4);
    if constexpr (kAmbient) f.ambient = i < pixels ? image.ambient[i] : 0.0f;
  }
  MPI_Datatype type;
  MPI_Type_contiguous(int(sizeof(F)), MPI_BYTE, &type);
  MPI_Type_commit(&type);
  MPI_Op op;
  MPI_Op_create(closest<F>, /*commute=*/1, &op);
  MPI_Reduce_scatter_block(send, piece, int(per_rank), type, op, comm_);
  MPI_Gather(piece, int(per_rank), type, all, int(per_rank), type, 0, comm_);
  MPI_Op_free(&op);
  MPI_Type_free(&type);
  if (rank == 0)
    for (size_t i = 0; i < pixels; ++i) {
      image.depth[i] = all[i].depth;
      std::memcpy(&image.rgba[4 * i], &all[i].rgba, 4);
      if constexpr (kAmbient) image.ambient[i] = all[i].ambient;
    }
  composite_ms = ms_since(t);
}

std::pair<int, int> node_rank_and_size(MPI_Comm comm) {
  MPI_Comm node;
  int local = 0, n = 1;
  if (MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node) == MPI_SUCCESS) {
    MPI_Comm_rank(node, &local);
    MPI_Comm_size(node, &n);
    MPI_Comm_free(&node);
  }
  return {local, n};
}

}  // namespace osao
