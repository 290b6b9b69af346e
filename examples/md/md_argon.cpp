// md_argon: a small but real molecular dynamics program that images itself in situ with osao.
//
// Lennard-Jones argon in reduced units (epsilon = sigma = mass = 1), pair potential cut at 2.5
// and shifted to zero there, velocity Verlet, a Verlet neighbour list (skin 0.3) built from a
// linked-cell grid, so every step is O(N). Forces are computed with OpenMP over half neighbour
// lists (each pair once, Newton's third law): every thread adds into its own force array and the
// arrays are summed afterwards, so there are no races and no atomics.
//
// The scenario: an fcc slab of liquid-density argon fills the box in x and z and a thin layer in
// y, with vacuum on both sides (the box is periodic in all three directions; the vacuum in y is
// wide enough that the two faces do not meet during a run). It starts as a hot lattice (T0 = 4);
// melting takes up most of that kinetic energy and the fluid settles near T = 1.4, above the
// liquid-vapour critical temperature of this potential (about 1.1): its own pressure blows the
// sheet apart, it cools as it expands, and it tears into clusters and droplets (by step 3000 the
// largest cluster holds under a third of the atoms).
//
// osao is called once per step with the simulation's own arrays (no copy): positions are one
// double x[3 N] array (AoS, stride 24 bytes), types one int32 array.
#include <osao/osao.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace {

constexpr double kCutoff = 2.5;   // LJ cutoff, in sigma
constexpr double kSkin = 0.3;     // neighbour-list skin: the list holds pairs within 2.8
constexpr double kDensity = 0.8;  // number density of the initial fcc slab
// The slab is kSlabCells fcc cells (10.3 sigma) thick whatever the atom count, so it breaks up
// on the same time scale in a small test as in a big run; --atoms sets its lateral size. The box
// is kBoxY * Lx long in y (Lx = Lz): the rest is vacuum, split evenly on both sides.
constexpr int kSlabCells = 6;
constexpr double kBoxY = 1.8;

// The deck used without --deck. `every` and `output` are filled in from the command line. The
// colours are quoted: a bare # starts a comment.
constexpr const char* kDefaultDeck =
    "# md_argon's built-in deck: the hot argon slab seen nearly edge-on, its normal (y) across\n"
    "size 1280 720\n"
    "view 80 20\n"
    "zoom 2.8\n"
    "color 1 \"#c8d4e8\"\n"
    "color 2 \"#e8b070\"\n"
    "background \"#101418\"\n";

struct Options {
  long long atoms = 115200;
  long long steps = 4000;
  double dt = 0.005;
  double temperature = 4.0;
  std::string deck;  // a deck file; empty: the built-in deck
  long long every = 100;
  bool every_given = false;
  std::string output = "frames/argon.*.png";
  bool output_given = false;
};

void usage(std::FILE* out) {
  std::fprintf(out,
               "usage: md_argon [--atoms N] [--steps S] [--dt DT] [--temperature T]\n"
               "                [--deck FILE] [--every K] [--output PATTERN] [--help]\n"
               "\n"
               "Lennard-Jones argon (reduced units): a hot liquid slab in vacuum that its own\n"
               "pressure tears apart, imaged in situ by osao.\n"
               "\n"
               "  --atoms N        about N atoms (rounded to whole fcc cells; default 115200)\n"
               "  --steps S        time steps (default 4000)\n"
               "  --dt DT          time step in LJ units (default 0.005)\n"
               "  --temperature T  initial temperature of the lattice (default 4.0: the melted\n"
               "                   fluid settles near 1.4 and cools as it expands)\n"
               "  --deck FILE      an osao deck (default: a built-in one)\n"
               "  --every K        render every K steps (default 100)\n"
               "  --output PATTERN image files, '*' becomes the step (default "
               "frames/argon.*.png)\n"
               "\n"
               "--every and --output are appended to the deck (later settings win).\n"
               "OMP_NUM_THREADS sets the number of threads.\n");
}

[[noreturn]] void fail(const std::string& message) {
  std::fprintf(stderr, "md_argon: %s\n", message.c_str());
  std::exit(2);
}

long long parse_integer(const char* name, const char* text, long long low) {
  char* end = nullptr;
  errno = 0;
  long long value = std::strtoll(text, &end, 10);
  if (errno != 0 || end == text || *end != '\0' || value < low)
    fail(std::string(name) + " takes an integer >= " + std::to_string(low) + ", got '" + text +
         "'");
  return value;
}

double parse_positive(const char* name, const char* text) {
  char* end = nullptr;
  double value = std::strtod(text, &end);
  if (end == text || *end != '\0' || !(value > 0) || !std::isfinite(value))
    fail(std::string(name) + " takes a positive number, got '" + text + "'");
  return value;
}

Options parse_options(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      usage(stdout);
      std::exit(0);
    }
    if (i + 1 >= argc) {
      usage(stderr);
      fail(arg.rfind("--", 0) == 0 ? arg + " needs a value" : "unknown argument '" + arg + "'");
    }
    const char* value = argv[++i];
    if (arg == "--atoms") {
      o.atoms = parse_integer("--atoms", value, 4);
    } else if (arg == "--steps") {
      o.steps = parse_integer("--steps", value, 0);
    } else if (arg == "--dt") {
      o.dt = parse_positive("--dt", value);
    } else if (arg == "--temperature") {
      o.temperature = parse_positive("--temperature", value);
    } else if (arg == "--deck") {
      o.deck = value;
    } else if (arg == "--every") {
      o.every = parse_integer("--every", value, 1);
      o.every_given = true;
    } else if (arg == "--output") {
      o.output = value;
      o.output_given = true;
    } else {
      usage(stderr);
      fail("unknown option '" + arg + "'");
    }
  }
  return o;
}

// Random numbers that are the same with every C++ library: mt19937_64 is fully specified, the
// conversions to uniform and normal deviates are written out here.
class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double normal() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    double u = 1.0 - uniform();  // (0, 1]
    double r = std::sqrt(-2.0 * std::log(u));
    double phi = 6.283185307179586 * uniform();
    spare_ = r * std::sin(phi);
    have_spare_ = true;
    return r * std::cos(phi);
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool have_spare_ = false;
};

struct Thermo {
  double kinetic = 0.0;    // total kinetic energy
  double potential = 0.0;  // total potential energy
};

class System {
 public:
  // Positions, velocities and forces: AoS, atom i at [3 i], [3 i + 1], [3 i + 2].
  std::vector<double> x, v, f;
  std::vector<std::int32_t> type;  // 1: the slab's lower half, 2: its upper half
  double length[3] = {0, 0, 0};
  std::size_t natoms = 0;
  long long neighbour_builds = 0;

  // An fcc slab of `cells_xz` x `cells_y` x `cells_xz` unit cells at kDensity, centred in y.
  void create(int cells_xz, int cells_y, double temperature, std::uint64_t seed) {
    const double a = std::cbrt(4.0 / kDensity);
    length[0] = length[2] = cells_xz * a;
    length[1] = kBoxY * length[0];
    const double slab = cells_y * a;
    if (slab + 2.0 * (kCutoff + kSkin) > length[1]) fail("the slab is too thick for the box");
    const double y0 = 0.5 * (length[1] - slab);
    static const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    natoms = 4 * static_cast<std::size_t>(cells_xz) * cells_y * cells_xz;
    x.resize(3 * natoms);
    type.resize(natoms);
    std::size_t n = 0;
    for (int iz = 0; iz < cells_xz; ++iz)
      for (int iy = 0; iy < cells_y; ++iy)
        for (int ix = 0; ix < cells_xz; ++ix)
          for (const auto& b : basis) {
            x[3 * n] = (ix + b[0] + 0.25) * a;
            x[3 * n + 1] = y0 + (iy + b[1] + 0.25) * a;
            x[3 * n + 2] = (iz + b[2] + 0.25) * a;
            type[n] = (iy + b[1] + 0.25) * 2 < cells_y ? 1 : 2;
            ++n;
          }

    // Maxwell-Boltzmann velocities, zero total momentum, scaled to exactly `temperature`.
    Random random(seed);
    v.resize(3 * natoms);
    for (auto& vi : v) vi = random.normal();
    double mean[3] = {0, 0, 0};
    for (std::size_t i = 0; i < natoms; ++i)
      for (int d = 0; d < 3; ++d) mean[d] += v[3 * i + d];
    for (double& m : mean) m /= static_cast<double>(natoms);
    double sum2 = 0.0;
    for (std::size_t i = 0; i < natoms; ++i)
      for (int d = 0; d < 3; ++d) {
        v[3 * i + d] -= mean[d];
        sum2 += v[3 * i + d] * v[3 * i + d];
      }
    const double scale = std::sqrt(temperature * degrees_of_freedom() / sum2);
    for (auto& vi : v) vi *= scale;

    f.assign(3 * natoms, 0.0);
    setup_cells();
    build_neighbours();
    thermo_.potential = compute_forces();
  }

  double degrees_of_freedom() const { return 3.0 * static_cast<double>(natoms) - 3.0; }

  // One velocity Verlet step.
  void step(double dt) {
    const double half = 0.5 * dt;
    const double L0 = length[0], L1 = length[1], L2 = length[2];
    double* xp = x.data();
    double* vp = v.data();
    const double* fp = f.data();
    const long long n = static_cast<long long>(natoms);
#pragma omp parallel for schedule(static)
    for (long long i = 0; i < n; ++i) {
      for (int d = 0; d < 3; ++d) vp[3 * i + d] += half * fp[3 * i + d];
      double p[3];
      for (int d = 0; d < 3; ++d) p[d] = xp[3 * i + d] + dt * vp[3 * i + d];
      // Keep every atom inside the box: the arrays osao reads are always wrapped.
      if (p[0] < 0) p[0] += L0;
      if (p[0] >= L0) p[0] -= L0;
      if (p[1] < 0) p[1] += L1;
      if (p[1] >= L1) p[1] -= L1;
      if (p[2] < 0) p[2] += L2;
      if (p[2] >= L2) p[2] -= L2;
      for (int d = 0; d < 3; ++d) xp[3 * i + d] = p[d];
    }
    if (max_displacement() > 0.5 * kSkin) build_neighbours();
    thermo_.potential = compute_forces();
    double* vq = v.data();
#pragma omp parallel for schedule(static)
    for (long long i = 0; i < n; ++i)
      for (int d = 0; d < 3; ++d) vq[3 * i + d] += half * fp[3 * i + d];
  }

  Thermo thermo() {
    double kinetic = 0.0;
    const double* vp = v.data();
    const long long n = static_cast<long long>(3 * natoms);
#pragma omp parallel for reduction(+ : kinetic)
    for (long long k = 0; k < n; ++k) kinetic += vp[k] * vp[k];
    thermo_.kinetic = 0.5 * kinetic;
    return thermo_;
  }

 private:
  // Linked cells: at least kCutoff + kSkin wide, at least 3 per axis, so the 27 cells around a
  // cell are distinct and hold every neighbour within the list radius.
  int ncell_[3] = {0, 0, 0};
  double cell_scale_[3] = {0, 0, 0};  // cells per unit length
  // Per cell: itself, then the 13 of its 26 neighbours that lie "forward" of it. Every pair of
  // neighbouring cells appears once in these half stencils.
  std::vector<int> cell_stencil_;
  std::vector<int> cell_start_;  // atoms of cell c: cell_atoms_[cell_start_[c] ...]
  std::vector<int> cell_atoms_;
  std::vector<int> cell_of_;
  // Half neighbour lists (each pair once), `capacity_` + 1 slots per atom.
  std::vector<int> neighbours_;
  std::vector<int> neighbour_count_;
  int capacity_ = 48;
  std::vector<double> x_at_build_;
  // One force array per thread: pair (i, j) adds to i and j in the array of the thread that
  // owns i; the arrays are summed afterwards. No two threads write the same memory.
  std::vector<std::vector<double>> thread_forces_;
  Thermo thermo_;

  static int threads() {
#ifdef _OPENMP
    return omp_get_max_threads();
#else
    return 1;
#endif
  }
  static int thread() {
#ifdef _OPENMP
    return omp_get_thread_num();
#else
    return 0;
#endif
  }

  void setup_cells() {
    for (int d = 0; d < 3; ++d) {
      ncell_[d] = static_cast<int>(length[d] / (kCutoff + kSkin));
      if (ncell_[d] < 3) fail("the box is too small for the cutoff: use more atoms");
      cell_scale_[d] = ncell_[d] / length[d];
    }
    const int total = ncell_[0] * ncell_[1] * ncell_[2];
    cell_stencil_.resize(14 * static_cast<std::size_t>(total));
    for (int cz = 0; cz < ncell_[2]; ++cz)
      for (int cy = 0; cy < ncell_[1]; ++cy)
        for (int cx = 0; cx < ncell_[0]; ++cx) {
          const int c = (cz * ncell_[1] + cy) * ncell_[0] + cx;
          int* stencil = &cell_stencil_[14 * static_cast<std::size_t>(c)];
          int k = 0;
          stencil[k++] = c;
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                const bool forward = dz > 0 || (dz == 0 && (dy > 0 || (dy == 0 && dx > 0)));
                if (!forward) continue;
                const int nx = (cx + dx + ncell_[0]) % ncell_[0];
                const int ny = (cy + dy + ncell_[1]) % ncell_[1];
                const int nz = (cz + dz + ncell_[2]) % ncell_[2];
                stencil[k++] = (nz * ncell_[1] + ny) * ncell_[0] + nx;
              }
        }
    cell_start_.resize(total + 1);
    cell_atoms_.resize(natoms);
    cell_of_.resize(natoms);
    neighbour_count_.resize(natoms);
    thread_forces_.resize(threads());
    for (auto& forces : thread_forces_) forces.assign(3 * natoms, 0.0);
  }

  // Minimum image of a difference along axis d.
  double wrap(double dx, int d) const {
    if (dx > 0.5 * length[d]) return dx - length[d];
    if (dx < -0.5 * length[d]) return dx + length[d];
    return dx;
  }

  double max_displacement() const {
    double max2 = 0.0;
    const long long n = static_cast<long long>(natoms);
#pragma omp parallel for reduction(max : max2)
    for (long long i = 0; i < n; ++i) {
      double r2 = 0.0;
      for (int d = 0; d < 3; ++d) {
        double dx = wrap(x[3 * i + d] - x_at_build_[3 * i + d], d);
        r2 += dx * dx;
      }
      max2 = std::max(max2, r2);
    }
    return std::sqrt(max2);
  }

  // Bins the atoms (a counting sort, O(N)), then lists for every atom i its neighbours within
  // kCutoff + kSkin: the atoms j > i of its own cell and all atoms of the 13 forward cells. If an
  // atom has more than `capacity_` neighbours, the lists grow and are built again.
  void build_neighbours() {
    const int ncells = ncell_[0] * ncell_[1] * ncell_[2];
    std::fill(cell_start_.begin(), cell_start_.end(), 0);
    for (std::size_t i = 0; i < natoms; ++i) {
      int c[3];
      for (int d = 0; d < 3; ++d)
        c[d] = std::min(ncell_[d] - 1, static_cast<int>(x[3 * i + d] * cell_scale_[d]));
      cell_of_[i] = (c[2] * ncell_[1] + c[1]) * ncell_[0] + c[0];
      ++cell_start_[cell_of_[i] + 1];
    }
    for (int c = 0; c < ncells; ++c) cell_start_[c + 1] += cell_start_[c];
    {
      std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
      for (std::size_t i = 0; i < natoms; ++i) cell_atoms_[fill[cell_of_[i]]++] = int(i);
    }

    const double list2 = (kCutoff + kSkin) * (kCutoff + kSkin);
    const long long n = static_cast<long long>(natoms);
    for (;;) {
      const std::size_t stride = static_cast<std::size_t>(capacity_) + 1;
      neighbours_.resize(stride * natoms);
      int most = 0;
#pragma omp parallel for schedule(dynamic, 512) reduction(max : most)
      for (long long i = 0; i < n; ++i) {
        const double xi = x[3 * i], yi = x[3 * i + 1], zi = x[3 * i + 2];
        int* list = &neighbours_[stride * i];
        int count = 0;
        const int* stencil = &cell_stencil_[14 * static_cast<std::size_t>(cell_of_[i])];
        for (int k = 0; k < 14; ++k) {
          const int c = stencil[k];
          for (int m = cell_start_[c]; m < cell_start_[c + 1]; ++m) {
            const int j = cell_atoms_[m];
            const double dx = wrap(xi - x[3 * j], 0);
            const double dy = wrap(yi - x[3 * j + 1], 1);
            const double dz = wrap(zi - x[3 * j + 2], 2);
            // Branch-free: the store always happens, the count moves on only for a neighbour
            // (a list has one spare slot for the store past its capacity).
            list[std::min(count, capacity_)] = j;
            count += (k > 0 || j > i) && dx * dx + dy * dy + dz * dz < list2;
          }
        }
        neighbour_count_[i] = count;
        most = std::max(most, count);
      }
      if (most <= capacity_) break;
      capacity_ = most + most / 4 + 8;
    }
    x_at_build_ = x;
    ++neighbour_builds;
  }

  // Forces from the half lists; returns the total potential energy.
  double compute_forces() {
    const double cut2 = kCutoff * kCutoff;
    const double ir6c = 1.0 / (cut2 * cut2 * cut2);
    const double shift = 4.0 * ir6c * (ir6c - 1.0);  // the potential is shifted to 0 at the cutoff
    const double L0 = length[0], L1 = length[1], L2 = length[2];
    const double h0 = 0.5 * L0, h1 = 0.5 * L1, h2 = 0.5 * L2;
    const double* xp = x.data();
    double* fp = f.data();
    const int* lists = neighbours_.data();
    const int* counts = neighbour_count_.data();
    const std::size_t stride = static_cast<std::size_t>(capacity_) + 1;
    const long long n = static_cast<long long>(natoms);
    const int nthreads = static_cast<int>(thread_forces_.size());
    double energy = 0.0;
#pragma omp parallel num_threads(nthreads) reduction(+ : energy)
    {
      double* ft = thread_forces_[thread()].data();
      std::fill(ft, ft + 3 * n, 0.0);
      // Static: for a given thread count each thread sums the same pairs in the same order, so a
      // run is reproducible bit for bit.
#pragma omp for schedule(static)
      for (long long i = 0; i < n; ++i) {
        const double xi = xp[3 * i], yi = xp[3 * i + 1], zi = xp[3 * i + 2];
        const int* list = lists + stride * i;
        double fx = 0, fy = 0, fz = 0, e = 0;
        for (int k = 0; k < counts[i]; ++k) {
          const int j = list[k];
          double dx = xi - xp[3 * j], dy = yi - xp[3 * j + 1], dz = zi - xp[3 * j + 2];
          dx = dx > h0 ? dx - L0 : (dx < -h0 ? dx + L0 : dx);
          dy = dy > h1 ? dy - L1 : (dy < -h1 ? dy + L1 : dy);
          dz = dz > h2 ? dz - L2 : (dz < -h2 ? dz + L2 : dz);
          const double r2 = dx * dx + dy * dy + dz * dz;
          // Branch-free (about a third of the listed pairs lie beyond the cutoff, unpredictably).
          const double inside = r2 < cut2 ? 1.0 : 0.0;
          const double ir2 = 1.0 / r2;
          const double ir6 = ir2 * ir2 * ir2;
          const double force = inside * 48.0 * ir6 * (ir6 - 0.5) * ir2;  // F / r
          fx += force * dx;
          fy += force * dy;
          fz += force * dz;
          ft[3 * j] -= force * dx;
          ft[3 * j + 1] -= force * dy;
          ft[3 * j + 2] -= force * dz;
          e += inside * (4.0 * ir6 * (ir6 - 1.0) - shift);
        }
        ft[3 * i] += fx;
        ft[3 * i + 1] += fy;
        ft[3 * i + 2] += fz;
        energy += e;
      }
      // (the implicit barrier above: every thread's array is complete)
#pragma omp for schedule(static)
      for (long long k = 0; k < 3 * n; ++k) {
        double sum = 0.0;
        for (int t = 0; t < nthreads; ++t) sum += thread_forces_[t][k];
        fp[k] = sum;
      }
    }
    return energy;
  }
};

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot read the deck '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Exits unless `status` is OSAO_OK or OSAO_SKIPPED.
void check(osao_status status, const osao_context* context, const char* what) {
  if (status == OSAO_OK || status == OSAO_SKIPPED) return;
  std::fprintf(stderr, "md_argon: %s failed (status %d): %s\n", what, static_cast<int>(status),
               osao_last_error(context));
  std::exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const Options options = parse_options(argc, argv);

  // Lattice cells for about `atoms` atoms, 4 atoms a cell.
  const int cells_y = kSlabCells;
  const int cells_xz =
      std::max(1, static_cast<int>(std::lround(std::sqrt(options.atoms / (4.0 * cells_y)))));

  System system;
  system.create(cells_xz, cells_y, options.temperature, 87287);
  const std::size_t natoms = system.natoms;

  // The deck: a file, or the built-in text; --every and --output go last, so they win.
  std::string deck_text;
  const bool plain_file = !options.deck.empty() && !options.every_given && !options.output_given;
  if (!plain_file) {
    deck_text = options.deck.empty() ? std::string(kDefaultDeck) : read_file(options.deck);
    if (!deck_text.empty() && deck_text.back() != '\n') deck_text += '\n';
    if (options.deck.empty() || options.every_given)
      deck_text += "every " + std::to_string(options.every) + "\n";
    if (options.deck.empty() || options.output_given)
      deck_text += "output \"" + options.output + "\"\n";
  }
  osao_context* context = nullptr;
  check(osao_initialize(plain_file ? options.deck.c_str() : nullptr,
                        plain_file ? nullptr : deck_text.c_str(), OSAO_NO_MPI, &context),
        nullptr, "osao_initialize");

  // What osao reads: the simulation's own arrays, described in place.
  osao_particles particles{};
  particles.count = natoms;
  particles.real = OSAO_FLOAT64;
  particles.position_stride = 3 * sizeof(double);
  particles.type = system.type.data();
  particles.type_stride = sizeof(std::int32_t);
  osao_box box{};
  for (int d = 0; d < 3; ++d) {
    box.lo[d] = 0.0;
    box.hi[d] = system.length[d];
    box.periodic[d] = 1;
  }

  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  std::printf(
      "md_argon: %zu atoms (%d x %d x %d fcc cells, density %.2f) in a %.1f x %.1f x %.1f "
      "box, T0 %.2f, dt %g, %lld steps, %d threads\n",
      natoms, cells_xz, cells_y, cells_xz, kDensity, system.length[0], system.length[1],
      system.length[2], options.temperature, options.dt, options.steps, threads);
  std::printf("%9s %10s %12s %12s %12s %12s\n", "step", "T", "PE/atom", "KE/atom", "E/atom",
              "drift E");

  double adaptor_seconds = 0.0;
  long long frames = 0;
  auto execute = [&](long long step) {
    particles.x = system.x.data();  // the arrays do not move, but say so every step anyway
    particles.y = system.x.data() + 1;
    particles.z = system.x.data() + 2;
    const auto t0 = Clock::now();
    const osao_status status =
        osao_execute(context, step, static_cast<double>(step) * options.dt, &particles, &box);
    adaptor_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    check(status, context, "osao_execute");
    if (status == OSAO_OK) ++frames;
  };

  const double per_atom = 1.0 / static_cast<double>(natoms);
  double e0 = 0.0, max_drift = 0.0;
  auto print_thermo = [&](long long step) {
    const Thermo t = system.thermo();
    const double e = (t.kinetic + t.potential) * per_atom;
    if (step == 0) e0 = e;
    const double drift = (e - e0) / std::fabs(e0);
    max_drift = std::max(max_drift, std::fabs(drift));
    std::printf("%9lld %10.4f %12.5f %12.5f %12.6f %12.2e\n", step,
                2.0 * t.kinetic / system.degrees_of_freedom(), t.potential * per_atom,
                t.kinetic * per_atom, e, drift);
    std::fflush(stdout);
  };

  const auto md_start = Clock::now();
  print_thermo(0);
  execute(0);
  for (long long step = 1; step <= options.steps; ++step) {
    system.step(options.dt);
    if (step % 100 == 0 || step == options.steps) print_thermo(step);
    execute(step);
  }
  const auto md_end = Clock::now();
  check(osao_finalize(context), nullptr, "osao_finalize");
  const auto end = Clock::now();

  const double total = std::chrono::duration<double>(end - start).count();
  const double loop = std::chrono::duration<double>(md_end - md_start).count();
  std::printf(
      "md_argon: %lld steps of %zu atoms in %.2f s (%.2f s in the step loop, %.3f ms a step, "
      "%lld neighbour-list builds); max |E drift| %.2e of |E0|\n",
      options.steps, natoms, total, loop, 1e3 * loop / std::max(1LL, options.steps),
      system.neighbour_builds, max_drift);
  std::printf(
      "md_argon: osao_execute: %.3f s for %lld frames (%.1f ms a frame), %.2f%% of the "
      "wall time\n",
      adaptor_seconds, frames, frames ? 1e3 * adaptor_seconds / frames : 0.0,
      100.0 * adaptor_seconds / total);
  return 0;
}
