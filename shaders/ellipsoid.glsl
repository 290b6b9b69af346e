// An ellipsoid's frame, for its visibility pass (ellipsoid.vert) and its shading (shade.frag).
// Each ellipsoid is its volume-equivalent sphere (five words, as struct Sphere packs it: the AO
// passes read it as that sphere) and its shape: two vec4 (semi-axes a b c and a spare word,
// then the unit quaternion w x y z).

// Body to world rotation of a unit quaternion (w, x, y, z), as LAMMPS's MathExtra::quat_to_mat.
mat3 rotation(vec4 q) {
  float w = q.x, x = q.y, y = q.z, z = q.w;
  return mat3(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y),
              2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x),
              2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y));
}

// From the world axes (columns: the body axes) and semi-axes: the view-space offsets of the
// unit sphere (`stretch`, axes times diag(shape)) and its inverse (`to_unit`).
void ellipsoid_frame(mat3 view3, mat3 world_axes, vec3 shape, out mat3 stretch,
                     out mat3 to_unit) {
  mat3 axes = view3 * world_axes;
  stretch = mat3(axes[0] * shape.x, axes[1] * shape.y, axes[2] * shape.z);
  to_unit = transpose(mat3(axes[0] / shape.x, axes[1] / shape.y, axes[2] / shape.z));
}
