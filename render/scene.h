// Plain descriptions of what is drawn: the simulation box and the particles handed to the
// renderer. Shared by render/ and by the adaptor, which fills them from the simulation.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace osao {

// An orthogonal simulation box (for a triclinic cell: its bounding box).
struct Box {
  std::array<double, 3> lo{0, 0, 0};
  std::array<double, 3> hi{0, 0, 0};
  std::array<bool, 3> periodic{false, false, false};

  std::array<double, 3> extent() const { return {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]}; }
  bool empty() const { return !(hi[0] > lo[0] || hi[1] > lo[1] || hi[2] > lo[2]); }
};

}  // namespace osao
