// The occlusion culler on its own (no GL): against a brute-force depth buffer, its ids are the
// nearest sphere at every pixel centre, it keeps exactly those spheres, and dense data is culled
// by whole cells.
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <tuple>

#include "camera.h"
#include "cpu/occlusion.h"
#include "particles.h"
#include "scenes.h"

namespace osao {
namespace {

// Per pixel centre, the index of the sphere whose front surface is nearest there (double
// precision, the camera's own transform), or -1 for background.
std::vector<long> nearest_spheres(const std::vector<Sphere>& s, const Camera& cam) {
  const int W = cam.width, H = cam.height;
  std::vector<double> depth(size_t(W) * H, std::numeric_limits<double>::infinity());
  std::vector<long> who(size_t(W) * H, -1);
  for (size_t i = 0; i < s.size(); ++i) {
    glm::dvec3 q = cam.to_view({s[i].x, s[i].y, s[i].z});
    const double px = q.x / cam.pixel_size + W / 2, py = q.y / cam.pixel_size + H / 2;
    const double d = -q.z / cam.pixel_size, r = s[i].radius / cam.pixel_size;
    for (int y = std::max(0, int(std::ceil(py - r))); y <= std::min(H - 1, int(py + r)); ++y)
      for (int x = std::max(0, int(std::ceil(px - r))); x <= std::min(W - 1, int(px + r)); ++x) {
        const double e = (x - px) * (x - px) + (y - py) * (y - py);
        if (e > r * r) continue;
        const double front = d - std::sqrt(r * r - e);
        if (front < depth[size_t(y) * W + x])
          depth[size_t(y) * W + x] = front, who[size_t(y) * W + x] = long(i);
      }
  }
  return who;
}

// Sphere s at pixel centre (x, y), in double precision as nearest_spheres: the squared pixel
// distance from its centre, its squared radius, and its front's depth there (if it covers it).
struct Hit {
  double q, r2, front;
};
Hit hit_at(const Sphere& s, const Camera& cam, int x, int y) {
  glm::dvec3 c = cam.to_view({s.x, s.y, s.z});
  const double px = c.x / cam.pixel_size + cam.width / 2,
               py = c.y / cam.pixel_size + cam.height / 2;
  const double r = s.radius / cam.pixel_size, q = (x - px) * (x - px) + (y - py) * (y - py);
  return {q, r * r, -c.z / cam.pixel_size - std::sqrt(std::max(0.0, r * r - q))};
}

// The kept spheres are a subsequence of the input, and at every pixel the culler's id is the
// nearest sphere, but where rounding decides: the pixel centre on a rim (within 1e-4 of the
// squared radius) or at a tie (fronts within 1e-3 pixels).
void expect_exact(const std::vector<Sphere>& s, const Camera& cam, OcclusionCuller& culler,
                  std::vector<Sphere>& kept) {
  culler.cull(s.data(), s.size(), cam, kept);
  std::vector<long> original(kept.size(), -1);  // per kept sphere, its index in s
  size_t j = 0;
  for (size_t i = 0; i < s.size() && j < kept.size(); ++i)
    if (std::memcmp(&s[i], &kept[j], sizeof(Sphere)) == 0) original[j++] = long(i);
  ASSERT_EQ(j, kept.size()) << "kept spheres are not in input order";
  const std::vector<long> nearest = nearest_spheres(s, cam);
  ASSERT_EQ(culler.ids().size(), nearest.size());
  auto on_rim = [&](long i, int x, int y) {
    const Hit h = hit_at(s[size_t(i)], cam, x, y);
    return std::abs(h.q - h.r2) <= 1e-4 * h.r2 + 1e-9;
  };
  int differ = 0, unexplained = 0;
  for (size_t p = 0; p < nearest.size(); ++p) {
    const uint32_t id = culler.ids()[p];
    const long mine = id ? original[id - 1] : -1, want = nearest[p];
    if (mine == want) continue;
    ++differ;
    const int x = int(p % size_t(cam.width)), y = int(p / size_t(cam.width));
    bool explained = (mine >= 0 && on_rim(mine, x, y)) || (want >= 0 && on_rim(want, x, y));
    if (mine >= 0 && want >= 0)
      explained = explained || std::abs(hit_at(s[size_t(mine)], cam, x, y).front -
                                        hit_at(s[size_t(want)], cam, x, y).front) <= 1e-3;
    unexplained += !explained;
  }
  EXPECT_EQ(unexplained, 0) << "pixels whose id is not the nearest sphere, of " << differ
                            << " that differ";
  EXPECT_LE(differ, 1e-4 * double(nearest.size()));
  std::vector<char> shown(kept.size(), 0);
  for (uint32_t id : culler.ids())
    if (id) shown[id - 1] = 1;
  EXPECT_EQ(std::count(shown.begin(), shown.end(), 1), long(kept.size()))
      << "kept spheres that hold no pixel";
}

TEST(Occlusion, DenseBlockIsCulledByCellsAndKeepsEverySphereThatShows) {
  scenes::Scene scene = scenes::fcc_block(200000);
  std::vector<Sphere> s;
  pack_spheres(scene.view(), Appearance{}, s);
  OcclusionCuller culler;
  std::vector<Sphere> kept;
  // Spheres of ~2.5 and ~1.3 pixels (tiles of 8 and of 4 pixels), and a tall narrow picture.
  for (auto [w, h, zoom] :
       {std::tuple{640, 360, 1.7}, std::tuple{640, 360, 0.9}, std::tuple{200, 500, 1.7}}) {
    ViewSettings v;
    v.zoom = zoom;
    const Camera cam = make_camera(v, scene.box, w, h);
    expect_exact(s, cam, culler, kept);
    EXPECT_EQ(culler.grid().tile, zoom < 1 ? 4 : 8);
    EXPECT_LT(kept.size(), s.size() / 5);
    // Most cells are found hidden without a look at their spheres.
    EXPECT_LT(culler.cells_opened(), culler.cells_filled() / 2)
        << culler.cells_opened() << " of " << culler.cells_filled();
  }
}

// What the cells must survive: spheres in random order, radii from a tenth of a pixel to larger
// than a cell (the large spheres' own cells), far outliers in depth (beyond the sampled range:
// the first and last slices), spheres off screen and across the image's edges.
TEST(Occlusion, MixedRadiiRandomOrderAndDepthOutliersKeepEverySphereThatShows) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<Sphere> s;
  for (int i = 0; i < 60000; ++i) {
    float r = u(rng) < 0.002f ? 3.0f + 5 * u(rng) : 0.05f + 0.5f * u(rng);
    s.push_back({-5 + 50 * u(rng), -5 + 30 * u(rng), 20 * u(rng), r, uint32_t(i)});
  }
  for (int i = 0; i < 20; ++i)  // far in front and far behind
    s.push_back({40 * u(rng), 20 * u(rng), u(rng) < 0.5f ? 400.0f : -400.0f, 1, uint32_t(i)});
  std::shuffle(s.begin(), s.end(), rng);
  Box box;
  box.hi = {40, 20, 20};
  OcclusionCuller culler;
  std::vector<Sphere> kept;
  for (auto [theta, phi] : {std::pair{60.0, 30.0}, std::pair{0.0, 0.0}, std::pair{100.0, -60.0}}) {
    ViewSettings v;
    v.theta = theta, v.phi = phi, v.zoom = 1.3;
    expect_exact(s, make_camera(v, box, 480, 270), culler, kept);
    EXPECT_LT(kept.size(), s.size() / 2);
  }
  // Pictures narrower than the culler's lanes of pixels (8), and one just as wide.
  for (int w : {1, 5, 8}) {
    ViewSettings v;
    v.theta = 60, v.phi = 30, v.zoom = 1.3;
    expect_exact(s, make_camera(v, box, w, 270), culler, kept);
  }
}

// One culler from frame to frame, as the renderer keeps it: it clears only what spheres can
// reach, so no id of an earlier frame may survive where the spheres have gone.
TEST(Occlusion, ReusedCullerLeavesNothingOfEarlierFrames) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0, 1);
  auto cluster = [&](float x0, float y0, float size, int n) {
    std::vector<Sphere> s;
    for (int i = 0; i < n; ++i)
      s.push_back({x0 + size * u(rng), y0 + size * u(rng), 20 * u(rng), 0.3f, uint32_t(i)});
    return s;
  };
  Box box;
  box.hi = {40, 20, 20};
  ViewSettings v;
  v.theta = 0, v.phi = 0;
  const Camera cam = make_camera(v, box, 320, 180);
  OcclusionCuller culler;
  std::vector<Sphere> kept;
  for (const std::vector<Sphere>& s :
       {cluster(-5, -5, 50, 20000), cluster(30, 12, 6, 2000), cluster(0, 0, 4, 500),
        std::vector<Sphere>{{1000, 1000, 1000, 1, 0}}, cluster(2, 10, 30, 8000)})
    expect_exact(s, cam, culler, kept);
}

TEST(Occlusion, NothingOnScreenKeepsNothing) {
  std::vector<Sphere> s = {{1000, 1000, 1000, 1, 0}};
  Box box;
  box.hi = {1, 1, 1};
  OcclusionCuller culler;
  std::vector<Sphere> kept(3);
  culler.cull(s.data(), s.size(), make_camera(ViewSettings{}, box, 64, 64), kept);
  EXPECT_TRUE(kept.empty());
  culler.cull(nullptr, 0, make_camera(ViewSettings{}, box, 64, 64), kept);
  EXPECT_TRUE(kept.empty());
}

// The culler's buffers: from 1 MiB on, mappings of their own that start on a 2 MiB boundary
// (so that all of them can be on huge pages), every byte usable, given back whole; smaller ones
// as any allocation. Vectors on them grow and shrink as any vector.
TEST(HugePages, LargeBuffersStartOnAHugePageAndHoldWhatIsWritten) {
  for (size_t bytes : {size_t(64), size_t(256) << 10, size_t(1) << 20, (size_t(2) << 20) - 4,
                       size_t(5) << 20, size_t(37) << 20}) {
    auto* p = static_cast<unsigned char*>(allocate_on_huge_pages(bytes));
    ASSERT_NE(p, nullptr);
    if (bytes >= (size_t(1) << 20)) EXPECT_EQ(uintptr_t(p) % (size_t(2) << 20), 0u) << bytes;
    for (size_t i = 0; i < bytes; i += 4093) p[i] = uint8_t(i);
    p[bytes - 1] = 7;
    for (size_t i = 0; i < bytes; i += 4093) ASSERT_EQ(p[i], uint8_t(i)) << bytes;
    EXPECT_EQ(p[bytes - 1], 7);
    free_on_huge_pages(p, bytes);
    if (bytes < (size_t(1) << 20)) continue;
    // Given back: its first and last pages are no longer mapped.
    const size_t page = size_t(sysconf(_SC_PAGESIZE));
    for (size_t at : {size_t(0), (bytes - 1) / page * page}) {
      unsigned char resident;
      EXPECT_EQ(mincore(p + at, page, &resident), -1) << bytes << " at " << at;
      EXPECT_EQ(errno, ENOMEM);
    }
  }
  HugePageVector<uint32_t> v;
  for (uint32_t i = 0; i < 3000000; ++i) v.push_back(i);  // through many reallocations
  EXPECT_EQ(v[2999999], 2999999u);
  EXPECT_EQ(uintptr_t(v.data()) % (size_t(2) << 20), 0u);
  v.resize(10);
  v.shrink_to_fit();
  EXPECT_EQ(v.back(), 9u);
}

}  // namespace
}  // namespace osao
