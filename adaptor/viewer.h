// The page that plays an image stream in a browser (viewer/viewer.html, embedded at build).
#pragma once

#include <filesystem>

namespace osao {

// Writes viewer.html into the output directory, next to manifest.jsonl, atomically (a
// temporary name, then a rename). Throws std::runtime_error naming the file on failure.
void write_viewer(const std::filesystem::path& dir);

}  // namespace osao
