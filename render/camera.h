// The camera, with the meaning LAMMPS `dump image` gives to view, zoom, up and center, so that
// the same atoms land on the same pixels; plus perspective and an explicit camera.
#pragma once

#include <array>
#include <string>

#include <glm/glm.hpp>

#include "frame.h"
#include "osao_export.h"
#include "scene.h"
#include "style.h"

namespace osao {

// World units are the simulation's; view space has the camera looking down -z, x right, y up.
struct OSAO_EXPORT Camera {
  int width = 0, height = 0;  // pixels
  Projection projection = Projection::orthographic;
  glm::dvec3 center{0};  // the point at the middle of the image (pixel floor(W/2), floor(H/2))
  glm::dvec3 right{1, 0, 0}, up{0, 1, 0}, back{0, 0, 1};  // back points towards the camera
  double pixel_size = 1;  // world units per pixel in the plane through `center`
  double distance = 1;    // perspective: eye to centre; orthographic: 0

  glm::dvec3 eye() const { return center + back * distance; }
  // World to view space (the view origin is the eye; for orthographic, the centre).
  glm::dvec3 to_view(const glm::dvec3& p) const {
    glm::dvec3 d = p - eye();
    return {glm::dot(d, right), glm::dot(d, up), glm::dot(d, back)};
  }
  glm::mat4 view_matrix() const;
  // GL projection whose pixel centres sample the points LAMMPS samples: pixel ix looks at
  // (ix - floor(W/2)) * pixel_size from the centre. [near, far]: view distances to keep.
  glm::mat4 projection_matrix(double near, double far) const;
};

// Bands along the picture's edges that `zoom fit` and `zoom box` leave free of what they frame
// (the overlays': the legend at the right, corner labels and the scale bar at the top and the
// bottom), as fractions of the picture's width (left, right) and height (top, bottom).
struct Inset {
  double left = 0, right = 0, top = 0, bottom = 0;
};

// The camera for `view` and an image of width x height. `framing` is the box whose fractions
// `center` refers to and that sets the scale: with `zoom Z` its longest edge (image height =
// 2 max(Lx, Ly, Lz) / Z, as in `dump image`; a triclinic cell's bounding box), with `zoom fit`
// or `zoom box` its corners (a triclinic cell's own) fill the picture, and so do the corners of
// `drawn` (the particles' bounds, radii included: atoms of a shrink-wrapped box stick out of it).
// The caller picks `framing`: the simulation box, or the particle bounds (`zoom fit`, no box).
// `fit` and `box` fit those corners into the picture less `overlays`, centred in what is left;
// `zoom Z` and an explicit camera ignore it (the user set their scale).
OSAO_EXPORT Camera make_camera(const ViewSettings& view, const Box& framing, int width, int height,
                               const Bounds* drawn = nullptr, const Inset& overlays = {});

}  // namespace osao
