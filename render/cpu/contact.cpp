#include "cpu/contact.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <omp.h>

#include "cpu/lanes.h"
#include "threads.h"

namespace osao {

namespace {

constexpr uint32_t kOff = std::numeric_limits<uint32_t>::max();

// The cell of a point, or kOff outside the grid.
uint32_t cell_of(const ContactGrid& g, float x, float y, float z) {
  // The lattice cell less the grid's first: no rounding that depends on where the grid starts.
  const float q[3] = {x * g.inv_cell, y * g.inv_cell, z * g.inv_cell};
  int c[3];
  for (int a = 0; a < 3; ++a) {
    c[a] = floor_int(q[a]) - g.first[a];
    if (c[a] < 0 || c[a] >= g.n[a]) return kOff;
  }
  return uint32_t((size_t(c[2]) * g.n[1] + c[1]) * g.n[0] + c[0]);
}

// A cell's coordinates.
void split(const ContactGrid& g, uint32_t c, int& x, int& y, int& z) {
  x = int(c % uint32_t(g.n[0])), y = int(c / uint32_t(g.n[0]) % uint32_t(g.n[1]));
  z = int(c / uint32_t(g.n[0]) / uint32_t(g.n[1]));
}

// A sphere's place in the position order: x, then y, then z, then the radius.
bool before(const Sphere& p, const Sphere& q) {
  if (p.x != q.x) return p.x < q.x;
  if (p.y != q.y) return p.y < q.y;
  if (p.z != q.z) return p.z < q.z;
  if (p.radius != q.radius) return p.radius < q.radius;
  return p.rgba >> 24 < q.rgba >> 24;  // its opacity weighs it
}

// out = in widened by `span` along one axis: the cells of `in` are laid out [outer][n][inner],
// and each of out's is set where one within span along the middle index is. The innermost loop
// runs over whole rows (x), in vector lanes.
void widen(const uint8_t* in, uint8_t* out, size_t inner, int n, size_t outer, int span) {
  for (size_t o = 0; o < outer; ++o)
    for (int i = 0; i < n; ++i) {
      uint8_t* to = out + (o * size_t(n) + size_t(i)) * inner;
      const int lo = std::max(i - span, 0), hi = std::min(i + span, n - 1);
      std::copy(in + (o * size_t(n) + size_t(lo)) * inner,
                in + (o * size_t(n) + size_t(lo)) * inner + inner, to);
      for (int j = lo + 1; j <= hi; ++j) {
        const uint8_t* from = in + (o * size_t(n) + size_t(j)) * inner;
        for (size_t x = 0; x < inner; ++x) to[x] |= from[x];
      }
    }
}

}  // namespace

void set_contact_lattice(const float lo[3], const float hi[3], float range, float max_radius,
                         ContactGrid& g) {
  bool finite = true;
  for (int a = 0; a < 3; ++a)
    finite &= std::isfinite(lo[a]) && std::isfinite(hi[a]) && lo[a] <= hi[a];
  float cell = std::max(range * 2 * max_radius / kContactSpan, 1e-6f);  // the farthest reach
  if (!finite || !std::isfinite(cell)) {  // nothing to find (no sphere, or none finite)
    g.inv_cell = 1, g.first[0] = g.first[1] = g.first[2] = 0, g.n[0] = g.n[1] = g.n[2] = 1;
    g.lo[0] = g.lo[1] = g.lo[2] = 0;
    return;
  }
  // In double: a scene far wider than its cells must not wrap the count.
  for (;;) {
    double cells = 1;
    double first[3], n[3];
    for (int a = 0; a < 3; ++a) {
      // The lattice cells of the floats the cells are found from (cell_of's floor(x / edge)).
      first[a] = std::floor(double(lo[a] * (1 / cell))) - kContactSpan;
      n[a] = std::floor(double(hi[a] * (1 / cell))) + kContactSpan - first[a] + 1;
      cells *= n[a];
    }
    if (cells <= double(kContactMaxCells)) {
      for (int a = 0; a < 3; ++a)
        g.first[a] = int(first[a]), g.n[a] = int(n[a]), g.lo[a] = float(first[a] * cell);
      break;
    }
    cell *= 2;
  }
  g.inv_cell = 1 / cell;
}

namespace {

// The grid of the spheres of all[0..count) and more[0..more_count) that lie within reach of one
// of visible[0..visible_count), for `range` and `max_radius` as find_contacts has them
// (contact_grid.comp builds the same on a GPU); w.key: each visible sphere's cell (the grid's
// cell count for one off it).
void build_contact_grid(const Sphere* all, size_t count, const Sphere* visible,
                        size_t visible_count, float range, float max_radius, ContactLists::Work& w,
                        const float* lattice_lo, const float* lattice_hi, const Sphere* more,
                        size_t more_count) {
  // all[0..count) then more[0..more_count), without copying them into one array.
  auto sphere = [&](size_t i) -> const Sphere& { return i < count ? all[i] : more[i - count]; };
  const size_t total = count + more_count;
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  if (lattice_lo && lattice_hi) {
    std::copy(lattice_lo, lattice_lo + 3, lo), std::copy(lattice_hi, lattice_hi + 3, hi);
  } else {
    for (size_t k = 0; k < visible_count; ++k) {
      const float c[3] = {visible[k].x, visible[k].y, visible[k].z};
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[a]), hi[a] = std::max(hi[a], c[a]);
    }
  }
  float r_max = max_radius;  // every rank's (the pipeline's, under MPI); else all's
  if (!(r_max > 0))
    for (size_t i = 0; i < total; ++i) r_max = std::max(r_max, sphere(i).radius);
  ContactGrid& g = w.grid;
  set_contact_lattice(lo, hi, range, r_max, g);
  const size_t cells = g.cells();
  // Only the spheres of cells near a visible sphere's can be anyone's neighbour: the visible
  // spheres' cells widened by kContactSpan along x, then along y and z in passes over whole rows
  // of bytes (vector lanes), not 25 short runs written per visible sphere.
  const int span = kContactSpan;
  w.widening.assign(cells, 0);
  w.key.resize(visible_count);
  for (size_t k = 0; k < visible_count; ++k) {
    const uint32_t c = cell_of(g, visible[k].x, visible[k].y, visible[k].z);
    w.key[k] = c == kOff ? uint32_t(cells) : c;
    if (c == kOff) continue;
    int cx, cy, cz;
    split(g, c, cx, cy, cz);
    const size_t row = c - size_t(cx);
    std::fill(w.widening.begin() + long(row) + std::max(cx - span, 0),
              w.widening.begin() + long(row) + std::min(cx + span, g.n[0] - 1) + 1, 1);
  }
  w.wanted.resize(cells);
  widen(w.widening.data(), w.wanted.data(), size_t(g.n[0]), g.n[1], size_t(g.n[2]), span);
  widen(w.wanted.data(), w.widening.data(), size_t(g.n[0]) * g.n[1], g.n[2], 1, span);
  w.wanted.swap(w.widening);
  // Each sphere's cell in parallel, each thread writing the kept ones of its share in index
  // order (without a branch: a random packing keeps a quarter, at random); then counted into
  // the cells and placed, on one thread: atomic adds from two threads into cells a random
  // packing mixes fought over cache lines (3.9 ms at 500,000 random spheres, 1.7 at fcc), and
  // passes over every sphere's cell for the few kept cost 2-3 ms there.
  const int threads = thread_budget();
  w.kept.resize(std::max(w.kept.size(), size_t(threads)));
  w.kept_count.assign(w.kept.size(), 0);
  RegionFailure failure;
#pragma omp parallel num_threads(threads)
  failure.run([&] {
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    const size_t i0 = total * size_t(t) / size_t(team), i1 = total * size_t(t + 1) / size_t(team);
    std::vector<uint32_t>& mine = w.kept[size_t(t)];
    if (mine.size() < 2 * (i1 - i0)) mine.resize(2 * (i1 - i0));
    size_t n = 0;
    for (size_t i = i0; i < i1; ++i) {
      const Sphere& s = sphere(i);
      const uint32_t c = cell_of(g, s.x, s.y, s.z);
      mine[n] = c, mine[n + 1] = uint32_t(i);  // a rank holds fewer than 2^32 spheres
      n += 2 * size_t((c != kOff) & (s.radius > 0) & (w.wanted[c != kOff ? c : 0] != 0));
    }
    w.kept_count[size_t(t)] = n;
  });
  failure.rethrow();
  w.counts.assign(cells, 0);
  for (size_t t = 0; t < w.kept.size(); ++t)
    for (size_t j = 0; j < w.kept_count[t]; j += 2) ++w.counts[w.kept[t][j]];
  g.start.resize(cells + 1);
  uint32_t at = 0;
  for (size_t c = 0; c < cells; ++c) {
    g.start[c] = at;
    at += w.counts[c];
    w.counts[c] = g.start[c];  // now where the cell's next sphere goes
  }
  g.start[cells] = at;
  g.spheres.resize(at);
  for (size_t t = 0; t < w.kept.size(); ++t)  // the threads' shares in order: by index
    for (size_t j = 0; j < w.kept_count[t]; j += 2) {
      const uint32_t i = w.kept[t][j + 1];
      Sphere& s = g.spheres[w.counts[w.kept[t][j]]++];
      s = sphere(i);
      if (i < count) s.rgba |= 0xff000000u;  // drawn opaque, whatever its alpha says
    }
  const long n_cells = long(cells);
#pragma omp parallel for schedule(dynamic, 4096) num_threads(thread_budget())
  for (long c = 0; c < n_cells; ++c)
    std::sort(g.spheres.begin() + g.start[c], g.spheres.begin() + g.start[c + 1], before);
}

// w.by_cell: the visible spheres in order of their cells (w.key), those of one cell in their
// own order. A stable radix sort, two passes of 12 bits (the cells are fewer than 2^22): a tenth
// of the time a sort of (cell, index) pairs took.
void order_by_cell(ContactLists::Work& w) {
  static_assert(kContactMaxCells < (size_t(1) << 24), "two passes of 12 bits");
  const size_t n = w.key.size();
  w.by_cell.resize(n);
  w.sorting.resize(n);
  for (size_t k = 0; k < n; ++k) w.sorting[k] = uint32_t(k);
  for (int shift = 0; shift < 24; shift += 12) {
    uint32_t count[4097] = {};
    for (uint32_t k : w.sorting) ++count[((w.key[k] >> shift) & 4095) + 1];
    for (int b = 0; b < 4096; ++b) count[b + 1] += count[b];
    for (uint32_t k : w.sorting) w.by_cell[count[(w.key[k] >> shift) & 4095]++] = k;
    w.sorting.swap(w.by_cell);
  }
  w.by_cell.swap(w.sorting);
}

// What list_neighbours leaves for the lanes: for its entries n0 .. n - 1 (which hold the squared
// distance in `reach` and the opacity's byte in `weight`), the fade times the opacity, |u|^2 +
// r^2 and 1 / R. A sqrt and two divisions per neighbour, not per candidate (an opaque one's 255 /
// 255 is 1 exactly).
OSAO_LANES void finish_neighbours(ContactColumns& out, size_t n0, size_t n, float r, float range) {
  float *reach = out.reach.data(), *inv_radius = out.inv_radius.data();
  const float* radius = out.radius.data();
  float* weight = out.weight.data();
  for (size_t j = n0; j < n; ++j) {
    const float d2 = reach[j], cut = range * (r + radius[j]);
    const float fade = std::max(std::min((cut - std::sqrt(d2)) / (kContactFade * cut), 1.0f), 0.0f);
    weight[j] = fade * (weight[j] / 255);
    reach[j] = d2 + r * r, inv_radius[j] = 1 / radius[j];
  }
}

// Appends sphere s's neighbours to `out` (n of them so far), padded to kContactLanes. The cells
// of one row (x) within reach are one run of the grid's spheres; each candidate is written and
// counted only if it is a neighbour, without a branch (most are not, and a branch would be
// mispredicted at most of them).
void list_neighbours(const ContactGrid& g, const Sphere& s, float range, ContactColumns& out,
                     size_t& n) {
  int cx, cy, cz;
  split(g, cell_of(g, s.x, s.y, s.z), cx, cy, cz);
  const int span = kContactSpan;
  const int x0 = std::max(cx - span, 0), x1 = std::min(cx + span, g.n[0] - 1);
  const size_t n0 = n;
  for (int z = std::max(cz - span, 0); z <= std::min(cz + span, g.n[2] - 1); ++z)
    for (int y = std::max(cy - span, 0); y <= std::min(cy + span, g.n[1] - 1); ++y) {
      const size_t row = (size_t(z) * g.n[1] + y) * g.n[0];
      const uint32_t first = g.start[row + x0], last = g.start[row + x1 + 1];
      if (out.weight.size() < n + (last - first) + kContactLanes)
        out.resize(2 * (n + (last - first) + kContactLanes));
      float *ux = out.u[0].data(), *uy = out.u[1].data(), *uz = out.u[2].data();
      float *d2s = out.reach.data(), *radius = out.radius.data(), *opacity = out.weight.data();
      for (uint32_t at = first; at < last; ++at) {
        const Sphere& o = g.spheres[at];
        const float u[3] = {o.x - s.x, o.y - s.y, o.z - s.z};
        const float d2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        const float cut = range * (s.radius + o.radius);
        ux[n] = u[0], uy[n] = u[1], uz[n] = u[2], d2s[n] = d2, radius[n] = o.radius;
        opacity[n] = float(o.rgba >> 24);
        // Near, and not itself: & and |, not && (a branch, mispredicted in random packings).
        const int near = d2 < cut * cut, itself = (d2 == 0) & (o.radius == s.radius);
        n += size_t(near & (itself ^ 1));
      }
    }
  finish_neighbours(out, n0, n, s.radius, range);
  for (; n % kContactLanes; ++n) {
    out.u[0][n] = out.u[1][n] = out.u[2][n] = 0;
    out.reach[n] = out.inv_radius[n] = 1, out.radius[n] = out.weight[n] = 0;
  }
}

// Sphere k's six axis terms (ContactLists::axes), in vector lanes.
OSAO_LANES void axis_terms(ContactLists& lists, uint32_t k, float r) {
  for (int a = 0; a < 6; ++a) {
    float normal[3] = {0, 0, 0};
    normal[a % 3] = a < 3 ? 1.0f : -1.0f;
    lists.axes[6 * k + a] = contact_visibility(lists, k, r, normal);
  }
}

}  // namespace

void ContactColumns::resize(size_t n) {
  for (auto* v : {&u[0], &u[1], &u[2], &reach, &inv_radius, &radius, &weight}) v->resize(n);
}

void find_contacts(const Sphere* all, size_t count, const Sphere* visible, size_t visible_count,
                   float range, float max_radius, ContactLists& out, const float* lattice_lo,
                   const float* lattice_hi, const Sphere* more, size_t more_count) {
  out.first.assign(visible_count, 0);
  out.last.assign(visible_count, 0);
  out.part.assign(visible_count, 0);
  out.axes.assign(6 * visible_count, 1.0f);
  if (visible_count == 0) return;
  ContactLists::Work& w = out.work;
  build_contact_grid(all, count, visible, visible_count, range, max_radius, w, lattice_lo,
                     lattice_hi, more, more_count);
  const ContactGrid& g = w.grid;
  // The visible spheres taken cell by cell, so that neighbouring ones read the same rows of the
  // grid while they are in cache (visible spheres of a random packing come in no such order).
  order_by_cell(w);
  // Each thread lists the neighbours of a share of them into a part of its own.
  const int threads = thread_budget();
  if (out.parts.size() < size_t(threads)) out.parts.resize(size_t(threads));
  RegionFailure failure;  // a part's columns that cannot grow
#pragma omp parallel num_threads(threads)
  failure.run([&] {
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    const size_t i0 = visible_count * t / team, i1 = visible_count * (t + 1) / team;
    ContactColumns& mine = out.parts[size_t(t)];
    size_t n = 0;
    for (size_t i = i0; i < i1; ++i) {
      const uint32_t k = w.by_cell[i];
      out.first[k] = uint32_t(n);
      list_neighbours(g, visible[k], range, mine, n);
      out.last[k] = uint32_t(n);
      out.part[k] = uint16_t(t);
    }
    // The term at the six points where the axes leave each sphere.
    for (size_t i = i0; i < i1; ++i) {
      const uint32_t k = w.by_cell[i];
      axis_terms(out, k, visible[k].radius);
    }
  });
  failure.rethrow();
}

}  // namespace osao
