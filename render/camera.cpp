#include "camera.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <glm/gtc/matrix_transform.hpp>

namespace osao {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

glm::dvec3 vec(const std::array<double, 3>& a) {
  return {a[0], a[1], a[2]};
}

// Right and screen-up from the direction towards the camera, as `dump image` builds them.
void orient(Camera& cam, glm::dvec3 up) {
  if (glm::length(up) == 0) throw std::invalid_argument("up vector is zero");
  up = glm::normalize(up);
  cam.right = glm::cross(up, cam.back);
  if (glm::length(cam.right) == 0) throw std::invalid_argument("up vector is parallel to view");
  cam.right = glm::normalize(cam.right);
  cam.up = glm::normalize(glm::cross(cam.back, cam.right));
}

// "(x y z)" with few digits, for messages.
std::string triple(const std::array<double, 3>& a) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g %g %g)", a[0], a[1], a[2]);
  return buf;
}

// `zoom fit` and `zoom box`: the height (in the plane through cam.center) of a rectangle of
// width x height pixels centred there in which the corners of `framing` (a triclinic cell's own
// corners) and of `drawn` all lie, with a margin. Perspective (k: the camera's distance over
// that height, 0.5 / tan(fov / 2)): a corner nearer the eye by b projects larger, and lies
// inside where the height is at least its orthographic need plus b / k (its near corner ran off
// the picture).
double fitted_height(const Camera& cam, double width, double height, const Box& framing,
                     const Bounds* drawn, double k) {
  constexpr double kMargin = 1.04;  // 2 % of the picture free on each side
  double need = 0;
  auto reach = [&](const glm::dvec3& p) {
    const glm::dvec3 d = p - cam.center;
    const double flat = 2 * std::max(std::abs(glm::dot(d, cam.up)),
                                     std::abs(glm::dot(d, cam.right)) * height / width);
    need = std::max(need, flat + (k > 0 ? glm::dot(d, cam.back) / k : 0.0));
  };
  for (int k = 0; k < 8; ++k) {
    reach(vec(framing.corner(k)));
    if (drawn && !drawn->empty())
      reach({(k & 1 ? drawn->hi : drawn->lo)[0], (k & 2 ? drawn->hi : drawn->lo)[1],
             (k & 4 ? drawn->hi : drawn->lo)[2]});
  }
  const double fitted = kMargin * need;
  return fitted > 0 ? fitted : 2;  // one point: any scale frames it
}

}  // namespace

std::string camera_problem(const ViewSettings& view) {
  // Shorter than this, an up vector is a typo rather than a direction (and squaring its
  // components, as normalizing does, underflows to zero below 1e-154).
  constexpr double kMinUpLength = 1e-9;
  const glm::dvec3 up = vec(view.up);
  if (!(glm::length(up) >= kMinUpLength))
    return "the up vector " + triple(view.up) +
           " is zero or too short to give a direction (length below 1e-9); write a direction "
           "such as 0 0 1 instead";
  if (!view.explicit_camera) return "";  // `view`: parallel directions are nudged (dump image)
  const glm::dvec3 to_eye = vec(view.position) - vec(view.look_at);
  const double d = glm::length(to_eye);
  if (!(d > 0) || !std::isfinite(d))
    return "the camera position " + triple(view.position) +
           " is its look_at point; move the camera or the point it looks at";
  // Along the line of sight within a millionth of a radian (the angle `dump image` nudges by),
  // the picture's sideways direction is not defined.
  const glm::dvec3 back = to_eye / d;
  if (glm::length(glm::cross(glm::normalize(up), back)) < 1e-6) {
    // Suggest the axis most across the line of sight.
    const glm::dvec3 a = glm::abs(back);
    const char* across = a.x <= a.y && a.x <= a.z ? "1 0 0" : a.y <= a.z ? "0 1 0" : "0 0 1";
    return "the up vector " + triple(view.up) +
           " lies along the line of sight from the camera to look_at; give an up across it, "
           "such as " +
           std::string(across) + ", instead";
  }
  return "";
}

Camera make_camera(const ViewSettings& view, const Box& framing, int width, int height,
                   const Bounds* drawn, const Inset& overlays) {
  Camera cam;
  cam.width = width;
  cam.height = height;
  cam.projection = view.projection;
  if (view.explicit_camera) {
    glm::dvec3 to_eye = vec(view.position) - vec(view.look_at);
    double d = glm::length(to_eye);
    if (d == 0) throw std::invalid_argument("camera position equals its look-at point");
    cam.back = to_eye / d;
    orient(cam, vec(view.up));
    cam.center = vec(view.look_at);
    if (view.ortho_width > 0) {
      cam.projection = Projection::orthographic;
      cam.pixel_size = view.ortho_width / width;
      cam.distance = 0;
    } else {
      cam.projection = Projection::perspective;
      cam.pixel_size = 2 * d * std::tan(0.5 * view.fov * kDeg) / height;
      cam.distance = d;
    }
    return cam;
  }

  // `dump image`: the camera direction is (sin t cos p, sin t sin p, cos t); if it is parallel
  // to up, theta is nudged by 1e-6 rad.
  constexpr double kEpsilon = 1e-6;
  double theta = view.theta * kDeg, phi = view.phi * kDeg;
  glm::dvec3 up = glm::length(vec(view.up)) > 0 ? glm::normalize(vec(view.up)) : vec(view.up);
  auto direction = [&](double t) {
    return glm::dvec3(std::sin(t) * std::cos(phi), std::sin(t) * std::sin(phi), std::cos(t));
  };
  cam.back = direction(theta);
  if (std::abs(glm::dot(up, cam.back)) > 1 - kEpsilon) {
    if (theta == 0)
      cam.back = direction(kEpsilon);
    else if (theta == kPi)
      cam.back = direction(theta - kEpsilon);
    else
      cam.back = direction(theta + kEpsilon);
  }
  orient(cam, vec(view.up));

  auto extent = framing.extent();
  for (int a = 0; a < 3; ++a) cam.center[a] = framing.lo[a] + view.center[a] * extent[a];
  double image_height = 0;
  if (view.framing == Framing::zoom) {
    double longest = std::max({extent[0], extent[1], extent[2]});
    if (!(longest > 0)) longest = 1;  // a single particle: any scale frames it
    image_height = 2 * longest / view.zoom;
  } else {
    // Fitted into the picture less the overlays' bands, then moved to the middle of what is
    // left (no overlays: the whole picture, a factor of exactly 1 and no move). In perspective
    // the near corners' term is scaled as the rest is: a little more room than they need.
    const double free_w = width * (1 - overlays.left - overlays.right);
    const double free_h = height * (1 - overlays.top - overlays.bottom);
    const bool persp = cam.projection == Projection::perspective;
    image_height = fitted_height(cam, free_w, free_h, framing, drawn,
                                 persp ? 0.5 / std::tan(0.5 * view.fov * kDeg) : 0) *
                   (height / free_h);
    const double pixel = image_height / height;
    cam.center -= cam.right * (0.5 * (overlays.left - overlays.right) * width * pixel) +
                  cam.up * (0.5 * (overlays.bottom - overlays.top) * height * pixel);
  }
  cam.pixel_size = image_height / height;
  if (cam.projection == Projection::perspective) {
    // The plane through the centre is framed exactly as in the orthographic image.
    cam.distance = 0.5 * image_height / std::tan(0.5 * view.fov * kDeg);
  } else {
    cam.distance = 0;
  }
  return cam;
}

glm::mat4 Camera::view_matrix() const {
  glm::dmat4 m(1.0);
  glm::dvec3 e = eye();
  for (int i = 0; i < 3; ++i) {
    m[i][0] = right[i];
    m[i][1] = up[i];
    m[i][2] = back[i];
  }
  m[3][0] = -glm::dot(right, e);
  m[3][1] = -glm::dot(up, e);
  m[3][2] = -glm::dot(back, e);
  return glm::mat4(m);
}

glm::mat4 Camera::projection_matrix(double near, double far) const {
  // Window x of pixel ix's centre is ix + 0.5; it must look at (ix - floor(W/2)) * pixel_size.
  double left = -(width / 2 + 0.5) * pixel_size, bottom = -(height / 2 + 0.5) * pixel_size;
  double right_edge = left + width * pixel_size, top = bottom + height * pixel_size;
  if (projection == Projection::orthographic)
    return glm::mat4(glm::ortho(left, right_edge, bottom, top, near, far));
  double s = near / distance;  // the frame above is in the centre plane, at `distance`
  return glm::mat4(glm::frustum(left * s, right_edge * s, bottom * s, top * s, near, far));
}

}  // namespace osao
