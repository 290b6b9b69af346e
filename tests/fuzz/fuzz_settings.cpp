// libFuzzer target: NUL-separated words straight into the keyword parser (no tokenizer, so
// values hold any byte: blanks, quotes, control characters, empty words), then what the frames
// do with accepted settings: the cameras of every view, the output names. Besides crashes,
// hangs and exceptions other than a SettingsError, it checks that settings that are accepted
// give a camera for every view: what passes set-up must not fail every frame.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "camera.h"
#include "config/settings.h"

namespace {

bool finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

void check_cameras(const osao::Settings& s) {
  const osao::Box boxes[] = {osao::Box{{0, 0, 0}, {1, 1, 1}, {false, false, false}},
                             osao::Box{{-1e6, -3, 0}, {1e6, 3, 0}, {true, true, false}}};
  for (const osao::NamedView& v : osao::frame_views(s))
    for (const osao::Box& box : boxes) {
      osao::Camera cam;
      try {
        cam = osao::make_camera(v.view, box, s.width, s.height);
      } catch (const std::invalid_argument&) {
        __builtin_trap();  // accepted, yet no frame could be drawn
      }
      if (!finite(cam.right) || !finite(cam.up) || !finite(cam.back) || !finite(cam.center) ||
          !(cam.pixel_size > 0) || !std::isfinite(cam.pixel_size) || !std::isfinite(cam.distance))
        __builtin_trap();
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<std::string> words(1);
  for (size_t i = 0; i < size; ++i) {
    if (data[i] == 0)
      words.emplace_back();
    else
      words.back() += char(data[i]);
  }
  osao::Settings settings;
  try {
    osao::apply_settings(words, settings);
  } catch (const osao::SettingsError&) {
    return 0;
  }
  check_cameras(settings);
  const std::string pattern = osao::output_pattern(settings);
  if (!pattern.empty())
    for (long long step : {0LL, -1LL, 9223372036854775807LL})
      for (const osao::NamedView& v : osao::frame_views(settings))
        osao::output_name(pattern, step, v.name);
  return 0;
}
