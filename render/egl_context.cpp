#include "egl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "gl.h"

namespace osao {

namespace {

const char* egl_error_name(EGLint e) {
  switch (e) {
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_CONTEXT_LOST:
      return "EGL_CONTEXT_LOST";
    default:
      return "EGL error";
  }
}

const char* const kInstallHint =
    "Headless OpenGL needs an EGL driver: on Debian install libegl1 libegl-mesa0 "
    "libgl1-mesa-dri (Mesa, CPU or GPU) or the NVIDIA driver's EGL library "
    "(libnvidia-egl), and check that EGL_PLATFORM, __EGL_VENDOR_LIBRARY_FILENAMES or "
    "LIBGL_ALWAYS_SOFTWARE do not point to something that is not installed.";

// OSAO_EGL_DEVICE, when set: a list of EGL device indices ("1" or "0,2"); the caller's index
// (a rank's node-local rank) picks one of them (modulo the list's length). Throws on anything
// else, naming the variable.
std::vector<int> requested_devices() {
  const char* text = std::getenv("OSAO_EGL_DEVICE");
  std::vector<int> list;
  if (!text || !*text) return list;
  const std::string value = text;
  size_t i = 0;
  while (true) {
    size_t j = i;
    while (j < value.size() && value[j] >= '0' && value[j] <= '9') ++j;
    if (j == i || j - i > 4)
      throw std::runtime_error("OSAO_EGL_DEVICE='" + value +
                               "' is not a list of EGL device indices (like 1 or 0,2); unset it "
                               "to let osao pick, or see docs/design.md (EGL devices)");
    list.push_back(std::stoi(value.substr(i, j - i)));
    if (j == value.size()) break;
    if (value[j] != ',')
      throw std::runtime_error("OSAO_EGL_DEVICE='" + value +
                               "': separate the device indices with commas, like 0,2");
    i = j + 1;
  }
  return list;
}

bool is_software_device(EGLDeviceEXT device) {
  auto query_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
      eglGetProcAddress("eglQueryDeviceStringEXT"));
  if (!query_string) return false;
  const char* extensions = query_string(device, EGL_EXTENSIONS);
  return extensions && std::strstr(extensions, "EGL_MESA_device_software") != nullptr;
}

// The device platform (EGL_EXT_platform_device) gives GPUs without a display server; Mesa's
// surfaceless platform is the fallback when no device can be enumerated. Without
// OSAO_EGL_DEVICE, `device_index` counts the hardware devices only when there are any (a GPU
// node lists Mesa's software device beside the GPUs: rank 1 of 2 on one GPU would otherwise
// get llvmpipe). With it, the device named is taken exactly, or an error says why not.
EGLDisplay open_display(int device_index, std::string& platform) {
  const std::vector<int> requested = requested_devices();
  auto query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  EGLint count = 0;
  std::vector<EGLDeviceEXT> devices;
  if (get_platform_display && query_devices && query_devices(0, nullptr, &count) && count > 0) {
    devices.resize(size_t(count));
    query_devices(count, devices.data(), &count);
    devices.resize(size_t(count));
  }
  const std::string of = " of " + std::to_string(devices.size());
  if (!requested.empty()) {
    const int n = int(requested.size());
    const int index = requested[size_t(((device_index % n) + n) % n)];
    if (devices.empty())
      throw std::runtime_error("OSAO_EGL_DEVICE asks for EGL device " + std::to_string(index) +
                               " but EGL lists no devices. " + std::string(kInstallHint));
    if (index >= int(devices.size()))
      throw std::runtime_error("OSAO_EGL_DEVICE asks for EGL device " + std::to_string(index) +
                               " but EGL lists " + std::to_string(devices.size()) +
                               " device(s) (0 to " + std::to_string(int(devices.size()) - 1) +
                               "); unset it or pick one of those");
    EGLDisplay d = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[size_t(index)], nullptr);
    if (d == EGL_NO_DISPLAY || !eglInitialize(d, nullptr, nullptr))
      throw std::runtime_error("OSAO_EGL_DEVICE: EGL device " + std::to_string(index) + of +
                               " cannot be initialised (" + egl_error_name(eglGetError()) +
                               "); is its driver's EGL library installed? Unset "
                               "OSAO_EGL_DEVICE or pick another device");
    platform = "EGL device " + std::to_string(index) + of;
    return d;
  }
  if (!devices.empty()) {
    std::vector<int> hardware;
    for (size_t k = 0; k < devices.size(); ++k)
      if (!is_software_device(devices[k])) hardware.push_back(int(k));
    const int n = hardware.empty() ? int(devices.size()) : int(hardware.size());
    const int pick = ((device_index % n) + n) % n;
    const int index = hardware.empty() ? pick : hardware[size_t(pick)];
    EGLDisplay d = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[size_t(index)], nullptr);
    if (d != EGL_NO_DISPLAY && eglInitialize(d, nullptr, nullptr)) {
      platform = "EGL device " + std::to_string(index) + of;
      return d;
    }
  }
  if (!get_platform_display) return EGL_NO_DISPLAY;
  EGLDisplay d = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (d != EGL_NO_DISPLAY && eglInitialize(d, nullptr, nullptr)) {
    platform = "EGL surfaceless";
    return d;
  }
  return EGL_NO_DISPLAY;
}

// EGL hands out one display per device, shared by every context on it, and eglTerminate ends
// them all: count our users of each display and terminate it with the last one.
std::mutex display_mutex;
std::map<EGLDisplay, int> display_users;

void retain(EGLDisplay d) {
  std::lock_guard<std::mutex> lock(display_mutex);
  ++display_users[d];
}

void release(EGLDisplay d) {
  std::lock_guard<std::mutex> lock(display_mutex);
  if (--display_users[d] == 0) {
    display_users.erase(d);
    eglTerminate(d);
  }
}

// What the driver offers instead, when it has no 4.5 core context: its default context's
// GL_VERSION and GL_RENDERER, e.g. "OpenGL 3.3 (Core Profile) Mesa 22.3.6 on llvmpipe".
std::string offered_instead(EGLDisplay display, EGLConfig config) {
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr);
  if (context == EGL_NO_CONTEXT) return "no OpenGL context at all";
  std::string offered = "an unknown OpenGL version";
  if (eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    auto text = [](GLenum name) {
      const char* t = reinterpret_cast<const char*>(glGetString(name));
      return std::string(t ? t : "?");
    };
    offered = "OpenGL " + text(GL_VERSION) + " on " + text(GL_RENDERER);
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }
  eglDestroyContext(display, context);
  return offered;
}

// Why no display opened where the process is out of file descriptors (a driver opens several
// and says only EGL_BAD_PARAMETER), else "": fewer than a handful can still be opened.
std::string descriptor_shortage() {
  constexpr int kFew = 8;
  int fds[kFew], n = 0;
  while (n < kFew && (fds[n] = ::open("/dev/null", O_RDONLY | O_CLOEXEC)) >= 0) ++n;
  for (int k = 0; k < n; ++k) ::close(fds[k]);
  rlimit files{};
  if (n == kFew || ::getrlimit(RLIMIT_NOFILE, &files) != 0) return "";
  return "no EGL display could be opened with " + std::to_string(n) +
         " file descriptors left: this process may open " + std::to_string(files.rlim_cur) +
         " (ulimit -n); raise that limit";
}

}  // namespace

EglContext::EglContext(int device_index) {
  EGLDisplay display = EGL_NO_DISPLAY;
  // Out of descriptors, a driver fails as if absent (no devices listed, a device that will not
  // initialise) or, later, in its own words: the shortage is looked for first, before a display
  // is let go (which frees the driver's descriptors).
  auto refuse = [&](const std::string& why) {
    const std::string shortage = descriptor_shortage();
    if (display != EGL_NO_DISPLAY) release(display);
    throw std::runtime_error(shortage.empty() ? why : shortage);
  };
  try {
    display = open_display(device_index, platform_);
  } catch (const std::runtime_error& e) {
    refuse(e.what());
  }
  if (display == EGL_NO_DISPLAY)
    refuse(std::string("no EGL display could be opened (") + egl_error_name(eglGetError()) + "). " +
           kInstallHint);
  display_ = display;
  retain(display);
  if (!eglBindAPI(EGL_OPENGL_API))
    refuse("the EGL driver offers no desktop OpenGL. " + std::string(kInstallHint));
  const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                                   EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint n = 0;
  if (!eglChooseConfig(display, config_attribs, &config, 1, &n) || n < 1)
    refuse("the EGL driver has no OpenGL configuration. " + std::string(kInstallHint));
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                    4,
                                    EGL_CONTEXT_MINOR_VERSION,
                                    5,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                    EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                    EGL_NONE};
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attribs);
  if (context == EGL_NO_CONTEXT) {
    std::string e = egl_error_name(eglGetError());
    std::string offered = offered_instead(display, config);
    refuse("no OpenGL 4.5 core context (" + e + "): the driver offers " + offered +
           ". osao needs OpenGL 4.5: Mesa 20 or newer (llvmpipe or a GPU driver) or an NVIDIA "
           "driver; check that MESA_GL_VERSION_OVERRIDE does not ask for an older version");
  }
  context_ = context;
  make_current();
  const char* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  renderer_ = r ? r : "unknown";
}

EglContext::~EglContext() {
  auto display = static_cast<EGLDisplay>(display_);
  eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(display, static_cast<EGLContext>(context_));
  release(display);
}

void EglContext::make_current() {
  if (eglMakeCurrent(static_cast<EGLDisplay>(display_), EGL_NO_SURFACE, EGL_NO_SURFACE,
                     static_cast<EGLContext>(context_)))
    return;
  const EGLint e = eglGetError();
  // A context is current in one thread at a time: osao's stays current in the thread that
  // made it, so a call from another thread finds it taken.
  if (e == EGL_BAD_ACCESS)
    throw std::runtime_error(
        "eglMakeCurrent failed (EGL_BAD_ACCESS): this osao context's OpenGL context is current "
        "in the thread that called osao_initialize; call osao from that thread");
  throw std::runtime_error(std::string("eglMakeCurrent failed (") + egl_error_name(e) + ")");
}

int egl_gpu_count() {
  auto query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  EGLint count = 0;
  if (!query_devices || !query_devices(0, nullptr, &count) || count <= 0) return 0;
  std::vector<EGLDeviceEXT> devices(count);
  query_devices(count, devices.data(), &count);
  int gpus = 0;
  for (EGLint i = 0; i < count; ++i) gpus += !is_software_device(devices[i]);
  return gpus;
}

bool EglContext::is_software() const {
  return renderer_.find("llvmpipe") != std::string::npos ||
         renderer_.find("softpipe") != std::string::npos;
}

}  // namespace osao
