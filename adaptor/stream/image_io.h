// Image files: a frame encoded in memory (the stream writes the bytes). PNG by osao's own
// encoder; the other formats through OpenImageIO, in a module loaded at their first use.
#pragma once

#include <string>
#include <vector>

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

// `image` encoded in the format of `path`'s extension (png, jpg, tif, exr, ...), in memory: the
// caller writes the bytes (adaptor/stream/output_dir.h, atomically). Integer formats get 8-bit RGBA
// (RGB for JPEG), EXR gets half-free 32-bit float channels. std::runtime_error names the file
// if there is no such format or the encoder fails. The bytes stay valid until the next call on
// this thread.
OSAO_EXPORT const std::vector<unsigned char>& encode_image(const std::string& path,
                                                           const FrameImage& image,
                                                           const ImageWriteOptions& options = {});

// "" if osao can write files with this name's extension (PNG always; the others if OpenImageIO's
// module loads and a picture of width x height encodes and reads back), "no image format" if it
// has none, else why the format or the module cannot be used.
OSAO_EXPORT std::string image_format_problem(const std::string& path, int width = 8,
                                             int height = 8);

}  // namespace osao
