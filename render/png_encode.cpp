#include "png_encode.h"

#include <libdeflate.h>

#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

namespace osao {

namespace {

void put_u32(std::vector<unsigned char>& out, uint32_t v) {
  const unsigned char b[4] = {uint8_t(v >> 24), uint8_t(v >> 16), uint8_t(v >> 8), uint8_t(v)};
  out.insert(out.end(), b, b + 4);
}

// Appends a chunk: length, type, data, CRC of type and data.
void put_chunk(std::vector<unsigned char>& out, const char* type, const void* data, size_t size) {
  put_u32(out, uint32_t(size));
  const size_t at = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), static_cast<const unsigned char*>(data),
             static_cast<const unsigned char*>(data) + size);
  put_u32(out, uint32_t(libdeflate_crc32(0, &out[at], size + 4)));
}

uint8_t paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return uint8_t(pa <= pb && pa <= pc ? a : pb <= pc ? b : c);
}

// One row: its filter byte, then the RGB bytes filtered against the row above (`above` is the
// previous row's unfiltered RGB, or zeros for the first row).
void filter_row(const uint8_t* rgba, int width, const uint8_t* above, PngFilter filter,
                uint8_t* rgb, uint8_t* out) {
  for (int x = 0; x < width; ++x) std::memcpy(&rgb[3 * x], &rgba[4 * x], 3);
  const int n = 3 * width;
  out[0] = uint8_t(filter);
  uint8_t* f = out + 1;
  switch (filter) {
    case PngFilter::none:
      std::memcpy(f, rgb, n);
      break;
    case PngFilter::sub:
      for (int i = 0; i < 3 && i < n; ++i) f[i] = rgb[i];
      for (int i = 3; i < n; ++i) f[i] = uint8_t(rgb[i] - rgb[i - 3]);
      break;
    case PngFilter::up:
      for (int i = 0; i < n; ++i) f[i] = uint8_t(rgb[i] - above[i]);
      break;
    case PngFilter::paeth:
      for (int i = 0; i < 3 && i < n; ++i) f[i] = uint8_t(rgb[i] - paeth(0, above[i], 0));
      for (int i = 3; i < n; ++i)
        f[i] = uint8_t(rgb[i] - paeth(rgb[i - 3], above[i], above[i - 3]));
      break;
  }
}

struct CompressorFree {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

// One compressor per level and thread, kept: allocating one costs more than a small frame.
libdeflate_compressor* compressor(int level) {
  thread_local std::unique_ptr<libdeflate_compressor, CompressorFree> kept[13];
  if (!kept[level]) kept[level].reset(libdeflate_alloc_compressor(level));
  if (!kept[level]) throw std::runtime_error("PNG encoding: out of memory for the compressor");
  return kept[level].get();
}

}  // namespace

void encode_png_rgb(const uint8_t* rgba, int width, int height, const PngOptions& options,
                    std::vector<unsigned char>& png) {
  if (options.level < 0 || options.level > 12)
    throw std::runtime_error("PNG encoding: compression level " + std::to_string(options.level) +
                             " is out of range (0 to 12)");
  const size_t stride = 1 + size_t(width) * 3;
  // Kept between frames, as the output: no page faults on every frame.
  thread_local std::vector<uint8_t> filtered, rows;
  filtered.resize(stride * height);
  rows.assign(size_t(width) * 3 * 2, 0);
  for (int y = 0; y < height; ++y) {
    uint8_t* rgb = &rows[size_t(y % 2) * width * 3];
    const uint8_t* above = &rows[size_t((y + 1) % 2) * width * 3];
    filter_row(rgba + size_t(y) * width * 4, width, above, options.filter, rgb,
               &filtered[stride * y]);
  }

  libdeflate_compressor* c = compressor(options.level);
  const size_t bound = libdeflate_zlib_compress_bound(c, filtered.size());
  static const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  png.assign(signature, signature + 8);
  unsigned char ihdr[13];
  const uint32_t wh[2] = {uint32_t(width), uint32_t(height)};
  for (int k = 0; k < 2; ++k)
    for (int b = 0; b < 4; ++b) ihdr[4 * k + b] = uint8_t(wh[k] >> (24 - 8 * b));
  const unsigned char rest[5] = {8, 2, 0, 0, 0};  // 8 bits, RGB, deflate, adaptive, no interlace
  std::memcpy(ihdr + 8, rest, 5);
  put_chunk(png, "IHDR", ihdr, 13);
  static const char software[] = "Software\0osao";
  put_chunk(png, "tEXt", software, sizeof(software) - 1);
  // IDAT written in place: length, type, the zlib stream, then its CRC.
  const size_t at = png.size();
  png.resize(at + 8 + bound);
  std::memcpy(&png[at + 4], "IDAT", 4);
  const size_t z =
      libdeflate_zlib_compress(c, filtered.data(), filtered.size(), &png[at + 8], bound);
  if (z == 0) throw std::runtime_error("PNG encoding: libdeflate could not compress the frame");
  png.resize(at + 8 + z);
  for (int b = 0; b < 4; ++b) png[at + b] = uint8_t(uint32_t(z) >> (24 - 8 * b));
  put_u32(png, uint32_t(libdeflate_crc32(0, &png[at + 4], z + 4)));
  put_chunk(png, "IEND", nullptr, 0);
}

}  // namespace osao
