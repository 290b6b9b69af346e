// Checks a top view (x right, y up) of a 2-D LAMMPS ellipsoid run against the dump of the same
// step: every particle is a blob of the picture, and each elongated one lies where its atom is,
// along its body x axis and with its aspect ratio.
//   ellipsoid_check IMAGE DUMP
// DUMP: `dump custom` of id type x y z and compute property/atom shapex shapey shapez quatw
// quati quatj quatk. The picture's scale and offset are fitted to the particles' extent, so the
// check does not depend on the framing; particles must not touch (a dilute step).
#include "image_compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Atom {
  double x, y, shape[3], q[4];
};

struct Blob {
  double x = 0, y = 0, xx = 0, xy = 0, yy = 0;  // centroid (pixels, y up), second moments
  long n = 0;
  double angle() const { return 0.5 * std::atan2(2 * xy, xx - yy) * 180 / M_PI; }
  double aspect() const {
    const double mean = 0.5 * (xx + yy), d = std::sqrt(0.25 * (xx - yy) * (xx - yy) + xy * xy);
    return std::sqrt((mean + d) / std::max(mean - d, 1e-9));
  }
};

bool read_dump(const char* path, std::vector<Atom>& atoms) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("ITEM: ATOMS", 0) == 0) break;
  while (std::getline(in, line)) {
    if (line.rfind("ITEM:", 0) == 0) break;  // the first snapshot only
    std::istringstream f(line);
    double id, type, z;
    Atom a;
    if (!(f >> id >> type >> a.x >> a.y >> z >> a.shape[0] >> a.shape[1] >> a.shape[2] >> a.q[0] >>
          a.q[1] >> a.q[2] >> a.q[3]))
      return false;
    atoms.push_back(a);
  }
  return !atoms.empty();
}

// Connected non-background pixels (4-neighbours), rows counted from the bottom.
std::vector<Blob> blobs_of(const std::vector<unsigned char>& px, int w, int h) {
  std::vector<int> label(size_t(w) * h, -1);
  std::vector<Blob> blobs;
  std::vector<size_t> stack;
  auto lit = [&](size_t i) { return px[3 * i] > 20 || px[3 * i + 1] > 20 || px[3 * i + 2] > 20; };
  for (size_t start = 0; start < label.size(); ++start) {
    if (label[start] >= 0 || !lit(start)) continue;
    Blob b;
    std::vector<std::pair<double, double>> points;
    stack.assign(1, start);
    label[start] = int(blobs.size());
    while (!stack.empty()) {
      const size_t i = stack.back();
      stack.pop_back();
      const int x = int(i % w), row = int(i / w);
      points.push_back({x, h - 1 - row});
      const int nx[4] = {x - 1, x + 1, x, x}, nr[4] = {row, row, row - 1, row + 1};
      for (int k = 0; k < 4; ++k) {
        if (nx[k] < 0 || nx[k] >= w || nr[k] < 0 || nr[k] >= h) continue;
        const size_t j = size_t(nr[k]) * w + nx[k];
        if (label[j] < 0 && lit(j)) label[j] = int(blobs.size()), stack.push_back(j);
      }
    }
    for (auto [x, y] : points) b.x += x, b.y += y;
    b.n = long(points.size());
    b.x /= b.n, b.y /= b.n;
    for (auto [x, y] : points)
      b.xx += (x - b.x) * (x - b.x), b.xy += (x - b.x) * (y - b.y), b.yy += (y - b.y) * (y - b.y);
    blobs.push_back(b);
  }
  return blobs;
}

double angle_difference(double a, double b) {
  double d = std::fmod(std::abs(a - b), 180.0);
  return std::min(d, 180 - d);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: ellipsoid_check IMAGE DUMP\n");
    return 2;
  }
  osao::test::Picture picture = osao::test::read_rgb(argv[1]);
  std::vector<Atom> atoms;
  if (picture.width == 0 || !read_dump(argv[2], atoms)) {
    std::fprintf(stderr, "ellipsoid_check: cannot read %s (a PNG file) or %s\n", argv[1], argv[2]);
    return 1;
  }
  const int w = picture.width, h = picture.height;
  const std::vector<unsigned char>& px = picture.data;
  std::vector<Blob> blobs = blobs_of(px, w, h);
  if (blobs.size() != atoms.size()) {
    std::fprintf(stderr, "%zu blobs in %s for %zu atoms: is every atom in view, none touching?\n",
                 blobs.size(), argv[1], atoms.size());
    return 1;
  }
  // Pixels = world * scale + offset per axis, from the extents of the centres.
  double lo[2][2] = {{1e300, 1e300}, {1e300, 1e300}},
         hi[2][2] = {{-1e300, -1e300}, {-1e300, -1e300}};
  for (const Atom& a : atoms)
    lo[0][0] = std::min(lo[0][0], a.x), hi[0][0] = std::max(hi[0][0], a.x),
    lo[0][1] = std::min(lo[0][1], a.y), hi[0][1] = std::max(hi[0][1], a.y);
  for (const Blob& b : blobs)
    lo[1][0] = std::min(lo[1][0], b.x), hi[1][0] = std::max(hi[1][0], b.x),
    lo[1][1] = std::min(lo[1][1], b.y), hi[1][1] = std::max(hi[1][1], b.y);
  double scale[2], offset[2];
  for (int k = 0; k < 2; ++k) {
    scale[k] = (hi[1][k] - lo[1][k]) / (hi[0][k] - lo[0][k]);
    offset[k] = lo[1][k] - lo[0][k] * scale[k];
  }
  int elongated = 0, bad = 0;
  for (const Atom& a : atoms) {
    const double px_x = a.x * scale[0] + offset[0], px_y = a.y * scale[1] + offset[1];
    const Blob* near = &blobs[0];
    for (const Blob& b : blobs)
      if (std::hypot(b.x - px_x, b.y - px_y) < std::hypot(near->x - px_x, near->y - px_y))
        near = &b;
    const bool off = std::hypot(near->x - px_x, near->y - px_y) > 1.5;
    // Judged: ellipsoids whose body x axis is the long one, twice the others at least.
    if (!(a.shape[0] >= 2 * std::max(a.shape[1], a.shape[2]))) {
      bad += off;
      continue;
    }
    ++elongated;
    // The body x axis in the world (the first column of quat_to_mat), in the plane.
    const double *q = a.q, ax = 1 - 2 * (q[2] * q[2] + q[3] * q[3]),
                 ay = 2 * (q[1] * q[2] + q[0] * q[3]);
    const double expected = std::atan2(ay * scale[1], ax * scale[0]) * 180 / M_PI;
    const double ratio = a.shape[0] / a.shape[1];
    // Moments of a pixelated ellipse of ~10 x 30 pixels: a few degrees, ~15 % in aspect.
    const bool wrong = off || angle_difference(near->angle(), expected) > 5 ||
                       std::abs(near->aspect() / ratio - 1) > 0.2;
    if (wrong)
      std::fprintf(stderr,
                   "atom at %g %g: blob at %.1f %.1f (expected %.1f %.1f), angle %.1f "
                   "(expected %.1f), aspect %.2f (expected %.2f)\n",
                   a.x, a.y, near->x, near->y, px_x, px_y, near->angle(), expected, near->aspect(),
                   ratio);
    bad += wrong;
  }
  std::printf("%s: %zu atoms, %d elongated, %d wrong\n", argv[1], atoms.size(), elongated, bad);
  return bad || elongated == 0 ? 1 : 0;
}
