// The density volume's splat on the CPU: each particle's sphere volume shared among the voxels
// around it (trilinear) or put in its own (voxel). pack_spheres (particles.h) splats while it
// packs; these are the same splat from spheres already packed.
#pragma once

#include <cstddef>
#include <vector>

#include "density_volume.h"
#include "frame.h"
#include "osao_export.h"

namespace osao {

// A particle on its way into the density volume: its voxel coordinates and splatted density.
struct Deposit {
  float u[3];
  float mass;
};

// What pack_spheres' splat keeps between frames, so that no frame allocates, and how it went.
// Each thread owns a range of the grid's z layers. Particles in spatial order (a simulation's,
// sorted by cells) go straight into the volume where their splat stays inside their thread's
// layers (which then follow where each thread's particles lie); the others are binned by z layer
// and splatted by the layers' owners after a barrier (the layers in work stay in the cache
// whatever the order). The order is sampled from pairs of consecutive particles each frame.
struct SplatScratch {
  std::vector<std::vector<std::vector<Deposit>>> bins;  // [thread][layer]
  std::vector<size_t> first, end;                       // [thread]: the z layers it owns
  bool in_order = false;  // this frame's particles lay in spatial order: most went straight in
};

// The density splat of pack_spheres alone, from spheres it packed (a second pass when the grid is
// known only after them: under MPI, after the ranks agree on the bounds): reads the packed
// buffer, not the simulation's arrays again.
OSAO_EXPORT void splat_spheres(const std::vector<Sphere>& spheres, DensityVolume& volume, float g,
                               SplatScratch& scratch);
// The same for packed ellipsoids (their spheres of equal volume), added to what is there: call
// after splat_spheres.
OSAO_EXPORT void splat_ellipsoids(const std::vector<Ellipsoid>& ellipsoids, DensityVolume& volume,
                                  float g);

// The half bonds' cylinders (frame.h), added to what is there (`bond_ao yes`, docs/deck.md): the
// part of each half outside its atom's sphere (from sqrt(R^2 - r^2) along the axis to the end),
// its volume (times its opacity) as two spheres of equal volume at the middles of its two halves.
// Serial; call after splat_spheres.
OSAO_EXPORT void splat_bonds(const BondSet& bonds, DensityVolume& volume, float g);

}  // namespace osao
