#include "image_compare.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace osao::test {
namespace {

OIIO::ImageBuf buffer_of(const Picture& p) {
  OIIO::ImageBuf b(OIIO::ImageSpec(p.width, p.height, p.channels, OIIO::TypeDesc::UINT8));
  b.set_pixels(b.roi(), OIIO::TypeDesc::UINT8, p.data.data());
  return b;
}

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
  auto png = OIIO::ImageOutput::create(file);
  if (!png || !png->open(file, OIIO::ImageSpec(e.width, e.height, 3, OIIO::TypeDesc::UINT8)))
    return false;
  return png->write_image(OIIO::TypeDesc::UINT8, out.data()) && png->close();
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
    // Channel values read as k/255: a threshold half a unit above `channel` counts exactly the
    // differences over it, free of float rounding.
    const float fail = (float(tol.channel) + 0.5f) / 255.f;
    OIIO::ROI roi(0, e.width, 0, e.height, 0, 1, 0, rgb);
    const OIIO::ImageBufAlgo::CompareResults c =
        OIIO::ImageBufAlgo::compare(buffer_of(e), buffer_of(a), fail, fail, roi);
    r.over = c.nfail;
    r.largest = int(std::lround(c.maxerror * 255));
    if (r.largest > 0) r.worst_x = c.maxx, r.worst_y = c.maxy;
    // (c.error is not read: OpenImageIO 2.4 sets it whenever a pixel fails, and the sizes and
    // channels were checked above.)
    r.passed = r.over <= tol.pixels;
    report << "over it:   " << r.over << " of " << size_t(e.width) * e.height << " pixels\n"
           << "largest:   " << r.largest;
    if (r.largest > 0) report << " at x " << r.worst_x << ", y " << r.worst_y << " (from top left)";
    report << "\nmean:      " << c.meanerror * 255 << " per channel\n";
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

Picture read_picture(const std::filesystem::path& file) {
  auto in = OIIO::ImageInput::open(file.string());
  if (!in) return {};
  const OIIO::ImageSpec& s = in->spec();
  Picture p{s.width, s.height, s.nchannels, {}};
  p.data.resize(size_t(s.width) * s.height * s.nchannels);
  if (!in->read_image(0, 0, 0, s.nchannels, OIIO::TypeDesc::UINT8, p.data.data())) return {};
  return p;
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
