// libosao_oiio.so: the image formats other than PNG, through OpenImageIO, in a module of its own
// that image_io.cpp loads at the first such file. OpenImageIO brings some 260 shared libraries
// (codecs, OpenCV, ffmpeg), which every process linking libosao would otherwise load and
// relocate at its start, PNG streams (the default) included.
#include "image_oiio.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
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

extern "C" OSAO_OIIO_API bool osao_oiio_can_write(const char* path) {
  return bool(OIIO::ImageOutput::create(path));
}

extern "C" OSAO_OIIO_API void osao_oiio_encode(const std::string& path,
                                               const osao::FrameImage& image,
                                               const osao::ImageWriteOptions& options,
                                               std::vector<unsigned char>& encoded) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out)
    throw std::runtime_error("cannot write '" + path + "': no image format for the extension '" +
                             extension_of(path) + "' (use .png, .jpg, .tif or .exr)");
  const std::string ext = extension_of(path);
  const bool is_float = ext == ".exr";
  // Frames are opaque (the background is drawn): integer formats get RGB, a quarter less to
  // compress; EXR keeps RGBA with its float channels.
  const bool has_alpha = is_float;
  const int w = image.width, h = image.height;
  const size_t n = size_t(w) * h;

  std::vector<std::string> names = {"R", "G", "B"};
  if (has_alpha) names.push_back("A");
  bool with_depth = is_float && options.depth_channel && image.depth.size() == n;
  bool with_ambient = is_float && options.ambient_channel && image.ambient.size() == n;
  if (with_depth) names.push_back("Z");
  if (with_ambient) names.push_back("AO");
  const int nc = int(names.size());

  OIIO::ImageSpec spec(w, h, nc, is_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
  spec.channelnames = names;
  spec.alpha_channel = has_alpha ? 3 : -1;
  if (with_depth) spec.z_channel = has_alpha ? 4 : 3;
  spec.attribute("compression", is_float ? "zip" : "");
  spec.attribute("Software", "osao");

  std::vector<uint8_t> bytes;
  std::vector<float> floats;
  const void* pixels = nullptr;
  if (is_float) {
    floats.resize(n * nc);
    for (size_t i = 0; i < n; ++i) {
      float* p = &floats[i * nc];
      for (int c = 0; c < 4; ++c) p[c] = image.rgba[i * 4 + c] / 255.0f;
      int c = 4;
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
}
