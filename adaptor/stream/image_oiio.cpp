// libosao_oiio.so: the image formats other than PNG, through OpenImageIO, in a module of its own
// that image_io.cpp loads at the first such file. OpenImageIO brings some 260 shared libraries
// (codecs, OpenCV, ffmpeg), which every process linking libosao would otherwise load and
// relocate at its start, PNG streams (the default) included.
#include "image_oiio.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace {

std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace

extern "C" OSAO_OIIO_API void osao_oiio_encode(const std::string& path,
                                               const osao::FrameImage& image,
                                               const osao::ImageWriteOptions& options,
                                               std::vector<unsigned char>& encoded);

extern "C" OSAO_OIIO_API std::string osao_oiio_write_problem(const std::string& path, int width,
                                                             int height) {
  const auto writer = OIIO::ImageOutput::create(path);
  if (!writer) return "no image format";
  // A writer may exist and still fail on every frame, or write what cannot be read (OpenImageIO
  // 2.4's JPEG 2000 writer leaves an empty or broken file and says nothing): a small picture is
  // encoded and read back now, at set-up, at the frames' size (OpenImageIO 2.4's JPEG 2000
  // writer fails at 40 x 30, not at 64 x 48).
  osao::FrameImage test;
  test.width = width, test.height = height;
  test.rgba.assign(4 * size_t(width) * size_t(height), 128);
  std::vector<unsigned char> bytes;
  try {
    osao_oiio_encode(path, test, osao::ImageWriteOptions(), bytes);
  } catch (const std::exception& e) {
    return e.what();
  }
  const std::string broken = "OpenImageIO's writer for " + extension_of(path) + " wrote a " +
                             std::to_string(width) + " x " + std::to_string(height) +
                             " picture it cannot read back (";
  const std::string instead = "); use .png, .jpg, .tif or .exr";
  if (bytes.empty()) return broken + "an empty file" + instead;
  // Nothing to read it back with where OpenImageIO reads no such format.
  const std::string format = writer->format_name();
  const std::string readers =
      "," + std::string(OIIO::get_string_attribute("input_format_list")) + ",";
  if (readers.find("," + format + ",") == std::string::npos) return "";
  // Read back from a file of it in the temporary directory, as a viewer reads a frame (OpenImageIO
  // 2.4's JPEG 2000 reader took the broken bytes from memory).
  const char* tmp = std::getenv("TMPDIR");
  const std::string ext = extension_of(path);
  std::string file = std::string(tmp && *tmp ? tmp : "/tmp") + "/osao-probe-XXXXXX" + ext;
  const int fd = mkstemps(file.data(), int(ext.size()));
  if (fd < 0) return "";  // cannot tell: the frames will say
  const bool written = write(fd, bytes.data(), bytes.size()) == ssize_t(bytes.size());
  close(fd);
  if (!written) return unlink(file.c_str()), "";
  auto in = OIIO::ImageInput::open(file);  // told by its name and content, as a viewer tells it
  std::vector<unsigned char> pixels(size_t(width) * size_t(height) * 4);
  const bool read =
      in && in->spec().width == width && in->spec().height == height && in->spec().nchannels <= 4 &&
      in->read_image(0, 0, 0, in->spec().nchannels, OIIO::TypeDesc::UINT8, pixels.data());
  std::string e = in ? in->geterror() : OIIO::geterror();
  while (!e.empty() && std::isspace(static_cast<unsigned char>(e.back()))) e.pop_back();
  if (in) in->close();
  unlink(file.c_str());
  if (read) return "";
  return broken +
         (e.empty() ? "no picture of " + std::to_string(width) + " x " + std::to_string(height) +
                          " pixels"
                    : e) +
         instead;
}

extern "C" OSAO_OIIO_API void osao_oiio_encode(const std::string& path,
                                               const osao::FrameImage& image,
                                               const osao::ImageWriteOptions& options,
                                               std::vector<unsigned char>& encoded) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out)
    throw std::runtime_error("cannot write '" + path + "': no image format for the extension '" +
                             extension_of(path) + "' (use .png, .jpg, .tif or .exr)");
  // Float formats (OpenEXR, Radiance HDR) hold linear light: their readers, viewers and
  // compositors take them so. The frame's bytes are sRGB, as the 8-bit formats keep them.
  const std::string format = out->format_name();
  const bool is_exr = format == "openexr", is_float = is_exr || format == "hdr";
  // Frames are opaque (the background is drawn): integer formats get RGB, a quarter less to
  // compress; EXR keeps RGBA with its float channels.
  const bool has_alpha = is_exr;
  const int w = image.width, h = image.height;
  const size_t n = size_t(w) * h;

  std::vector<std::string> names = {"R", "G", "B"};
  if (has_alpha) names.push_back("A");
  bool with_depth = is_exr && options.depth_channel && image.depth.size() == n;
  bool with_ambient = is_exr && options.ambient_channel && image.ambient.size() == n;
  if (with_depth) names.push_back("Z");
  if (with_ambient) names.push_back("AO");
  const int nc = int(names.size());

  OIIO::ImageSpec spec(w, h, nc, is_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
  spec.channelnames = names;
  spec.alpha_channel = has_alpha ? 3 : -1;
  if (with_depth) spec.z_channel = has_alpha ? 4 : 3;
  spec.attribute("compression", is_float ? "zip" : "");
  spec.attribute("Software", "osao");
  // The 8-bit formats are left unlabelled, which readers take as sRGB (JPEG's say so): an sRGB
  // label makes OpenImageIO 2.4's TIFF writer add an Exif directory, which in memory it breaks.
  if (is_float) spec.attribute("oiio:ColorSpace", "Linear");

  std::vector<uint8_t> bytes;
  std::vector<float> floats;
  const void* pixels = nullptr;
  if (is_float) {
    // sRGB's decoding (IEC 61966-2-1), per byte value; alpha is no colour and stays v / 255.
    float linear[256];
    for (int v = 0; v < 256; ++v) {
      const double c = v / 255.0;
      linear[v] = float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
    floats.resize(n * nc);
    for (size_t i = 0; i < n; ++i) {
      float* p = &floats[i * nc];
      for (int c = 0; c < 3; ++c) p[c] = linear[image.rgba[i * 4 + c]];
      int c = 3;
      if (has_alpha) p[c++] = image.rgba[i * 4 + 3] / 255.0f;
      if (with_depth) p[c++] = image.depth[i];
      if (with_ambient) p[c++] = image.ambient[i];
    }
    pixels = floats.data();
  } else {
    bytes.resize(n * 3);
    for (size_t i = 0; i < n; ++i) std::memcpy(&bytes[i * 3], &image.rgba[i * 4], 3);
    pixels = bytes.data();
  }

  // OpenImageIO's writers do not all check their file writes (a PNG cut short by a full disk
  // closes without an error): encode in memory; the caller writes the bytes, checking every call.
  OIIO::Filesystem::IOVecOutput memory(encoded);
  auto oiio_error = [&] {
    std::string e = out->geterror();
    return "cannot encode '" + path + "': " + (e.empty() ? std::string("unknown error") : e);
  };
  if (!out->supports("ioproxy"))  // heic, avif, ico in OpenImageIO 2.4
    throw std::runtime_error("OpenImageIO's " + std::string(out->format_name()) +
                             " writer cannot encode in memory, as osao writes every picture (so "
                             "that a full disk is seen); use .png, .jpg, .tif or .exr");
  if (!out->set_ioproxy(&memory) || !out->open(path, spec)) throw std::runtime_error(oiio_error());
  if (!out->write_image(is_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8, pixels)) {
    std::string e = oiio_error();
    out->close();
    throw std::runtime_error(e);
  }
  if (!out->close()) throw std::runtime_error(oiio_error());
  if (encoded.empty())  // a writer that says nothing of its failure
    throw std::runtime_error("cannot encode '" + path + "': OpenImageIO's writer wrote nothing");
}
