// The interface of libosao_oiio.so (image_oiio.cpp), which image_io.cpp loads with dlopen: the
// formats other than PNG. Both sides are built together, so C++ types may cross it.
#pragma once

#include <string>
#include <vector>

#include "frame.h"
#include "image_io.h"

#define OSAO_OIIO_API __attribute__((visibility("default")))

// Why OpenImageIO cannot write files with this name's extension: "no image format" without a
// writer, the reason where a picture of the frames' size does not encode or read back whole; ""
// if it can.
using OsaoOiioWriteProblem = std::string (*)(const std::string& path, int width, int height);
// `image` encoded as `path`'s format into `encoded` (cleared by the caller); throws
// std::runtime_error naming the file.
using OsaoOiioEncode = void (*)(const std::string& path, const osao::FrameImage& image,
                                const osao::ImageWriteOptions& options,
                                std::vector<unsigned char>& encoded);
