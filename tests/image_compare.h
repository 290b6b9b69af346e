// One image comparison for every test that compares pictures (gtest files and image_check).
// A pixel is over the tolerance when any colour channel differs by more than `channel`; the
// comparison passes when at most `pixels` pixels are. On failure it writes, beside the picture
// under test, STEM.diff.png (the differing pixels highlighted) and STEM.report.txt (sizes,
// tolerance, pixels over it, the largest difference and where), and its message names both.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace osao::test {

struct Tolerance {
  int channel = 0;         // largest difference of one 8-bit channel (0..255) that is no fault
  std::size_t pixels = 0;  // how many pixels may differ by more than that
};

// 8-bit pixels of one picture, row by row, `channels` per pixel (3 or 4; only RGB is compared).
struct Picture {
  int width = 0, height = 0, channels = 0;
  std::vector<uint8_t> data;
};

struct ImageComparison {
  bool passed = false;
  std::size_t over = 0;            // pixels differing by more than the tolerance
  int largest = 0;                 // the largest channel difference, 0..255
  int worst_x = -1, worst_y = -1;  // where it is (x from the left, y from the top)
  std::string message;             // one paragraph for a test's output; names the files written
};

// Reads a PNG file as 8-bit RGB or RGBA; empty (width 0) if it cannot.
Picture read_picture(const std::filesystem::path& file);

// The same as RGB alone (alpha dropped).
Picture read_rgb(const std::filesystem::path& file);

// Writes an RGB or RGBA picture as a PNG file; false if it cannot.
bool write_png(const std::filesystem::path& file, const Picture& p);

// Compares `actual` with `expected`. On failure writes `stem`.diff.png and `stem`.report.txt.
ImageComparison compare_pictures(const Picture& expected, const Picture& actual, Tolerance tol,
                                 const std::filesystem::path& stem);

// The same for two files; the diff and report go beside `actual` (its name less the extension).
ImageComparison compare_images(const std::filesystem::path& expected,
                               const std::filesystem::path& actual, Tolerance tol);

}  // namespace osao::test
