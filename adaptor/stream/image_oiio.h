// The interface of libosao_oiio.so (image_oiio.cpp), which image_io.cpp loads with dlopen: the
// formats other than PNG. Both sides are built together, so C++ types may cross it.
#pragma once

#include <string>
#include <vector>

#include "frame.h"
#include "image_io.h"

#define OSAO_OIIO_API __attribute__((visibility("default")))

// True if OpenImageIO can write files with this name's extension.
using OsaoOiioCanWrite = bool (*)(const char* path);
// `image` encoded as `path`'s format into `encoded` (cleared by the caller); throws
// std::runtime_error naming the file.
using OsaoOiioEncode = void (*)(const std::string& path, const osao::FrameImage& image,
                                const osao::ImageWriteOptions& options,
                                std::vector<unsigned char>& encoded);
