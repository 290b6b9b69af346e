// The output directory of a run as osao sees it: made and checked at initialize, probed while it
// cannot take frames, and the manifest appended one whole line at a time.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

namespace osao {

// Creates `dir` (and its parents) and checks that it takes a file; std::runtime_error says why
// not.
void prepare_output_directory(const std::filesystem::path& dir);

// Whether `dir` takes a file of `bytes` bytes now: writes one and removes it, which finds a full
// disk or quota, a read-only or vanished directory alike. "" if it does, else why not.
std::string output_refuses(const std::filesystem::path& dir, size_t bytes);

// Appends `line` to the file at `path` (created if missing) with one write. If that fails, the
// file is cut back to its old length, so no half line stays, and std::runtime_error names the
// file and the OS error.
void append_line(const std::string& path, const std::string& line);

}  // namespace osao
