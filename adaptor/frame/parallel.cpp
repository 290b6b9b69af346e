#include "parallel.h"

#include <algorithm>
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
  // Compositing through shared memory needs every rank on this node; ranks keep their order.
  MPI_Comm node = MPI_COMM_NULL;
  if (MPI_Comm_split_type(comm_, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node) != MPI_SUCCESS)
    return;
  int node_size = 0;
  MPI_Comm_size(node, &node_size);
  int all_here = node_size == size ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &all_here, 1, MPI_INT, MPI_MIN, comm_);
  if (all_here)
    node_ = node;
  else
    MPI_Comm_free(&node);
}

MpiCollectives::~MpiCollectives() {
  // A context finalized after MPI_Finalize must not call MPI again.
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (finalized) return;
  if (window_ != MPI_WIN_NULL) {
    MPI_Win_unlock_all(window_);
    MPI_Win_free(&window_);
  }
  if (node_ != MPI_COMM_NULL) MPI_Comm_free(&node_);
}

bool MpiCollectives::reduce_bounds(bool ok, Bounds& b, RadiusSum& radius, PackCounts& counts,
                                   const Box* box) {
  // One MAX reduction: the failure flag, -lo (for the minimum) and hi of the bounds, and the box
  // (its bounds and tilt) with and without its sign, whose maximum and minimum must agree.
  constexpr int kBox = 10;
  double m[7 + 2 * kBox] = {ok ? 0.0 : 1.0, -b.lo[0], -b.lo[1], -b.lo[2],
                            b.hi[0],        b.hi[1],  b.hi[2]};
  double given[kBox] = {box ? 1.0 : 0.0};
  for (int a = 0; a < 3 && box; ++a)
    given[1 + a] = box->lo[a], given[4 + a] = box->hi[a], given[7 + a] = box->tilt[a];
  for (int k = 0; k < kBox; ++k) m[7 + k] = given[k], m[7 + kBox + k] = -given[k];
  MPI_Allreduce(MPI_IN_PLACE, m, 7 + 2 * kBox, MPI_DOUBLE, MPI_MAX, comm_);
  // One SUM reduction, of integers (exact, so that every split gives the same sums): the radii's
  // buckets and count, and the particles left out.
  constexpr int kCounts = 11, kRadii = RadiusSum::kBuckets;
  int64_t sums[kCounts + kRadii] = {radius.count,
                                    int64_t(counts.nonfinite),
                                    int64_t(counts.radius),
                                    int64_t(counts.outside),
                                    int64_t(counts.unknown_type),
                                    int64_t(counts.drawn),
                                    int64_t(counts.bad_bonds),
                                    int64_t(counts.transparent),
                                    int64_t(counts.halves),
                                    int64_t(counts.no_value),
                                    int64_t(counts.given)};
  std::copy(radius.mantissas.begin(), radius.mantissas.end(), sums + kCounts);
  MPI_Allreduce(MPI_IN_PLACE, sums, kCounts + kRadii, MPI_INT64_T, MPI_SUM, comm_);
  radius.count = sums[0];
  std::copy(sums + kCounts, sums + kCounts + kRadii, radius.mantissas.begin());
  counts.nonfinite = size_t(sums[1]), counts.radius = size_t(sums[2]);
  counts.outside = size_t(sums[3]), counts.unknown_type = size_t(sums[4]);
  counts.drawn = size_t(sums[5]), counts.bad_bonds = size_t(sums[6]);
  counts.transparent = size_t(sums[7]), counts.halves = size_t(sums[8]);
  counts.no_value = size_t(sums[9]), counts.given = size_t(sums[10]);
  for (int a = 0; a < 3; ++a) b.lo[a] = -m[1 + a], b.hi[a] = m[4 + a];
  for (int k = 0; k < kBox; ++k)
    if (m[7 + k] != -m[7 + kBox + k])
      throw std::invalid_argument(
          "the MPI ranks passed different boxes to osao_execute: pass the whole simulation "
          "box on every rank (in LAMMPS: domain->boxlo and boxhi, not sublo and subhi)");
  return m[0] == 0;
}

bool MpiCollectives::reduce_volume(bool ok, VolumeData& density) {
  auto t = Clock::now();
  int failed = ok ? 0 : 1;
  MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, comm_);
  if (failed) return false;
  // Every rank built the same grid from the same global bounds and radius: same size.
  MPI_Allreduce(MPI_IN_PLACE, density.data(), int(density.size()), MPI_FLOAT, MPI_SUM, comm_);
  volume_ms = ms_since(t);
  return true;
}

bool MpiCollectives::reduce_range(bool ok, double& lo, double& hi, std::vector<double>& counts) {
  int failed = ok ? 0 : 1;
  MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, comm_);
  if (failed) return false;
  double ends[2] = {lo, -hi};
  MPI_Allreduce(MPI_IN_PLACE, ends, 2, MPI_DOUBLE, MPI_MIN, comm_);
  lo = ends[0], hi = -ends[1];
  // The same length on every rank: the bins between the same global ends.
  if (!counts.empty())
    MPI_Allreduce(MPI_IN_PLACE, counts.data(), int(counts.size()), MPI_DOUBLE, MPI_SUM, comm_);
  return true;
}

bool MpiCollectives::exchange_neighbours(bool ok, const std::vector<Sphere>& own, float reach,
                                         float& max_radius, std::vector<Sphere>& near) {
  near.clear();
  // Whether every rank is well, and the largest radius, in one reduction.
  float mine[2] = {ok ? 0.0f : 1.0f, max_radius};
  MPI_Allreduce(MPI_IN_PLACE, mine, 2, MPI_FLOAT, MPI_MAX, comm_);
  if (mine[0] > 0) return false;
  max_radius = mine[1];
  const float r = reach * max_radius;
  // Each rank's box of sphere centres; a rank sends another the spheres within r of its box.
  std::vector<float> boxes(6 * static_cast<size_t>(size));
  float box[6] = {INFINITY, INFINITY, INFINITY, -INFINITY, -INFINITY, -INFINITY};
  for (const Sphere& s : own) {
    const float c[3] = {s.x, s.y, s.z};
    for (int a = 0; a < 3; ++a)
      box[a] = std::min(box[a], c[a]), box[3 + a] = std::max(box[3 + a], c[a]);
  }
  MPI_Allgather(box, 6, MPI_FLOAT, boxes.data(), 6, MPI_FLOAT, comm_);
  std::vector<int> send_counts(static_cast<size_t>(size)),
      receive_counts(static_cast<size_t>(size));
  std::vector<int> send_at(static_cast<size_t>(size)), receive_at(static_cast<size_t>(size));
  // Counted in spheres (an MPI type of one), so that int counts reach 2^31 spheres, not bytes.
  std::vector<Sphere> sending;
  for (int k = 0; k < size; ++k) {
    send_at[size_t(k)] = int(sending.size());
    const float* b = boxes.data() + 6 * size_t(k);
    if (k != rank && b[0] <= b[3])  // a rank with spheres
      for (const Sphere& s : own)   // see-through ones too: they occlude by their opacity
        if (s.x >= b[0] - r && s.x <= b[3] + r && s.y >= b[1] - r && s.y <= b[4] + r &&
            s.z >= b[2] - r && s.z <= b[5] + r)
          sending.push_back(s);
    send_counts[size_t(k)] = int(sending.size()) - send_at[size_t(k)];
  }
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, receive_counts.data(), 1, MPI_INT, comm_);
  size_t spheres = 0;
  for (int k = 0; k < size; ++k)
    receive_at[size_t(k)] = int(spheres), spheres += size_t(receive_counts[size_t(k)]);
  near.resize(spheres);
  MPI_Datatype sphere;
  MPI_Type_contiguous(int(sizeof(Sphere)), MPI_BYTE, &sphere);
  MPI_Type_commit(&sphere);
  MPI_Alltoallv(sending.data(), send_counts.data(), send_at.data(), sphere, near.data(),
                receive_counts.data(), receive_at.data(), sphere, comm_);
  MPI_Type_free(&sphere);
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

namespace {

// The bounding rectangle of the pixels a particle covers (finite depth).
Rect covered(const FrameImage& image) {
  const int W = image.width, H = image.height;
  const float inf = std::numeric_limits<float>::infinity();
  Rect r{W, H, 0, 0};
  for (int y = 0; y < H; ++y) {
    const float* row = &image.depth[size_t(y) * W];
    int a = 0;
    while (a < W && !(row[a] < inf)) ++a;
    if (a == W) continue;
    int b = W - 1;
    while (!(row[b] < inf)) --b;
    r.x0 = std::min(r.x0, a), r.x1 = std::max(r.x1, b + 1);
    r.y0 = std::min(r.y0, y), r.y1 = y + 1;
  }
  return r;
}

// The rectangle's pixels as records, row by row.
template <typename F>
void pack(const FrameImage& image, const Rect& r, F* out) {
  for (int y = r.y0; y < r.y1; ++y)
    for (int x = r.x0; x < r.x1; ++x, ++out) {
      const size_t i = size_t(y) * image.width + x;
      out->depth = image.depth[i];
      std::memcpy(&out->rgba, &image.rgba[4 * i], 4);
      if constexpr (std::is_same_v<F, FragmentWithAmbient>) out->ambient = image.ambient[i];
    }
}

// Whether fragment (d, c) replaces (best_d, best_c): nearer wins, equal depths fall to the
// smaller packed colour. That picks a minimum, so the picture is the same in any order of ranks.
// Bitwise, not short-circuit, so that the loops below have no branch per pixel and vectorise.
inline bool wins(float d, uint32_t c, float best_d, uint32_t best_c) {
  return (d < best_d) | ((d == best_d) & (c < best_c));
}

// Four bytes of `in` over those of `out` where the mask `m` is all ones. Bitwise: GCC does not
// if-convert three conditional stores, so the loop with the ambient channel would not vectorise.
inline void pick(uint32_t m, void* out, const void* in) {
  uint32_t o, i;
  std::memcpy(&o, out, 4);
  std::memcpy(&i, in, 4);
  o = (i & m) | (o & ~m);
  std::memcpy(out, &o, 4);
}

// Each record into the picture where it wins.
template <typename F>
void merge(FrameImage& image, const Rect& r, const F* in) {
  for (int y = r.y0; y < r.y1; ++y) {
    const size_t row = size_t(y) * image.width;
    for (int x = r.x0; x < r.x1; ++x, ++in) {
      const size_t i = row + x;
      uint32_t rgba;
      std::memcpy(&rgba, &image.rgba[4 * i], 4);
      const uint32_t m = 0u - uint32_t(wins(in->depth, in->rgba, image.depth[i], rgba));
      pick(m, &image.depth[i], &in->depth);
      pick(m, &image.rgba[4 * i], &in->rgba);
      if constexpr (std::is_same_v<F, FragmentWithAmbient>)
        pick(m, &image.ambient[i], &in->ambient);
    }
  }
}

// Buffers kept between frames.
struct Buffers {
  std::vector<unsigned char>&send, &piece, &gathered;
};

// Rank 0 receives the other ranks' rectangles and merges them: best when they overlap little.
// Counts are ints: gathers of more than INT_MAX records go in rounds.
template <typename F>
void gather_rectangles(FrameImage& image, const std::vector<Rect>& rects, MPI_Datatype type,
                       MPI_Comm comm, int rank, Buffers b) {
  const int size = int(rects.size());
  std::vector<int> counts(size, 0), displs(size, 0);
  for (int first = 1; first < size;) {
    int last = first;
    size_t total = 0;
    while (last < size && (last == first || total + rects[last].area() <= size_t(INT_MAX)))
      total += rects[last++].area();
    for (int q = 0; q < size; ++q) {
      counts[q] = q >= first && q < last ? int(rects[q].area()) : 0;
      displs[q] = q > 0 ? displs[q - 1] + counts[q - 1] : 0;
    }
    const bool sends = rank >= first && rank < last;
    F* send = records<F>(b.send, sends ? rects[rank].area() : 0);
    if (sends) pack(image, rects[rank], send);
    F* all = records<F>(b.gathered, rank == 0 ? total : 0);
    MPI_Gatherv(send, counts[rank], type, all, counts.data(), displs.data(), type, 0, comm);
    if (rank == 0)
      for (int q = first; q < last; ++q) merge(image, rects[q], all + displs[q]);
    first = last;
  }
}

// Rectangles that overlap much (many ranks, each all over the picture): the union rectangle is
// reduced in pieces (about one rectangle sent per rank at any rank count), then gathered.
template <typename F>
void reduce_union(FrameImage& image, const Rect& u, MPI_Datatype type, MPI_Comm comm, int rank,
                  int size, Buffers b) {
  const size_t n = u.area(), per = (n + size - 1) / size;  // the last piece is padded
  F* send = records<F>(b.send, per * size);
  pack(image, u, send);
  for (size_t i = n; i < per * size; ++i) {
    send[i] = F{};
    send[i].depth = std::numeric_limits<float>::infinity();
  }
  F* piece = records<F>(b.piece, per);
  F* all = records<F>(b.gathered, rank == 0 ? per * size : 0);
  MPI_Op op;
  MPI_Op_create(closest<F>, /*commute=*/1, &op);
  MPI_Reduce_scatter_block(send, piece, int(per), type, op, comm);
  MPI_Gather(piece, int(per), type, all, int(per), type, 0, comm);
  MPI_Op_free(&op);
  if (rank == 0) merge(image, u, all);
}

}  // namespace

namespace {

// Both sides of every load and store in the window: what a rank wrote before is seen by every
// rank after (the unified model's sync, barrier, sync).
void window_barrier(MPI_Win win, MPI_Comm comm) {
  MPI_Win_sync(win);
  MPI_Barrier(comm);
  MPI_Win_sync(win);
}

Rect intersection(const Rect& a, const Rect& b) {
  return {std::max(a.x0, b.x0), std::max(a.y0, b.y0), std::min(a.x1, b.x1), std::min(a.y1, b.y1)};
}

// A picture's channels as planes, `width` pixels a row: a FrameImage's own vectors, or planes in
// the window of shared memory, laid out as the picture is so that a pixel has one index in all.
struct Planes {
  float* depth;
  unsigned char* rgba;  // 4 per pixel
  float* ambient;       // null without the ambient channel
  size_t width;
};

Planes planes_of(FrameImage& image, bool ambient) {
  return {image.depth.data(), image.rgba.data(), ambient ? image.ambient.data() : nullptr,
          size_t(image.width)};
}

// The planes of a picture of `pixels` at `base`: depth, colour, then the ambient factor.
Planes planes_at(unsigned char* base, size_t width, size_t pixels, bool ambient) {
  return {reinterpret_cast<float*>(base), base + 4 * pixels,
          ambient ? reinterpret_cast<float*>(base + 8 * pixels) : nullptr, width};
}

void copy_rect(const Planes& from, const Planes& to, const Rect& r) {
  if (!r.area()) return;
  const size_t n = size_t(r.x1 - r.x0);
  for (int y = r.y0; y < r.y1; ++y) {
    const size_t i = size_t(y) * from.width + r.x0;
    std::memcpy(to.depth + i, from.depth + i, 4 * n);
    std::memcpy(to.rgba + 4 * i, from.rgba + 4 * i, 4 * n);
    if (from.ambient) std::memcpy(to.ambient + i, from.ambient + i, 4 * n);
  }
}

// One row of `in` into `out` where it wins: no branch per pixel, so the compiler vectorises it.
template <bool kAmbient>
void merge_row(float* __restrict d, unsigned char* __restrict c, float* __restrict a,
               const float* __restrict in_d, const unsigned char* __restrict in_c,
               const float* __restrict in_a, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    uint32_t mine, theirs;
    std::memcpy(&mine, c + 4 * i, 4);
    std::memcpy(&theirs, in_c + 4 * i, 4);
    const uint32_t m = 0u - uint32_t(wins(in_d[i], theirs, d[i], mine));
    pick(m, d + i, in_d + i);
    pick(m, c + 4 * i, in_c + 4 * i);
    if constexpr (kAmbient) pick(m, a + i, in_a + i);
  }
}

template <bool kAmbient>
void merge_rect(const Planes& out, const Planes& in, const Rect& r) {
  if (!r.area()) return;
  for (int y = r.y0; y < r.y1; ++y) {
    const size_t i = size_t(y) * out.width + r.x0, n = size_t(r.x1 - r.x0);
    merge_row<kAmbient>(out.depth + i, out.rgba + 4 * i, kAmbient ? out.ambient + i : nullptr,
                        in.depth + i, in.rgba + 4 * i, kAmbient ? in.ambient + i : nullptr, n);
  }
}

}  // namespace

// The window: each rank but 0 has a part of `bytes`. Grown (collectively: every rank asks for
// the same) when the picture grows.
unsigned char* MpiCollectives::shared_window(size_t bytes) {
  if (window_ != MPI_WIN_NULL && bytes <= window_bytes_) return segments_[rank];
  if (window_ != MPI_WIN_NULL) {
    MPI_Win_unlock_all(window_);
    MPI_Win_free(&window_);
  }
  void* base = nullptr;
  const MPI_Aint mine = MPI_Aint(rank == 0 ? 0 : bytes);
  if (MPI_Win_allocate_shared(mine, 1, MPI_INFO_NULL, node_, &base, &window_) != MPI_SUCCESS)
    throw std::runtime_error("cannot allocate shared memory for compositing");
  MPI_Win_lock_all(MPI_MODE_NOCHECK, window_);
  segments_.assign(size, nullptr);
  for (int q = 0; q < size; ++q) {
    MPI_Aint got = 0;
    int unit = 0;
    void* p = nullptr;
    MPI_Win_shared_query(window_, q, &got, &unit, &p);
    segments_[q] = static_cast<unsigned char*>(p);
  }
  window_bytes_ = bytes;
  return segments_[rank];
}

// Every rank merges a band of the union's rows, in shared memory, so that the merge is split
// over the ranks. Rank q > 0 has two pictures in the window: its input (its own pixels in the
// other ranks' bands) and its result (band q, which rank 0 starts with its own pixels and rank q
// merges the others into). Rank 0 merges band 0 into its own picture, then copies the results.
// Each rank merges in rank order, so full ties keep the lower rank's ambient factor, as the
// serial merge does. Inputs and results are apart: the next frame's inputs, copied after the
// second barrier, never overwrite what rank 0 still reads (results, which rank q writes only
// after the next first barrier): two barriers a frame.
template <typename F>
void MpiCollectives::composite_shared(FrameImage& image, const std::vector<Rect>& rects) {
  constexpr bool kAmbient = std::is_same_v<F, FragmentWithAmbient>;
  // Rank 0's picture changes only where another rank covers: the union of theirs is split.
  Rect u{image.width, image.height, 0, 0};
  for (int q = 1; q < size; ++q)
    if (rects[q].area())
      u = {std::min(u.x0, rects[q].x0), std::min(u.y0, rects[q].y0), std::max(u.x1, rects[q].x1),
           std::max(u.y1, rects[q].y1)};
  if (!u.area()) return;  // every rank knows: nothing to merge
  const size_t pixels = size_t(image.width) * image.height, picture = pixels * sizeof(F);
  shared_window(2 * picture);
  auto input = [&](int q) { return planes_at(segments_[q], image.width, pixels, kAmbient); };
  auto result = [&](int q) {
    return planes_at(segments_[q] + picture, image.width, pixels, kAmbient);
  };
  auto band = [&](int r) {
    const long h = u.y1 - u.y0;
    return Rect{u.x0, u.y0 + int(h * r / size), u.x1, u.y0 + int(h * (r + 1) / size)};
  };
  const Planes own = planes_of(image, kAmbient);
  for (int r = 0; r < size; ++r)
    if (rank == 0 && r > 0)
      copy_rect(own, result(r), band(r));
    else if (rank > 0 && r != rank)
      copy_rect(own, input(rank), intersection(band(r), rects[rank]));
  window_barrier(window_, node_);
  const Planes out = rank == 0 ? own : result(rank);
  for (int q = 1; q < size; ++q)
    merge_rect<kAmbient>(out, q == rank ? own : input(q), intersection(band(rank), rects[q]));
  window_barrier(window_, node_);
  if (rank == 0)
    for (int r = 1; r < size; ++r) copy_rect(result(r), own, band(r));
}

template <typename F>
void MpiCollectives::composite_as(FrameImage& image) {
  auto t = Clock::now();
  // Every rank learns every rectangle, and so takes the same of the two ways.
  Rect own = covered(image);
  std::vector<Rect> rects(size);
  MPI_Allgather(&own, 4, MPI_INT, rects.data(), 4, MPI_INT, comm_);
  Rect u{image.width, image.height, 0, 0};
  size_t others = 0;
  for (int q = 0; q < size; ++q) {
    if (!rects[q].area()) continue;
    u.x0 = std::min(u.x0, rects[q].x0), u.y0 = std::min(u.y0, rects[q].y0);
    u.x1 = std::max(u.x1, rects[q].x1), u.y1 = std::max(u.y1, rects[q].y1);
    if (q) others += rects[q].area();
  }
  MPI_Datatype type;
  MPI_Type_contiguous(int(sizeof(F)), MPI_BYTE, &type);
  MPI_Type_commit(&type);
  Buffers b{send_, piece_, gathered_};
  // Rank 0 takes in at most two union rectangles (by the gather, or where they lie when every
  // rank is on its node); beyond that the reduction in pieces spreads the work over every rank.
  Compositing how = method;
  if (how == Compositing::automatic)
    how = node_ != MPI_COMM_NULL   ? Compositing::shared
          : others <= 2 * u.area() ? Compositing::gather
                                   : Compositing::reduce;
  if (how == Compositing::shared && node_ == MPI_COMM_NULL)
    throw std::logic_error("shared-memory compositing needs every rank on one node");
  if (how == Compositing::shared)
    composite_shared<F>(image, rects);
  else if (how == Compositing::gather)
    gather_rectangles<F>(image, rects, type, comm_, rank, b);
  else
    reduce_union<F>(image, u, type, comm_, rank, size, b);
  MPI_Type_free(&type);
  composite_ms = ms_since(t);
}

void MpiCollectives::broadcast_depth(std::vector<float>& depth) {
  unsigned long long n = depth.size();
  MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, comm_);
  depth.resize(size_t(n));
  // In pieces of at most 2^30: MPI counts are int.
  for (size_t at = 0; at < depth.size(); at += size_t(1) << 30)
    MPI_Bcast(depth.data() + at, int(std::min(depth.size() - at, size_t(1) << 30)), MPI_FLOAT, 0,
              comm_);
}

void MpiCollectives::combine_depths(DepthsPass pass, std::vector<uint32_t>& planes) {
  const size_t plane = planes.size() / TransparentDepths::kPlanes;
  // The span's planes 0 and 1, or the bins' (2 on, one run of them).
  const auto reduce = [&](size_t first, size_t count, MPI_Op op) {
    for (size_t at = 0; at < count; at += size_t(1) << 30) {  // MPI counts are int
      const int n = int(std::min(count - at, size_t(1) << 30));
      MPI_Allreduce(MPI_IN_PLACE, planes.data() + first + at, n, MPI_UINT32_T, op, comm_);
    }
  };
  if (pass == DepthsPass::span) {
    reduce(0, plane, MPI_MIN);
    reduce(plane, plane, MPI_MAX);
  } else {
    reduce(2 * plane, planes.size() - 2 * plane, MPI_SUM);
  }
}

void MpiCollectives::sum_onto_root(std::vector<uint32_t>& sums) {
  for (size_t at = 0; at < sums.size(); at += size_t(1) << 30) {
    const int n = int(std::min(sums.size() - at, size_t(1) << 30));
    MPI_Reduce(rank == 0 ? MPI_IN_PLACE : sums.data() + at, sums.data() + at, n, MPI_UINT32_T,
               MPI_SUM, 0, comm_);
  }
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
