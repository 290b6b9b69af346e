#include "image_compare.h"

#include <png.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <utility>

namespace osao::test {
namespace {

std::string size_of(const Picture& p) {
  return std::to_string(p.width) + "x" + std::to_string(p.height) + "x" +
         std::to_string(p.channels);
}

// Identical pixels show the expected picture dimmed (where in the scene the rest lie); pixels
// within the tolerance are blue; those over it red, brighter the larger their difference.
bool write_diff(const Picture& e, const Picture& a, int rgb, Tolerance tol, int largest,
                const std::string& file) {
  std::vector<uint8_t> out(size_t(e.width) * e.height * 3);
  for (size_t p = 0; p < size_t(e.width) * e.height; ++p) {
    const uint8_t* x = &e.data[p * e.channels];
    const uint8_t* y = &a.data[p * a.channels];
    int d = 0, grey = 0;
    for (int c = 0; c < rgb; ++c) {
      d = std::max(d, std::abs(int(x[c]) - int(y[c])));
      grey += x[c];
    }
    uint8_t* o = &out[3 * p];
    if (d > tol.channel) {
      o[0] = uint8_t(96 + 159 * d / std::max(largest, 1)), o[1] = o[2] = 0;
    } else if (d > 0) {
      o[0] = o[1] = 0, o[2] = 192;
    } else {
      o[0] = o[1] = o[2] = uint8_t(grey / rgb / 4);
    }
  }
  return write_png(file, Picture{e.width, e.height, 3, std::move(out)});
}

ImageComparison compare_named(const Picture& e, const Picture& a, Tolerance tol,
                              const std::filesystem::path& stem, const std::string& expected_name,
                              const std::string& actual_name) {
  ImageComparison r;
  std::ostringstream report;
  report << "expected:  " << expected_name << " (" << size_of(e) << ")\n"
         << "actual:    " << actual_name << " (" << size_of(a) << ")\n"
         << "tolerance: a channel may differ by " << tol.channel << " (of 255); " << tol.pixels
         << " pixels may differ by more\n";
  const bool comparable = e.width > 0 && e.height > 0 && e.width == a.width &&
                          e.height == a.height && e.channels >= 3 && a.channels >= 3;
  if (comparable) {
    const int rgb = 3;  // alpha, where there is one, is not part of what a test shows
    double sum = 0;
    for (int y = 0; y < e.height; ++y)
      for (int x = 0; x < e.width; ++x) {
        const size_t p = size_t(y) * e.width + x;
        int d = 0;
        for (int c = 0; c < rgb; ++c) {
          const int dc =
              std::abs(int(e.data[p * e.channels + c]) - int(a.data[p * a.channels + c]));
          sum += dc;
          d = std::max(d, dc);
        }
        if (d > tol.channel) ++r.over;
        if (d > r.largest) r.largest = d, r.worst_x = x, r.worst_y = y;
      }
    r.passed = r.over <= tol.pixels;
    report << "over it:   " << r.over << " of " << size_t(e.width) * e.height << " pixels\n"
           << "largest:   " << r.largest;
    if (r.largest > 0) report << " at x " << r.worst_x << ", y " << r.worst_y << " (from top left)";
    report << "\nmean:      " << sum / (double(e.width) * e.height * rgb) << " per channel\n";
    if (r.passed) {
      r.message = actual_name + " matches " + expected_name;
      return r;
    }
  } else {
    report << "not compared: the sizes differ or a picture could not be read\n";
  }
  std::string diff = stem.string() + ".diff.png", text = stem.string() + ".report.txt";
  if (!comparable || !write_diff(e, a, 3, tol, r.largest, diff)) diff = "(none written)";
  std::ofstream(text) << report.str() << "diff:      " << diff << "\n";
  r.message = actual_name + " differs from " + expected_name + ":\n" + report.str() +
              "diff image: " + diff + "\nreport:     " + text;
  return r;
}

}  // namespace

// libpng's simplified interface: a grey or palette file comes back as RGB, one with alpha as
// RGBA, 16-bit channels as 8-bit. (Not OpenImageIO: its libraries, ~400 MB with everything
// Debian builds it with, would have to travel with the tests to a GPU machine; bench/gpu.sh.)
Picture read_picture(const std::filesystem::path& file) {
  png_image im{};
  im.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&im, file.c_str())) return {};
  const bool alpha = im.format & PNG_FORMAT_FLAG_ALPHA;
  im.format = alpha ? PNG_FORMAT_RGBA : PNG_FORMAT_RGB;
  Picture p{int(im.width), int(im.height), alpha ? 4 : 3, {}};
  p.data.resize(PNG_IMAGE_SIZE(im));
  if (!png_image_finish_read(&im, nullptr, p.data.data(), 0, nullptr)) {
    png_image_free(&im);
    return {};
  }
  return p;
}

Picture read_rgb(const std::filesystem::path& file) {
  Picture p = read_picture(file);
  if (p.channels == 4) {
    for (size_t i = 0; i < size_t(p.width) * p.height; ++i)
      for (int c = 0; c < 3; ++c) p.data[3 * i + c] = p.data[4 * i + c];
    p.data.resize(size_t(p.width) * p.height * 3);
    p.channels = 3;
  }
  return p;
}

bool write_png(const std::filesystem::path& file, const Picture& p) {
  if (p.channels != 3 && p.channels != 4) return false;
  png_image im{};
  im.version = PNG_IMAGE_VERSION;
  im.width = png_uint_32(p.width), im.height = png_uint_32(p.height);
  im.format = p.channels == 4 ? PNG_FORMAT_RGBA : PNG_FORMAT_RGB;
  return png_image_write_to_file(&im, file.c_str(), 0, p.data.data(), 0, nullptr) != 0;
}

ImageComparison compare_pictures(const Picture& expected, const Picture& actual, Tolerance tol,
                                 const std::filesystem::path& stem) {
  return compare_named(expected, actual, tol, stem, "the expected picture",
                       "the picture " + stem.string());
}

ImageComparison compare_images(const std::filesystem::path& expected,
                               const std::filesystem::path& actual, Tolerance tol) {
  std::filesystem::path stem = actual;
  stem.replace_extension();
  return compare_named(read_picture(expected), read_picture(actual), tol, stem, expected.string(),
                       actual.string());
}

}  // namespace osao::test
