// One quad per ellipsoid, just covering its silhouette. Each ellipsoid is its volume-equivalent
// sphere (five words, as struct Sphere packs it: the AO passes read it as that sphere) and its
// shape: two vec4 (semi-axes a b c and a spare word, then the unit quaternion w x y z).
layout(std430, binding = 0) readonly buffer Spheres { float spheres[]; };
layout(std430, binding = 3) readonly buffer Shapes { vec4 shapes[]; };

uniform mat4 view;
uniform mat4 projection;
uniform bool perspective;

flat out vec3 center_view;
flat out mat3 to_unit;  // view-space offset from the centre to the unit sphere's coordinates
flat out float radius;  // of the volume-equivalent sphere
flat out uint color;
#if defined(AO_VERTEX) || defined(AO_VERTEX_CONES)
flat out vec3 ambient_plus;
flat out vec3 ambient_minus;
#endif
#if defined(AO_FRAGMENT_CONES) || defined(AO_VERTEX_CONES)
flat out vec3 center_world;
#endif
#ifdef AO_VERTEX_CONES
layout(std430, binding = 2) readonly buffer SphereAmbient { uint sphere_ambient[]; };
#endif

const vec2 corners[6] = vec2[](vec2(-1, -1), vec2(1, -1), vec2(1, 1), vec2(-1, -1), vec2(1, 1),
                               vec2(-1, 1));

// Body to world rotation of a unit quaternion (w, x, y, z), as LAMMPS's MathExtra::quat_to_mat.
mat3 rotation(vec4 q) {
  float w = q.x, x = q.y, y = q.z, z = q.w;
  return mat3(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y),
              2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x),
              2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y));
}

void main() {
  int i = gl_VertexID / 6;
  vec3 center = vec3(spheres[5 * i], spheres[5 * i + 1], spheres[5 * i + 2]);
  radius = spheres[5 * i + 3];
  color = floatBitsToUint(spheres[5 * i + 4]);
  vec3 shape = shapes[2 * i].xyz;
  mat3 world_axes = rotation(normalize(shapes[2 * i + 1]));  // columns: the body axes
  mat3 axes = mat3(view) * world_axes;                        // the same in view space
  // Unit sphere to view offsets: axes * diag(shape); to_unit is its inverse.
  mat3 stretch = mat3(axes[0] * shape.x, axes[1] * shape.y, axes[2] * shape.z);
  to_unit = transpose(mat3(axes[0] / shape.x, axes[1] / shape.y, axes[2] / shape.z));
  center_view = (view * vec4(center, 1.0)).xyz;
#if defined(AO_FRAGMENT_CONES) || defined(AO_VERTEX_CONES)
  center_world = center;
#endif
#ifdef AO_VERTEX
  // The paper's six fetches, at the surface's reach along each world axis plus the offset.
  for (int a = 0; a < 3; ++a) {
    vec3 along = vec3(world_axes[0][a] * shape.x, world_axes[1][a] * shape.y,
                      world_axes[2][a] * shape.z);
    vec3 axis = vec3(0.0);
    axis[a] = length(along) + ao_offset;
    ambient_plus[a] = ambient_at(center + axis);
    ambient_minus[a] = ambient_at(center - axis);
  }
#elif defined(AO_VERTEX_CONES)
  ambient_plus = unpackUnorm4x8(sphere_ambient[2 * i]).xyz;
  ambient_minus = unpackUnorm4x8(sphere_ambient[2 * i + 1]).xyz;
#endif
  vec2 corner = corners[gl_VertexID % 6];
  vec3 p;
  if (perspective) {
    // The bounding sphere's quad (sphere.vert's).
    float bound = max(shape.x, max(shape.y, shape.z));
    float d = length(center_view);
    if (d <= bound * 1.0001) {  // the eye may be inside: draw nothing
      gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
      return;
    }
    vec3 axis = center_view / d;
    vec3 u = normalize(abs(axis.y) < 0.99 ? cross(axis, vec3(0, 1, 0))
                                          : cross(axis, vec3(1, 0, 0)));
    vec3 v = cross(u, axis);
    float half_size = bound * d / sqrt(d * d - bound * bound);
    p = center_view + 1.01 * half_size * (corner.x * u + corner.y * v);
  } else {
    // The projected ellipse is L times the unit disc, L L^T = B the xy block of stretch
    // stretch^T; with L from Cholesky, L times the square [-1, 1]^2 is the smallest
    // parallelogram around it. A hair larger, as the spheres' quads.
    float bxx = dot(vec3(stretch[0].x, stretch[1].x, stretch[2].x),
                    vec3(stretch[0].x, stretch[1].x, stretch[2].x));
    float bxy = dot(vec3(stretch[0].x, stretch[1].x, stretch[2].x),
                    vec3(stretch[0].y, stretch[1].y, stretch[2].y));
    float byy = dot(vec3(stretch[0].y, stretch[1].y, stretch[2].y),
                    vec3(stretch[0].y, stretch[1].y, stretch[2].y));
    float l00 = sqrt(bxx), l10 = bxy / l00, l11 = sqrt(max(byy - l10 * l10, 0.0));
    p = center_view + vec3(1.01 * vec2(l00 * corner.x, l10 * corner.x + l11 * corner.y), 0.0);
  }
  gl_Position = projection * vec4(p, 1.0);
}
