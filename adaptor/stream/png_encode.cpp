#include "png_encode.h"

#include <libdeflate.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <queue>
#include <stdexcept>
#include <string>
#include <utility>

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

// Every row after its filter byte (0: none), in a buffer kept between frames (no page faults on
// every frame).
const std::vector<uint8_t>& unfiltered_rows(const uint8_t* rgba, int width, int height) {
  const size_t stride = 1 + size_t(width) * 3;
  thread_local std::vector<uint8_t> rows;
  rows.resize(stride * height);
  for (int y = 0; y < height; ++y) {
    uint8_t* out = &rows[stride * y];
    const uint8_t* in = rgba + size_t(y) * width * 4;
    out[0] = 0;
    for (int x = 0; x < width; ++x) std::memcpy(&out[1 + 3 * x], &in[4 * x], 3);
  }
  return rows;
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

// ---- level 1: a deflate stream of our own -------------------------------------------------
// libdeflate's fastest level still searches a hash table for matches at every byte. A frame is
// mostly runs of one colour (the background, flat faces) and rows like the one above, so this
// encoder looks only there: a pixel equal to the one on its left or above starts a match (of
// whole pixels, distance 3 or one row), everything else is a literal. Two passes over the pixels
// (count the symbols, then write them with Huffman codes built for this frame), one dynamic
// block, no search.

constexpr int kLitLen = 286, kDist = 30, kCodeLen = 19;
constexpr int kMaxRunPixels = 86;  // 258 bytes, deflate's longest match

// Deflate's length symbols (RFC 1951, 3.2.5): base lengths and extra bits of 257..285.
constexpr uint16_t kLengthBase[29] = {3,  4,  5,  6,   7,   8,   9,   10,  11, 13,
                                      15, 17, 19, 23,  27,  31,  35,  43,  51, 59,
                                      67, 83, 99, 115, 131, 163, 195, 227, 258};
constexpr uint8_t kLengthExtra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                      2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};

// A symbol and its extra bits, for a length or a distance.
struct Coded {
  uint16_t symbol = 0;
  uint8_t extra_bits = 0;
  uint16_t extra = 0;
};

Coded length_code(int length) {
  int k = 28;
  while (kLengthBase[k] > length) --k;
  return {uint16_t(257 + k), kLengthExtra[k], uint16_t(length - kLengthBase[k])};
}

Coded distance_code(int distance) {
  // Distances 1..4 are symbols 0..3; then two symbols per doubling.
  if (distance <= 4) return {uint16_t(distance - 1), 0, 0};
  int bits = 0;
  while ((2 << (bits + 1)) < distance) ++bits;  // distance - 1 in [2^(bits+1), 2^(bits+2))
  const int d = distance - 1, half = (d >> bits) & 1;
  return {uint16_t(2 * bits + 2 + half), uint8_t(bits), uint16_t(d & ((1 << bits) - 1))};
}

// Huffman code lengths for `freq`, at most `limit` bits: a Huffman tree, with the counts halved
// until its depth fits. At least two symbols get a code (deflate decoders want complete codes).
void code_lengths(std::vector<uint32_t> freq, int limit, uint8_t* length) {
  const int n = int(freq.size());
  int used = 0;
  for (uint32_t f : freq) used += f > 0;
  for (int s = 0; used < 2 && s < n; ++s)
    if (!freq[s]) freq[s] = 1, ++used;
  for (;;) {
    // Nodes: leaves 0..n-1, then inner nodes; a min-heap of (count, node).
    std::vector<int> parent(2 * n, -1);
    std::priority_queue<std::pair<uint64_t, int>, std::vector<std::pair<uint64_t, int>>,
                        std::greater<>>
        heap;
    for (int s = 0; s < n; ++s)
      if (freq[s]) heap.push({freq[s], s});
    int next = n;
    while (heap.size() > 1) {
      auto a = heap.top();
      heap.pop();
      auto b = heap.top();
      heap.pop();
      parent[a.second] = parent[b.second] = next;
      heap.push({a.first + b.first, next++});
    }
    int deepest = 0;
    for (int s = 0; s < n; ++s) {
      int depth = 0;
      for (int k = s; freq[s] && parent[k] >= 0; k = parent[k]) ++depth;
      length[s] = uint8_t(depth);
      deepest = std::max(deepest, depth);
    }
    if (deepest <= limit) return;
    for (uint32_t& f : freq)
      if (f) f = (f >> 1) | 1;
  }
}

// Canonical codes from lengths (RFC 1951, 3.2.2), bit-reversed: deflate sends a code's first bit
// first, and the writer fills bytes from their low bit.
void canonical_codes(const uint8_t* length, int n, uint16_t* code) {
  int count[16] = {0}, next[16] = {0};
  for (int s = 0; s < n; ++s) ++count[length[s]];
  count[0] = 0;
  for (int b = 1, c = 0; b < 16; ++b) next[b] = c = (c + count[b - 1]) << 1;
  for (int s = 0; s < n; ++s) {
    if (!length[s]) continue;
    uint32_t c = next[length[s]]++, r = 0;
    for (int b = 0; b < length[s]; ++b) r |= ((c >> b) & 1) << (length[s] - 1 - b);
    code[s] = uint16_t(r);
  }
}

struct BitWriter {
  unsigned char* out;
  uint64_t bits = 0;
  int count = 0;
  void put(uint32_t value, int n) {
    bits |= uint64_t(value) << count;
    count += n;
    if (count >= 32) {
      std::memcpy(out, &bits, 4);  // little-endian: the low bits first
      out += 4, bits >>= 32, count -= 32;
    }
  }
  void flush() {
    while (count > 0) *out++ = uint8_t(bits), bits >>= 8, count -= 8;
    count = 0;
  }
};

// The frame as deflate symbols: per row the filter byte (0), then literals and matches of whole
// pixels against the pixel on the left (distance 3) or above (one row). `sink` takes
// literal(byte) and match(pixels, above).
template <typename Sink>
void tokenize(const uint8_t* rgba, int width, int height, bool up_matches, Sink& sink) {
  auto px = [&](int x, int y) {
    uint32_t v;
    std::memcpy(&v, rgba + (size_t(y) * width + x) * 4, 4);
    return v & 0x00ffffffu;  // RGB of little-endian RGBA: alpha dropped
  };
  for (int y = 0; y < height; ++y) {
    sink.literal(0);
    for (int x = 0; x < width;) {
      const uint32_t p = px(x, y);
      const bool above = up_matches && y > 0 && p == px(x, y - 1);
      if (above || (x > 0 && p == px(x - 1, y))) {
        int n = 1;
        if (above)
          while (x + n < width && n < kMaxRunPixels && px(x + n, y) == px(x + n, y - 1)) ++n;
        else
          while (x + n < width && n < kMaxRunPixels && px(x + n, y) == p) ++n;
        sink.match(n, above);
        x += n;
        continue;
      }
      const uint8_t* b = rgba + (size_t(y) * width + x) * 4;
      sink.literal(b[0]), sink.literal(b[1]), sink.literal(b[2]);
      ++x;
    }
  }
}

// Adler-32 of the uncompressed stream: the RGB rows, each after its filter byte (0).
uint32_t rows_adler32(const uint8_t* rgba, int width, int height) {
  uint32_t adler = 1;
  thread_local std::vector<uint8_t> row;
  row.resize(1 + 3 * size_t(width));
  row[0] = 0;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x)
      std::memcpy(&row[1 + 3 * size_t(x)], rgba + (size_t(y) * width + x) * 4, 3);
    adler = libdeflate_adler32(adler, row.data(), row.size());
  }
  return adler;
}

// The zlib stream (RFC 1950: header, deflate, Adler-32 of the filtered rows) into `out`, which
// must hold run_length_bound bytes; returns its size.
size_t run_length_zlib(const uint8_t* rgba, int width, int height, unsigned char* out) {
  const int stride = 1 + 3 * width;
  const bool up = stride <= 32768;  // deflate's window
  const Coded up_distance = distance_code(stride), left_distance = distance_code(3);
  Coded lengths[kMaxRunPixels + 1];
  for (int n = 1; n <= kMaxRunPixels; ++n) lengths[n] = length_code(3 * n);

  struct Count {
    const Coded *lengths, *up, *left;
    std::vector<uint32_t> lit = std::vector<uint32_t>(kLitLen), dist = std::vector<uint32_t>(kDist);
    void literal(uint8_t b) { ++lit[b]; }
    void match(int n, bool above) {
      ++lit[lengths[n].symbol];
      ++dist[(above ? up : left)->symbol];
    }
  } count{lengths, &up_distance, &left_distance};
  tokenize(rgba, width, height, up, count);
  count.lit[256] = 1;  // end of block

  uint8_t lit_len[kLitLen] = {0}, dist_len[kDist] = {0};
  code_lengths(count.lit, 15, lit_len);
  code_lengths(count.dist, 15, dist_len);
  int nlit = kLitLen, ndist = kDist;
  while (nlit > 257 && !lit_len[nlit - 1]) --nlit;
  while (ndist > 1 && !dist_len[ndist - 1]) --ndist;
  // The code lengths themselves, each as a symbol 0..15 of the code-length code.
  std::vector<uint32_t> clen_freq(kCodeLen);
  for (int s = 0; s < nlit; ++s) ++clen_freq[lit_len[s]];
  for (int s = 0; s < ndist; ++s) ++clen_freq[dist_len[s]];
  uint8_t clen_len[kCodeLen] = {0};
  code_lengths(clen_freq, 7, clen_len);
  static const uint8_t order[kCodeLen] = {16, 17, 18, 0, 8,  7, 9,  6, 10, 5,
                                          11, 4,  12, 3, 13, 2, 14, 1, 15};
  int nclen = kCodeLen;
  while (nclen > 4 && !clen_len[order[nclen - 1]]) --nclen;
  uint16_t lit_code[kLitLen] = {0}, dist_code[kDist] = {0}, clen_code[kCodeLen] = {0};
  canonical_codes(lit_len, kLitLen, lit_code);
  canonical_codes(dist_len, kDist, dist_code);
  canonical_codes(clen_len, kCodeLen, clen_code);

  out[0] = 0x78, out[1] = 0x01;  // deflate, 32 KiB window, fastest
  BitWriter w{out + 2};
  w.put(1, 1);  // the final block
  w.put(2, 2);  // dynamic Huffman codes
  w.put(nlit - 257, 5), w.put(ndist - 1, 5), w.put(nclen - 4, 4);
  for (int k = 0; k < nclen; ++k) w.put(clen_len[order[k]], 3);
  for (int s = 0; s < nlit; ++s) w.put(clen_code[lit_len[s]], clen_len[lit_len[s]]);
  for (int s = 0; s < ndist; ++s) w.put(clen_code[dist_len[s]], clen_len[dist_len[s]]);

  struct Emit {
    BitWriter& w;
    const uint16_t *lit_code, *dist_code;
    const uint8_t *lit_len, *dist_len;
    const Coded *lengths, *up, *left;
    void literal(uint8_t b) { w.put(lit_code[b], lit_len[b]); }
    void match(int n, bool above) {
      const Coded& l = lengths[n];
      w.put(lit_code[l.symbol], lit_len[l.symbol]);
      if (l.extra_bits) w.put(l.extra, l.extra_bits);
      const Coded& d = *(above ? up : left);
      w.put(dist_code[d.symbol], dist_len[d.symbol]);
      if (d.extra_bits) w.put(d.extra, d.extra_bits);
    }
  } emit{w, lit_code, dist_code, lit_len, dist_len, lengths, &up_distance, &left_distance};
  tokenize(rgba, width, height, up, emit);
  w.put(lit_code[256], lit_len[256]);
  w.flush();
  size_t size = size_t(w.out - out);
  const uint32_t adler = rows_adler32(rgba, width, height);
  for (int b = 0; b < 4; ++b) out[size++] = uint8_t(adler >> (24 - 8 * b));
  return size;
}

// The most bytes run_length_zlib writes: 15 bits for each literal, header and trailer.
size_t run_length_bound(int width, int height) {
  return (size_t(1 + 3 * width) * height * 15 + 7) / 8 + 1024;
}

}  // namespace

void encode_png_rgb(const uint8_t* rgba, int width, int height, const PngOptions& options,
                    std::vector<unsigned char>& png) {
  if (options.level < 0 || options.level > 12)
    throw std::runtime_error("PNG encoding: compression level " + std::to_string(options.level) +
                             " is out of range (0 to 12)");
  static const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  png.assign(signature, signature + 8);
  unsigned char ihdr[13];
  const uint32_t wh[2] = {uint32_t(width), uint32_t(height)};
  for (int k = 0; k < 2; ++k)
    for (int b = 0; b < 4; ++b) ihdr[4 * k + b] = uint8_t(wh[k] >> (24 - 8 * b));
  const unsigned char rest[5] = {8, 2, 0, 0, 0};  // 8 bits, RGB, deflate, adaptive, no interlace
  std::memcpy(ihdr + 8, rest, 5);
  put_chunk(png, "IHDR", ihdr, 13);
  // The pixels are sRGB: said by sRGB (perceptual intent), and for readers that know only the
  // older chunks by the gAMA and cHRM the PNG specification gives for sRGB (1/2.2; BT.709's
  // primaries, D65 white, each times 100000). Without them a colour-managed viewer has to guess.
  static const unsigned char intent = 0;
  put_chunk(png, "sRGB", &intent, 1);
  static const unsigned char gamma[4] = {0, 0, 0xb1, 0x8f};  // 45455
  put_chunk(png, "gAMA", gamma, 4);
  static const uint32_t xy[8] = {31270, 32900, 64000, 33000, 30000, 60000, 15000, 6000};
  unsigned char chrm[32];
  for (int k = 0; k < 8; ++k)
    for (int b = 0; b < 4; ++b) chrm[4 * k + b] = uint8_t(xy[k] >> (24 - 8 * b));
  put_chunk(png, "cHRM", chrm, 32);
  static const char software[] = "Software\0osao";
  put_chunk(png, "tEXt", software, sizeof(software) - 1);
  // IDAT written in place: length, type, the zlib stream, then its CRC.
  const size_t at = png.size();
  size_t z = 0;
  if (options.level == 1 && options.run_length) {
    png.resize(at + 8 + run_length_bound(width, height));
    z = run_length_zlib(rgba, width, height, &png[at + 8]);
  } else {
    const std::vector<uint8_t>& filtered = unfiltered_rows(rgba, width, height);
    libdeflate_compressor* c = compressor(options.level);
    const size_t bound = libdeflate_zlib_compress_bound(c, filtered.size());
    png.resize(at + 8 + bound);
    z = libdeflate_zlib_compress(c, filtered.data(), filtered.size(), &png[at + 8], bound);
    if (z == 0) throw std::runtime_error("PNG encoding: libdeflate could not compress the frame");
  }
  std::memcpy(&png[at + 4], "IDAT", 4);
  png.resize(at + 8 + z);
  for (int b = 0; b < 4; ++b) png[at + b] = uint8_t(uint32_t(z) >> (24 - 8 * b));
  put_u32(png, uint32_t(libdeflate_crc32(0, &png[at + 4], z + 4)));
  put_chunk(png, "IEND", nullptr, 0);
}

}  // namespace osao
