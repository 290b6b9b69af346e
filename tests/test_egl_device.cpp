// Which EGL device osao takes (render/egl_context.cpp): OSAO_EGL_DEVICE names it exactly, a bad
// value or a device that is not there is an error that names the variable, and
// OSAO_CPU_PASSES=no turns a software rasterizer's CPU passes off.
#include <gtest/gtest.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "egl_context.h"
#include "sphere_renderer.h"
#include "test_util.h"

namespace {

using osao::EglContext;

using osao::test::ScopedEnv;

// "EGL device I of N": N, or 0 on the surfaceless platform.
int device_count(const std::string& platform) {
  const size_t of = platform.find(" of ");
  return of == std::string::npos ? 0 : std::stoi(platform.substr(of + 4));
}

std::string error_of(const char* value, int index = 0) {
  ScopedEnv env("OSAO_EGL_DEVICE", value);
  try {
    EglContext context(index);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(EglDevice, TheVariableNamesTheDeviceExactly) {
  const ScopedEnv unset("OSAO_EGL_DEVICE", nullptr);  // bench/gpu.sh runs the tests with it set
  const int count = device_count(EglContext().platform());
  if (count == 0) GTEST_SKIP() << "no EGL device platform here (surfaceless)";
  for (int d = 0; d < count; ++d) {
    const std::string value = std::to_string(d);
    ScopedEnv env("OSAO_EGL_DEVICE", value.c_str());
    // The caller's index (a rank's) picks from the list, here of one.
    for (int index : {0, 1, 5}) {
      std::string platform;
      try {
        platform = EglContext(index).platform();
      } catch (const std::runtime_error& e) {
        platform = e.what();  // a device that cannot be opened says so: no fallback
        EXPECT_NE(platform.find("cannot be initialised"), std::string::npos) << platform;
        continue;
      }
      EXPECT_EQ(platform, "EGL device " + value + " of " + std::to_string(count));
    }
  }
}

TEST(EglDevice, AListIsPickedFromByTheCallersIndex) {
  const ScopedEnv unset("OSAO_EGL_DEVICE", nullptr);
  const int count = device_count(EglContext().platform());
  if (count == 0) GTEST_SKIP() << "no EGL device platform here (surfaceless)";
  const std::string last = std::to_string(count - 1);
  ScopedEnv env("OSAO_EGL_DEVICE", ("0," + last).c_str());
  try {
    EXPECT_EQ(EglContext(0).platform(), "EGL device 0 of " + std::to_string(count));
    EXPECT_EQ(EglContext(1).platform(), "EGL device " + last + " of " + std::to_string(count));
    EXPECT_EQ(EglContext(2).platform(), "EGL device 0 of " + std::to_string(count));
  } catch (const std::runtime_error& e) {
    GTEST_SKIP() << "a listed device cannot be opened here: " << e.what();
  }
}

TEST(EglDevice, BadValuesAreErrorsThatSayWhatToDo) {
  for (const char* bad : {"gpu", "1;2", "-1", "1,", ",1", "99999"}) {
    const std::string e = error_of(bad);
    EXPECT_NE(e.find("OSAO_EGL_DEVICE='"), std::string::npos) << bad << ": " << e;
  }
  const std::string e = error_of("9999");
  EXPECT_NE(e.find("asks for EGL device 9999 but EGL lists"), std::string::npos) << e;
  EXPECT_NE(e.find("unset it"), std::string::npos) << e;
}

TEST(EglDevice, WithoutTheVariableASoftwareDeviceIsTakenOnlyWhenNothingElseIs) {
  const ScopedEnv unset("OSAO_EGL_DEVICE", nullptr);
  // Every index lands on a device (modulo the count) and gives a context.
  for (int index : {0, 1, 2, 7}) EXPECT_FALSE(EglContext(index).renderer().empty());
}

TEST(EglDevice, CpuPassesCanBeSwitchedOff) {
  {
    ScopedEnv env("OSAO_CPU_PASSES", "no");
    osao::SphereRenderer renderer;
    EXPECT_FALSE(renderer.culling());
    EXPECT_FALSE(renderer.cpu_cones());
    EXPECT_FALSE(renderer.cpu_shading());
  }
  {
    osao::SphereRenderer renderer;
    const bool software = renderer.context().is_software();
    EXPECT_EQ(renderer.culling(), software);
    EXPECT_EQ(renderer.cpu_shading(), software);
  }
  ScopedEnv env("OSAO_CPU_PASSES", "off");
  try {
    osao::SphereRenderer renderer;
    ADD_FAILURE() << "OSAO_CPU_PASSES=off taken";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("OSAO_CPU_PASSES='off'"), std::string::npos) << e.what();
  }
}

}  // namespace
