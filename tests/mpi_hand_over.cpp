// Under mpiexec: the hand-over of `renderers per_node` (NodeRenderers::hand_over, no GL). Rank 0
// draws for every rank of the node; each rank hands it spheres, ellipsoids and bonds whose
// values name the rank, and rank 0 must hold all in rank order, each half's atom index shifted
// to its atom's new place. Then rank 0 cannot make room (an address-space limit): it must throw
// its own error and every other rank OtherRankFailed, none left in a collective; and the next
// hand-over must work again. Usage: mpiexec -n P mpi_hand_over
#include <mpi.h>
#include <sys/resource.h>

#include <cstdio>
#include <fstream>
#include <new>
#include <string>

#include "frame/renderers.h"

namespace {

using osao::BondSet;
using osao::Ellipsoid;
using osao::Sphere;

// Rank q's records: q + 1 spheres, q ellipsoids, q + 1 bond atoms with a half at each.
void records(int q, std::vector<Sphere>& spheres, std::vector<Ellipsoid>& ellipsoids,
             BondSet& bonds) {
  spheres.assign(q + 1, Sphere{float(q), 0, 0, 0.5f, uint32_t(q)});
  ellipsoids.assign(q,
                    Ellipsoid{Sphere{float(q), 1, 0, 0.5f, uint32_t(q)}, {1, 1, 1}, {1, 0, 0, 0}});
  bonds.atoms.assign(q + 1, Sphere{float(q), 2, 0, 0.5f, uint32_t(q)});
  bonds.halves.clear();
  for (int i = 0; i <= q; ++i) bonds.halves.push_back({{0, 0, 0}, 0.1f, uint32_t(i), uint32_t(q)});
}

// Bytes of address space this process has mapped.
rlim_t mapped() {
  std::ifstream status("/proc/self/status");
  for (std::string key; status >> key;) {
    rlim_t kib = 0;
    if (key == "VmSize:" && status >> kib) return kib * 1024;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1, failed = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  auto expect = [&](bool ok, const char* what) {
    if (ok) return;
    std::fprintf(stderr, "rank %d: %s\n", rank, what);
    failed = 1;
  };
  {
    osao::MpiCollectives all(MPI_COMM_WORLD);
    osao::NodeRenderers node(all, MPI_COMM_WORLD, osao::Renderers::per_node);
    expect(node.renders() == (rank == 0), "not rank 0 alone draws (all ranks on one node)");
    expect(!node.composites(), "one rendering rank composites");
    std::vector<Sphere> spheres;
    std::vector<Ellipsoid> ellipsoids;
    BondSet bonds;
    records(rank, spheres, ellipsoids, bonds);
    node.hand_over(spheres, ellipsoids, bonds);
    if (rank == 0) {
      size_t s = 0, e = 0, a = 0, h = 0;
      for (int q = 0; q < size; ++q) {
        for (int i = 0; i <= q; ++i, ++s) expect(spheres.at(s).rgba == uint32_t(q), "sphere order");
        for (int i = 0; i < q; ++i, ++e)
          expect(ellipsoids.at(e).sphere.rgba == uint32_t(q), "ellipsoid order");
        for (int i = 0; i <= q; ++i, ++h) {
          const osao::Bond& half = bonds.halves.at(h);
          expect(half.rgba == uint32_t(q) && half.atom == a + i &&
                     bonds.atoms.at(half.atom).rgba == uint32_t(q),
                 "a half's atom is not its own rank's atom");
        }
        a += q + 1;
      }
      expect(s == spheres.size() && e == ellipsoids.size() && h == bonds.halves.size() &&
                 a == bonds.atoms.size(),
             "more records than handed over");
    }
    // Rank 0 cannot take the others' spheres (100 MB each) within 64 MB more address space.
    rlimit given{};
    getrlimit(RLIMIT_AS, &given);
    if (rank > 0) spheres.assign(5000000, Sphere{});
    if (rank == 0) {
      rlimit tight = given;
      tight.rlim_cur = mapped() + (64 << 20);
      setrlimit(RLIMIT_AS, &tight);
    }
    MPI_Barrier(MPI_COMM_WORLD);
    std::string caught = "nothing";
    try {
      node.hand_over(spheres, ellipsoids, bonds);
    } catch (const osao::OtherRankFailed&) {
      caught = "OtherRankFailed";
    } catch (const std::bad_alloc&) {
      caught = "bad_alloc";
    }
    if (rank == 0) setrlimit(RLIMIT_AS, &given);
    if (size > 1)
      expect(caught == (rank == 0 ? "bad_alloc" : "OtherRankFailed"),
             ("a renderer without room: caught " + caught).c_str());
    // Nobody is left in a collective: the next hand-over goes through.
    records(rank, spheres, ellipsoids, bonds);
    node.hand_over(spheres, ellipsoids, bonds);
    if (rank == 0)
      expect(spheres.size() == size_t(size) * (size + 1) / 2, "the hand-over after a failure");
  }
  MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (rank == 0 && !failed)
    std::printf("%d ranks: handed over in rank order; a renderer without room released all\n",
                size);
  MPI_Finalize();
  return failed;
}
