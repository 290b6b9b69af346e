// vertex_cones' contact term (render/cpu/contact.h): the closed-form occlusion of one sphere
// against a cosine-weighted count of rays, the neighbour lists against a search of every pair,
// and the same bits whatever order the spheres come in.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "cpu/contact.h"

namespace osao {
namespace {

// The share of cosine-weighted rays from p (normal n) that hit the sphere (c, R): what the
// contact term stands for, by counting.
double counted_share(const double p[3], const double n[3], const double c[3], double R, int rays,
                     uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  // A frame about n.
  double t[3] = {1, 0, 0};
  if (std::abs(n[0]) > 0.9) t[0] = 0, t[1] = 1;
  const double d = t[0] * n[0] + t[1] * n[1] + t[2] * n[2];
  for (int a = 0; a < 3; ++a) t[a] -= d * n[a];
  const double tl = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
  for (double& v : t) v /= tl;
  const double b[3] = {n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2],
                       n[0] * t[1] - n[1] * t[0]};
  int hits = 0;
  for (int k = 0; k < rays; ++k) {
    const double r = std::sqrt(u(rng)), phi = 2 * M_PI * u(rng), z = std::sqrt(1 - r * r);
    double w[3];
    for (int a = 0; a < 3; ++a)
      w[a] = r * std::cos(phi) * t[a] + r * std::sin(phi) * b[a] + z * n[a];
    const double o[3] = {c[0] - p[0], c[1] - p[1], c[2] - p[2]};
    const double along = o[0] * w[0] + o[1] * w[1] + o[2] * w[2];
    const double o2 = o[0] * o[0] + o[1] * o[1] + o[2] * o[2];
    hits += along > 0 && o2 - along * along < R * R;
  }
  return double(hits) / rays;
}

// The term at the surface point of sphere `s` with world normal n, its only neighbour `o`.
float one_neighbour(const Sphere& s, const Sphere& o, const float n[3]) {
  const Sphere both[2] = {s, o};
  ContactLists lists;
  find_contacts(both, 2, &s, 1, 4, 0, lists);
  return contact_visibility(lists, 0, s.radius, n);
}

TEST(Contact, OneSphereBlocksTheShareOfRaysItMeets) {
  const Sphere s{0, 0, 0, 1, 0};
  double worst = 0;
  // Neighbours of radius 0.5 to 1.5 at 1.05 to 4 of their radius from the point, from straight
  // above to below the horizon: wholly above it the form is exact (cos theta sin^2 alpha), cut
  // by it the approximation stays within 0.03 of the counted share.
  for (double R : {0.5, 1.0, 1.5})
    for (double h : {1.05, 1.5, 2.5, 4.0})
      for (double theta : {0.0, 0.5, 1.0, 1.4, 1.6, 1.9, 2.4}) {
        const double p[3] = {0, 0, 1}, n[3] = {0, 0, 1};
        const double c[3] = {h * R * std::sin(theta), 0, 1 + h * R * std::cos(theta)};
        // Not overlapping the sphere itself (a surface point inside it is never drawn).
        if (c[0] * c[0] + c[1] * c[1] + c[2] * c[2] < (1 + R) * (1 + R) * 0.999) continue;
        const Sphere o{float(c[0]), float(c[1]), float(c[2]), float(R), 0};
        const float nf[3] = {0, 0, 1};
        const double formula = 1 - one_neighbour(s, o, nf);
        const double counted = counted_share(p, n, c, R, 400000, 7);
        const bool above = h * std::cos(theta) >= 1;
        SCOPED_TRACE(testing::Message() << "R " << R << " h " << h << " theta " << theta);
        if (above) {
          const double exact = std::cos(theta) / (h * h);
          EXPECT_NEAR(formula, exact, 2e-5);
          EXPECT_NEAR(counted, exact, 0.004);
        } else {
          EXPECT_NEAR(formula, counted, 0.03);
          worst = std::max(worst, std::abs(formula - counted));
        }
        if (h * std::cos(theta) <= -1) EXPECT_EQ(formula, 0);  // wholly below the horizon
      }
  std::printf("cut by the horizon: the form within %.4f of the counted share\n", worst);
}

TEST(Contact, ATouchingSphereDarkensTheContactAndNotTheFarSide) {
  const Sphere s{0, 0, 0, 1, 0}, o{2, 0, 0, 1, 0};
  const float h = float(M_SQRT1_2);
  const float toward[3] = {1, 0, 0}, away[3] = {-1, 0, 0}, up[3] = {0, 0, 1}, half[3] = {h, 0, h};
  EXPECT_LT(one_neighbour(s, o, toward), 0.01f);  // the neighbour fills the sky there
  EXPECT_EQ(one_neighbour(s, o, away), 1.0f);
  EXPECT_EQ(one_neighbour(s, o, up), 1.0f);  // the neighbour only touches the tangent plane
  // Halfway between: the counted share.
  const double p[3] = {h, 0, h}, n[3] = {h, 0, h}, c[3] = {2, 0, 0};
  const double counted = counted_share(p, n, c, 1, 400000, 3);
  EXPECT_NEAR(1 - one_neighbour(s, o, half), counted, 0.03);
  EXPECT_GT(counted, 0.1);
}

// Spheres of mixed radii in a box, some of them the ones whose neighbours are sought.
std::vector<Sphere> packing(uint32_t seed, size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<Sphere> s(n);
  for (Sphere& p : s) p = {12 * u(rng), 10 * u(rng), 8 * u(rng), 0.3f + 0.5f * u(rng), 0};
  return s;
}

TEST(Contact, NeighboursAreEverySphereWithinReachAndNoOther) {
  const std::vector<Sphere> all = packing(3, 3000);
  std::vector<Sphere> visible(all.begin(), all.begin() + 400);
  const float range = 2;
  ContactLists lists;
  find_contacts(all.data(), all.size(), visible.data(), visible.size(), range, 0, lists);
  ASSERT_EQ(lists.first.size(), visible.size());
  size_t total = 0;
  for (size_t k = 0; k < visible.size(); ++k) {
    const Sphere& s = visible[k];
    size_t inside = 0, near = 0;  // a hair inside the reach, or within a hair of it
    for (size_t j = 0; j < all.size(); ++j) {
      if (j == k) continue;
      const Sphere& o = all[j];
      const double d = std::sqrt(double(o.x - s.x) * (o.x - s.x) + double(o.y - s.y) * (o.y - s.y) +
                                 double(o.z - s.z) * (o.z - s.z));
      const double cut = range * (s.radius + o.radius);
      inside += d < cut * (1 - 1e-4), near += d < cut * (1 + 1e-4);  // float rounding at the edge
    }
    size_t listed = 0;
    ASSERT_EQ((lists.last[k] - lists.first[k]) % kContactLanes, 0u);
    for (uint32_t j = lists.first[k]; j < lists.last[k]; ++j)
      listed += lists.columns(k).weight[j] > 0;
    EXPECT_GE(listed, inside) << "sphere " << k;
    EXPECT_LE(listed, near) << "sphere " << k;
    total += listed;
  }
  EXPECT_GT(total, 10 * visible.size());  // a dense packing: many neighbours each
}

TEST(Contact, TheSameNeighboursGiveTheSameBitsInAnyOrder) {
  std::vector<Sphere> all = packing(5, 4000);
  const std::vector<Sphere> visible(all.begin() + 100, all.begin() + 600);
  ContactLists a, b;
  find_contacts(all.data(), all.size(), visible.data(), visible.size(), 2, 0.8f, a);
  // Shuffled, and as a rank holding part of them with the rest from its neighbours would: the
  // grid's lattice follows the largest radius of every rank's (max_radius), here 0.8.
  std::shuffle(all.begin(), all.end(), std::mt19937(9));
  find_contacts(all.data(), all.size(), visible.data(), visible.size(), 2, 0.8f, b);
  std::mt19937 rng(1);
  std::normal_distribution<float> g;
  for (size_t k = 0; k < visible.size(); ++k) {
    ASSERT_EQ(a.last[k] - a.first[k], b.last[k] - b.first[k]);
    for (int t = 0; t < 8; ++t) {
      float n[3] = {g(rng), g(rng), g(rng)};
      const float l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      for (float& v : n) v /= l;
      const float va = contact_visibility(a, uint32_t(k), visible[k].radius, n);
      const float vb = contact_visibility(b, uint32_t(k), visible[k].radius, n);
      ASSERT_EQ(std::memcmp(&va, &vb, sizeof va), 0) << "sphere " << k;
    }
    for (int x = 0; x < 6; ++x) ASSERT_EQ(a.axes[6 * k + x], b.axes[6 * k + x]);
  }
}

// Spheres so far apart that the cells' count would wrap a 64-bit product, or at infinity: the
// grid takes coarser cells (or none) instead of writing out of bounds or looping for ever.
TEST(Contact, AVastOrInfiniteSceneNeitherWrapsTheGridNorHangs) {
  const Sphere wide[2] = {{0.5f, 0.5f, 0.5f, 0.5f, 0},
                          {4194299.5f, 2097147.5f, 2097147.5f, 0.5f, 0}};
  ContactLists lists;
  find_contacts(wide, 2, wide, 2, 2, 0, lists);
  ASSERT_EQ(lists.first.size(), 2u);
  for (int k = 0; k < 2; ++k) EXPECT_EQ(lists.last[k], lists.first[k]);  // no neighbours
  EXPECT_LE(lists.work.grid.cells(), kContactMaxCells);
  const Sphere far[2] = {{0, 0, 0, 0.5f, 0}, {INFINITY, 0, 0, 0.5f, 0}};
  find_contacts(far, 2, far, 2, 2, 0, lists);
  const float up[3] = {0, 0, 1};
  EXPECT_EQ(contact_visibility(lists, 0, 0.5f, up), 1.0f);
}

}  // namespace
}  // namespace osao
