// Image files through OpenImageIO, written atomically: a reader never sees half a frame.
#pragma once

#include <string>

#include "frame.h"
#include "osao_export.h"

namespace osao {

struct ImageWriteOptions {
  bool depth_channel = false;    // EXR only: a Z channel with FrameImage::depth
  bool ambient_channel = false;  // EXR only: an AO channel with FrameImage::ambient
  // PNG only: the deflate level, 0 (stored) to 12 (smallest, slowest); 1 keeps a 1280x720 frame
  // within a few milliseconds (bench/RESULTS.md, "PNG encoding"). Pixels are the same at any level.
  int compression = 1;
};

// Writes `image` to `path`; the format comes from the extension (png, jpg, tif, exr, ...).
// Integer formats get 8-bit RGBA (RGB for JPEG), EXR gets half-free 32-bit float channels. The
// file is written under a temporary name in the same directory and renamed into place; every write
// is checked (a full disk, a quota, a vanished or read-only directory); on any failure the
// temporary file is removed and std::runtime_error names the file and the OS error. Returns
// the file's size in bytes.
OSAO_EXPORT size_t write_image(const std::string& path, const FrameImage& image,
                               const ImageWriteOptions& options = {});

// True if OpenImageIO can write files with this name's extension.
OSAO_EXPORT bool image_format_supported(const std::string& path);

}  // namespace osao
