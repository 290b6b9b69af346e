#include "cpu/shading.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <omp.h>

#include "cpu/lanes.h"
#include "huge_pages.h"
#include "threads.h"

namespace osao {

namespace {

constexpr int kBlock = 64;  // pixels of a row that go through the lanes together

// What the row loops read, per frame.
struct Frame {
  float view[2][4];                   // world to view space: the rows of x and y
  float to_world[3][3];               // view to world directions, rows
  float pixel_size, pixel_offset[2];  // pixel x's centre at (x + 0.5) size + offset (view)
  float distance;                     // the culler's front f lies f pixel_size + distance away
  uint32_t background;
};

// The pixels of one block: their spheres, the surface there, the factors.
struct Block {
  float center[3][kBlock], radius[kBlock];
  uint32_t color[kBlock], plus[kBlock], minus[kBlock], hit[kBlock];
  uint32_t sphere[kBlock];  // the index of the pixel's sphere
  float n[3][kBlock];       // view-space unit normal at the hit
  float world[3][kBlock];   // the same in the world, normalized
  float ambient[kBlock], near[kBlock];
  uint32_t rgba[kBlock];
  float px[kBlock], py[kBlock];  // the pixel centres, view space
};

// The conversions go through int: AVX2 has no unsigned ones.
// max(0, v) first: a NaN (a pixel whose sphere has no radius) comes out 0, not undefined.
uint32_t unorm8(float v) {
  return uint32_t(int(std::min(std::max(0.0f, v), 1.0f) * 255 + 0.5f));
}
float byte_of(uint32_t word, int k) {
  return float(int((word >> (8 * k)) & 0xff)) * (1 / 255.0f);
}

// The view-space centre of window pixel (x, gy), as impostor.glsl's pixel_ray.
inline float pixel_x(const Frame& f, int x) {
  return (float(x) + 0.5f) * f.pixel_size + f.pixel_offset[0];
}
inline float pixel_y(const Frame& f, int gy) {
  return (float(gy) + 0.5f) * f.pixel_size + f.pixel_offset[1];
}

// shade.frag's hit and normals for an orthographic ray through each lane's pixel centre (px,
// py): impostor.glsl's sphere_hit with the discriminant clamped, as the shading pass has it.
OSAO_LANES void surface(const Frame& f, int m, Block& b) {
  for (int i = 0; i < m; ++i) {
    const float cx = b.center[0][i], cy = b.center[1][i], cz = b.center[2][i];
    const float vx = f.view[0][0] * cx + f.view[0][1] * cy + f.view[0][2] * cz + f.view[0][3];
    const float vy = f.view[1][0] * cx + f.view[1][1] * cy + f.view[1][2] * cz + f.view[1][3];
    const float r = b.radius[i], dx = b.px[i] - vx, dy = b.py[i] - vy;
    const float h = std::max(r * r - dx * dx - dy * dy, 0.0f);
    const float inv = r > 0 ? 1 / r : 0.0f;
    const float nx = dx * inv, ny = dy * inv, nz = std::sqrt(h) * inv;
    b.n[0][i] = nx, b.n[1][i] = ny, b.n[2][i] = nz;
    float w[3];
    for (int a = 0; a < 3; ++a)
      w[a] = f.to_world[a][0] * nx + f.to_world[a][1] * ny + f.to_world[a][2] * nz;
    const float len = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    const float inv_len = 1 / std::max(len, 1e-30f);
    for (int a = 0; a < 3; ++a) b.world[a][i] = w[a] * inv_len;
  }
}

// shade.frag's axis_ambient: the six factors weighted by the squared world normal on the side
// it points to.
OSAO_LANES void axis_ambient(int m, Block& b) {
  for (int i = 0; i < m; ++i) {
    float occluded = 0, sum = 0;
    for (int a = 0; a < 3; ++a) {
      const float n = b.world[a][i], w = n * n;
      const uint32_t plus = b.plus[i], minus = b.minus[i];  // both read: a select, no branch
      const uint32_t word = n >= 0 ? plus : minus;
      occluded += w * (1 - byte_of(word, a));
      sum += w;
    }
    b.ambient[i] = 1 - std::min(std::max(occluded / std::max(sum, 1e-30f), 0.0f), 1.0f);
  }
}

// lighting.glsl's local_lighting times the factor (or shade.frag's other two modes), packed
// as the framebuffer holds it; background where no sphere is.
OSAO_LANES void light(const Lights& L, ShadeMode mode, uint32_t background, int m, Block& b) {
  const float exponent = 16 * L.shiny;
  for (int i = 0; i < m; ++i) {
    const float nx = b.n[0][i], ny = b.n[1][i], nz = b.n[2][i];
    auto lit = [&](const float* d) { return std::max(nx * d[0] + ny * d[1] + nz * d[2], 0.0f); };
    const float key = lit(L.key), fill = lit(L.fill), back = lit(L.back);
    const float facing = std::max(lit(L.key_half), 1e-30f);
    // No choice for `shiny 0` or a pixel facing away: both come out as (next to) 0, and the
    // loop keeps to selects, which the lanes need.
    const float highlight = exp2_lanes(exponent * log2_lanes(facing)) * L.shiny;
    const float specular = highlight * L.strength[0];
    const float diffuse = L.strength[0] * key + L.strength[1] * fill + L.strength[2] * back;
    const float ambient = b.ambient[i], light = std::min(L.ao_gain * ambient, 1.0f);
    uint32_t rgba = 0xff000000u;
    for (int c = 0; c < 3; ++c) {
      const float base = byte_of(b.color[i], c);
      const float v = mode == ShadeMode::lit     ? (base * diffuse + specular) * light
                      : mode == ShadeMode::color ? base * light
                                                 : ambient;
      rgba |= unorm8(v) << (8 * c);
    }
    b.rgba[i] = b.hit[i] ? rgba : background;
  }
}

// The contact term (cpu/contact.h) into the ambient factors: times each pixel's visibility,
// over the share of it the cones saw already (kContactShare).
OSAO_LANES void contact(const ContactLists& lists, float strength, int m, Block& b) {
  for (int i = 0; i < m; ++i) {
    if (!b.hit[i]) continue;
    const float n[3] = {b.world[0][i], b.world[1][i], b.world[2][i]};
    b.near[i] = contact_visibility(lists, b.sphere[i], b.radius[i], n);
  }
  // The axis terms gathered first, on their own: with the gather in it GCC left the loop below
  // (two logarithms and a power per pixel) scalar.
  float axis[3][kBlock];
  for (int i = 0; i < m; ++i) {
    const float* axes = lists.axes.data() + 6 * size_t(b.sphere[i]);  // 0 where none is hit
    for (int a = 0; a < 3; ++a) axis[a][i] = b.world[a][i] >= 0 ? axes[a] : axes[a + 3];
  }
  for (int i = 0; i < m; ++i) {
    float seen = 0, sum = 0;
    for (int a = 0; a < 3; ++a) {
      const float n = b.world[a][i], w = n * n;
      seen += w * axis[a][i];
      sum += w;
    }
    seen = std::max(seen / std::max(sum, 1e-30f), 1e-6f);
    const float v = std::max(b.near[i], 1e-6f);
    const float factor = exp2_lanes(strength * (log2_lanes(v) - kContactShare * log2_lanes(seen)));
    const float lit = std::min(b.ambient[i] * factor, 1.0f);
    b.ambient[i] = b.hit[i] ? lit : b.ambient[i];
  }
}

// The surface, ambient factor and lit colour of a block whose spheres (and, with `factors`,
// their six factors) are filled in; `volume`: vertex_cones' near sample, where ao.cone_near > 0,
// unless `contacts` gives the contact term in its place.
void lit_surface(const Frame& f, const RenderStyle& style, const Lights& L, bool factors,
                 const DensityVolume* volume, const AoParams& ao, const ContactLists* contacts,
                 float contact_strength, int m, Block& b) {
  surface(f, m, b);
  if (factors) {
    axis_ambient(m, b);
    if (contacts) {
      contact(*contacts, contact_strength, m, b);
    } else if (volume && ao.cone_near > 0) {
      const SurfacePoints at{
          {b.center[0], b.center[1], b.center[2]}, b.radius, {b.world[0], b.world[1], b.world[2]}};
      near_visibility(*volume, ao, at, size_t(m), b.near);
      for (int i = 0; i < m; ++i) b.ambient[i] *= b.near[i];
    }
  } else {
    std::fill_n(b.ambient, m, 1.0f);
  }
  light(L, style.shade, f.background, m, b);
}

// One block of row gy from x0: m pixels.
void shade_block(const ShadingInput& in, const Frame& f, const RenderStyle& style, const Lights& L,
                 int W, int x0, int gy, int m, Block& b) {
  const uint32_t* ids = in.ids + size_t(gy) * W + x0;
  bool any = false;
  for (int i = 0; i < m; ++i) {
    const uint32_t id = ids[i];
    const uint32_t k = id ? id - 1 : 0;
    const Sphere& s = in.spheres[k];
    b.hit[i] = id != 0, any |= id != 0, b.sphere[i] = k;
    b.center[0][i] = s.x, b.center[1][i] = s.y, b.center[2][i] = s.z, b.radius[i] = s.radius;
    b.color[i] = s.rgba;
    if (in.sphere_ambient)
      b.plus[i] = in.sphere_ambient[2 * k], b.minus[i] = in.sphere_ambient[2 * k + 1];
  }
  if (!any) {
    std::fill_n(b.rgba, m, f.background);
    return;
  }
  for (int i = 0; i < m; ++i) b.px[i] = pixel_x(f, x0 + i), b.py[i] = pixel_y(f, gy);
  lit_surface(f, style, L, in.sphere_ambient != nullptr, in.volume, in.ao, in.contacts,
              in.contact_strength, m, b);
}

// The view-space frame of shade_on_cpu and transparent_on_cpu.
Frame frame_of(const Camera& camera, const RenderStyle& style) {
  const int W = camera.width, H = camera.height;
  Frame f;
  const glm::mat4 view = camera.view_matrix(), to_world = glm::inverse(view);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 4; ++c) f.view[r][c] = view[c][r];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) f.to_world[r][c] = to_world[c][r];
  // As the GL programs' ray uniforms (ray_uniforms, render/gl_programs.cpp): window position x +
  // 0.5 at pixel x's centre.
  f.pixel_offset[0] = -float((W / 2 + 0.5) * camera.pixel_size);
  f.pixel_offset[1] = -float((H / 2 + 0.5) * camera.pixel_size);
  f.pixel_size = float(camera.pixel_size);
  f.distance = float(camera.distance);
  f.background = pack_rgba(style.background[0], style.background[1], style.background[2]);
  return f;
}

// A transparent sphere's fragments, gathered into a block's lanes (its pixels in front of the
// opaque picture, of any of its rows) and shaded together: a sphere a few pixels wide fills a
// block from several rows.
struct Fragments {
  int n = 0;
  float distance[kBlock];
  size_t at[kBlock];  // the pixel, in the sums' planes
};

// The gathered fragments of sphere k shaded and added into the sums' planes, weighed by the
// pixels' depths.
void add_fragments(const TransparentInput& in, const Frame& f, const RenderStyle& style,
                   const Lights& L, size_t k, const Fragments& g, uint32_t* const planes[],
                   size_t plane, Block& b) {
  const Sphere& s = in.spheres[k];
  const int m = g.n;
  for (int i = 0; i < m; ++i) {
    b.hit[i] = 1, b.sphere[i] = uint32_t(k);
    b.center[0][i] = s.x, b.center[1][i] = s.y, b.center[2][i] = s.z, b.radius[i] = s.radius;
    b.color[i] = s.rgba;
    if (in.sphere_ambient)
      b.plus[i] = in.sphere_ambient[2 * k], b.minus[i] = in.sphere_ambient[2 * k + 1];
  }
  lit_surface(f, style, L, in.sphere_ambient != nullptr, in.volume, in.ao, in.contacts,
              in.contact_strength, m, b);
  const float alpha = byte_of(s.rgba, 3);
  const uint32_t own = optical_depth(alpha);
  const uint32_t* d = in.depths;
  for (int i = 0; i < m; ++i) {
    const size_t at = g.at[i];
    const float bins =
        span_bins(g.distance[i], from_ordered_bits(d[at]), from_ordered_bits(d[plane + at]));
    const uint32_t q = fragment_weight(alpha, own, bins, d + 2 * plane + at, plane);
    for (int c = 0; c < 3; ++c) planes[c][at] += q * ((b.rgba[i] >> (8 * c)) & 0xff);
    planes[3][at] += q;
    planes[4][at] += own;
  }
}

// The gathered fragments of sphere k taken into the depths' planes, as the SPAN and LAYERS
// programs do.
void take_depths(const TransparentInput& in, DepthsPass pass, size_t k, const Fragments& g,
                 uint32_t* planes, size_t plane) {
  const uint32_t own = optical_depth(byte_of(in.spheres[k].rgba, 3));
  for (int i = 0; i < g.n; ++i) {
    const size_t at = g.at[i];
    if (pass == DepthsPass::span) {
      const uint32_t bits = ordered_bits(g.distance[i]);
      planes[at] = std::min(planes[at], bits);
      planes[plane + at] = std::max(planes[plane + at], bits);
    } else {
      const int b = bin_at(span_bins(g.distance[i], from_ordered_bits(planes[at]),
                                     from_ordered_bits(planes[plane + at])));
      planes[(2 + b) * plane + at] += own;
    }
  }
}

// Each sphere's fragments in front of the opaque picture, gathered a block at a time and handed
// to flush(k, fragments, block) on the thread whose band of rows they are in (no pixel is
// shared): the same fragments for both passes.
template <typename Flush>
void each_fragment(const TransparentInput& in, const Camera& camera, const Frame& f,
                   const Flush& flush) {
  const int W = camera.width, H = camera.height;
  const glm::mat4 view = camera.view_matrix();
  // The farthest opaque depth of each tile of kTile x kTile pixels (GL's rows): a sphere whose
  // nearest point lies beyond it over every tile it reaches shows nowhere, and is skipped whole.
  constexpr int kTile = 16;
  const int TW = (W + kTile - 1) / kTile, TH = (H + kTile - 1) / kTile;
  std::vector<float> tile_far(size_t(TW) * TH, -std::numeric_limits<float>::infinity());
  for (int gy = 0; gy < H; ++gy) {
    const float* behind = in.opaque_depth + size_t(H - 1 - gy) * W;
    float* row = tile_far.data() + size_t(gy / kTile) * TW;
    for (int x = 0; x < W; ++x) row[x / kTile] = std::max(row[x / kTile], behind[x]);
  }
  // Each sphere's rows and columns (GL's), and its view-space depth, once; empty when hidden.
  struct Extent {
    int x0, x1, y0, y1;
    float x, y, z;  // the centre, view space
  };
  std::vector<Extent> extents(in.count);
  for (size_t k = 0; k < in.count; ++k) {
    const Sphere& s = in.spheres[k];
    const glm::vec4 v = view * glm::vec4(s.x, s.y, s.z, 1.0f);
    const float reach = s.radius / f.pixel_size;
    const float cx = (v.x - f.pixel_offset[0]) / f.pixel_size - 0.5f;
    const float cy = (v.y - f.pixel_offset[1]) / f.pixel_size - 0.5f;
    Extent& e = extents[k];
    e = {int(std::max(0.0f, std::ceil(cx - reach))),
         int(std::min(float(W), std::floor(cx + reach) + 1)),
         int(std::max(0.0f, std::ceil(cy - reach))),
         int(std::min(float(H), std::floor(cy + reach) + 1)),
         v.x,
         v.y,
         v.z};
    // Its nearest distance, a hair nearer (no fragment's rounding may come nearer than it).
    const float nearest = -(v.z + s.radius) - 1e-4f * (std::abs(v.z) + s.radius);
    bool shows = false;
    for (int ty = e.y0 / kTile; !shows && ty <= (e.y1 - 1) / kTile && e.y0 < e.y1; ++ty)
      for (int tx = e.x0 / kTile; tx <= (e.x1 - 1) / kTile && e.x0 < e.x1; ++tx)
        if (nearest < tile_far[size_t(ty) * TW + tx]) {
          shows = true;
          break;
        }
    if (!shows) e.x1 = e.x0;
  }
  // Threads take interleaved bands of kBand rows (no sum is shared; a cluster of see-through
  // spheres in one part of the picture still keeps every thread busy).
  constexpr int kBand = 8;
#pragma omp parallel num_threads(thread_budget())
  {
    Block b;
    Fragments g;
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    for (size_t k = 0; k < in.count; ++k) {
      const Extent& e = extents[k];
      if (e.x0 >= e.x1) continue;
      const Sphere& s = in.spheres[k];
      const float r2 = s.radius * s.radius;
      for (int gy = e.y0; gy < e.y1; ++gy) {
        if ((gy / kBand) % team != t) continue;
        const float dy = pixel_y(f, gy) - e.y;
        const float* behind = in.opaque_depth + size_t(H - 1 - gy) * W;
        for (int x = e.x0; x < e.x1; ++x) {
          const float dx = pixel_x(f, x) - e.x, h = r2 - dx * dx - dy * dy;
          const float distance = -(e.z + std::sqrt(std::max(h, 0.0f)));
          if (!(h >= 0 && distance < behind[x])) continue;
          b.px[g.n] = pixel_x(f, x), b.py[g.n] = pixel_y(f, gy);
          g.distance[g.n] = distance, g.at[g.n] = size_t(gy) * W + x;
          if (++g.n == kBlock) flush(k, g, b), g.n = 0;
        }
      }
      if (g.n) flush(k, g, b), g.n = 0;
    }
  }
}

}  // namespace

void transparent_depths_on_cpu(const TransparentInput& in, const Camera& camera, DepthsPass pass,
                               TransparentDepths& depths) {
  const Frame f = frame_of(camera, RenderStyle{});
  const size_t plane = depths.pixels();
  each_fragment(in, camera, f, [&](size_t k, const Fragments& g, Block&) {
    take_depths(in, pass, k, g, depths.planes.data(), plane);
  });
}

void transparent_on_cpu(const TransparentInput& in, const Camera& camera, const RenderStyle& style,
                        const Lights& lights, TransparentSums& sums) {
  const Frame f = frame_of(camera, style);
  const size_t plane = sums.pixels();
  uint32_t* planes[TransparentSums::kPlanes];
  for (int p = 0; p < TransparentSums::kPlanes; ++p) planes[p] = sums.planes.data() + p * plane;
  each_fragment(in, camera, f, [&](size_t k, Fragments& g, Block& b) {
    add_fragments(in, f, style, lights, k, g, planes, plane, b);
  });
}

void shade_on_cpu(const ShadingInput& in, const Camera& camera, const RenderStyle& style,
                  const Lights& lights, FrameImage& out) {
  const int W = camera.width, H = camera.height;
  const Frame f = frame_of(camera, style);
  out.width = W, out.height = H;
  const size_t pixels = size_t(W) * H;
  resize_on_huge_pages(out.rgba, 4 * pixels);
  resize_on_huge_pages(out.depth, style.read_depth ? pixels : 0);
  resize_on_huge_pages(out.ambient, style.read_ambient ? pixels : 0);
  const float inf = std::numeric_limits<float>::infinity();
  const float no_sphere = std::numeric_limits<float>::quiet_NaN();
#pragma omp parallel num_threads(thread_budget())
  {
    Block b;
#pragma omp for schedule(static)
    for (int row = 0; row < H; ++row) {
      const int gy = H - 1 - row;  // GL's rows run bottom up
      uint8_t* rgba = out.rgba.data() + size_t(row) * W * 4;
      float* depth = style.read_depth ? out.depth.data() + size_t(row) * W : nullptr;
      float* ambient = style.read_ambient ? out.ambient.data() + size_t(row) * W : nullptr;
      const bool inside = gy >= in.y && gy < in.y + in.height;
      const int x_lo = inside ? in.x : W, x_hi = inside ? in.x + in.width : W;
      for (int x = 0; x < W;) {
        const bool shaded = x >= x_lo && x < x_hi;
        const int m = std::min(kBlock, (shaded ? x_hi : x < x_lo ? x_lo : W) - x);
        if (shaded) {
          shade_block(in, f, style, lights, W, x, gy, m, b);
        } else {
          std::fill_n(b.rgba, m, f.background);
        }
        std::memcpy(rgba + size_t(x) * 4, b.rgba, size_t(m) * 4);
        const size_t at = size_t(gy) * W + x;
        const uint32_t* ids = in.ids + at;
        if (depth)
          for (int i = 0; i < m; ++i)
            depth[x + i] = shaded && ids[i] ? in.front[at + i] * f.pixel_size + f.distance : inf;
        if (ambient)
          for (int i = 0; i < m; ++i) ambient[x + i] = shaded && ids[i] ? b.ambient[i] : no_sphere;
        x += m;
      }
    }
  }
}

}  // namespace osao
