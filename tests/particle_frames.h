// What the particle-file tests share: every frame of a file, as the reader hands them out.
#pragma once

#include <string>
#include <vector>

#include "tools/particle_file.h"

inline std::vector<osao::ParticleFrame> read_all(const std::string& path) {
  osao::ParticleFileReader r(path);
  std::vector<osao::ParticleFrame> frames;
  osao::ParticleFrame f;
  while (r.next(f)) frames.push_back(f);
  return frames;
}
