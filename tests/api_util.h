// Shared pieces of the tests that call the C API as a simulation does.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "osao/osao.h"

namespace osao::test {

// Particles as a simulation holds them: positions x[i][3] of doubles and 1-based types.
struct Atoms {
  std::vector<double> xyz;
  std::vector<int32_t> type;
  osao_box box{};
  osao_particles view() const {
    osao_particles p{};
    p.count = type.size();
    p.real = OSAO_FLOAT64;
    p.x = xyz.data(), p.y = xyz.data() + 1, p.z = xyz.data() + 2;
    p.position_stride = 24;
    p.type = type.data(), p.type_stride = 4;
    return p;
  }
};

// What osao reported through the error callback (osao_set_error_callback(c, on_error, &r)).
struct Reported {
  int calls = 0;
  std::string last, all;
};

inline void on_error(osao_status, const char* message, void* user) {
  auto* r = static_cast<Reported*>(user);
  ++r->calls;
  r->last = message;
  r->all += r->last + "\n";
}

}  // namespace osao::test
