// A headless OpenGL 4.5 core context through EGL: no window, no display server.
#pragma once

#include <memory>
#include <string>

#include "osao_export.h"

namespace osao {

// The EGL devices that are GPUs (not Mesa's software device), without making a context: 0 where
// there are none or the device platform is missing.
OSAO_EXPORT int egl_gpu_count();

class OSAO_EXPORT EglContext {
 public:
  // Picks EGL device `device_index` (modulo the number of hardware devices, or of all devices
  // when none is hardware) on the device platform and falls back to Mesa's surfaceless
  // platform. OSAO_EGL_DEVICE=I[,J...] names the devices instead (`device_index` picks one of
  // the list): exactly those, an error if they cannot be opened. Throws std::runtime_error with a
  // message that names what is missing (packages, drivers) when no GL 4.5 core context can be had.
  explicit EglContext(int device_index = 0);
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  void make_current();
  const std::string& renderer() const { return renderer_; }  // GL_RENDERER, e.g. "llvmpipe ..."
  const std::string& platform() const { return platform_; }  // "device 0 of 2" or "surfaceless"
  bool is_software() const;  // llvmpipe / softpipe: the CPU rasterizes

 private:
  void* display_ = nullptr;
  void* context_ = nullptr;
  std::string renderer_;
  std::string platform_;
};

}  // namespace osao
