// Renders one sphere through the installed library and writes it; exits non-zero on failure.
#include <osao/camera.h>
#include <osao/image_io.h>
#include <osao/sphere_renderer.h>

#include <cstdio>

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  osao::Sphere s{0, 0, 0, 1, osao::pack_rgba(1, 0, 0)};
  osao::Bounds b;
  b.add(0, 0, 0, 1);
  osao::ViewSettings v;
  osao::Box box;
  box.lo = {-1, -1, -1};
  box.hi = {1, 1, 1};
  osao::SphereRenderer renderer;
  osao::FrameImage im = renderer.render(&s, 1, b, osao::make_camera(v, box, 64, 64), {});
  osao::write_image(argv[1], im);
  const uint8_t* centre = &im.rgba[(32 * 64 + 32) * 4];
  std::printf("centre pixel %d %d %d\n", centre[0], centre[1], centre[2]);
  return centre[0] > 100 && centre[1] < 100 ? 0 : 1;
}
