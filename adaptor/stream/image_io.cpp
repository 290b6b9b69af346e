#include "image_io.h"

#include "image_oiio.h"
#include "png_encode.h"

#include <dlfcn.h>

#include <filesystem>
#include <mutex>
#include <stdexcept>

namespace osao {

namespace {

std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// libosao_oiio.so, loaded once, when a stream's pattern first names a format that is not PNG:
// beside the library that holds this code (LIBDIR/osao/), beside a program's LIBDIR when osao is
// linked into it, or, for code in the build tree, where the build put it.
struct OiioModule {
  OsaoOiioWriteProblem write_problem = nullptr;
  OsaoOiioEncode encode = nullptr;
  std::string why;  // what failed, when the functions are null
};

const OiioModule& oiio() {
  static OiioModule m;
  static std::once_flag once;
  std::call_once(once, [] {
    std::vector<std::string> candidates;
    Dl_info self{};
    std::string self_path;
    if (dladdr(reinterpret_cast<void*>(&oiio), &self) && self.dli_fname) {
      self_path = self.dli_fname;
      const auto dir = std::filesystem::path(self_path).parent_path();
      candidates.push_back((dir / "osao" / OSAO_OIIO_NAME).string());
      candidates.push_back((dir / ".." / OSAO_LIBDIR / "osao" / OSAO_OIIO_NAME).string());
    }
    // The build tree's module only for code that runs from the build tree: an installed libosao
    // never loads code from where it was built (a directory that may be gone, or others').
    if (self_path.rfind(OSAO_BUILD_DIR "/", 0) == 0) candidates.push_back(OSAO_OIIO_BUILD_PATH);
    void* handle = nullptr;
    for (const std::string& path : candidates) {
      handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (handle) break;
      std::error_code ec;
      if (!std::filesystem::exists(path, ec)) continue;
      const char* e = dlerror();
      m.why = path + ": " + (e ? e : "cannot be loaded");
    }
    if (!handle) {
      if (m.why.empty()) m.why = std::string(OSAO_OIIO_NAME) + " not found beside libosao";
      return;
    }
    m.write_problem =
        reinterpret_cast<OsaoOiioWriteProblem>(dlsym(handle, "osao_oiio_write_problem"));
    m.encode = reinterpret_cast<OsaoOiioEncode>(dlsym(handle, "osao_oiio_encode"));
    if (!m.write_problem || !m.encode)
      m.why = "its functions are missing", m.write_problem = nullptr;
  });
  return m;
}

}  // namespace

std::string image_format_problem(const std::string& path, int width, int height) {
  if (extension_of(path) == ".png") return "";
  if (!oiio().write_problem)
    return "osao's image module for formats other than PNG (OpenImageIO) could not be loaded (" +
           oiio().why + "); reinstall osao, or write .png";
  return oiio().write_problem(path, width, height);
}

const std::vector<unsigned char>& encode_image(const std::string& path, const FrameImage& image,
                                               const ImageWriteOptions& options) {
  // The bytes, kept between frames (no page faults); the caller writes them, checking every call.
  thread_local std::vector<unsigned char> encoded;
  encoded.clear();
  if (extension_of(path) == ".png") {  // osao's own encoder (png_encode.h): RGBA in, RGB out
    try {
      encode_png_rgb(image.rgba.data(), image.width, image.height, PngOptions{options.compression},
                     encoded);
    } catch (const std::exception& e) {
      throw std::runtime_error("cannot encode '" + path + "': " + e.what());
    }
    return encoded;
  }
  const OiioModule& m = oiio();
  if (!m.encode)
    throw std::runtime_error("cannot write '" + path +
                             "': osao's image module for formats other "
                             "than PNG (OpenImageIO) could not be loaded (" +
                             m.why + "); reinstall osao, or write .png");
  m.encode(path, image, options, encoded);
  return encoded;
}

}  // namespace osao
