// One quad per ellipsoid, just covering its silhouette (ellipsoid.glsl: what its buffers hold).
layout(std430, binding = 0) readonly buffer Spheres { float spheres[]; };
layout(std430, binding = 3) readonly buffer Shapes { vec4 shapes[]; };

uniform mat4 view;
uniform mat4 projection;
uniform bool perspective;

flat out vec3 center_view;
flat out mat3 to_unit;  // view-space offset from the centre to the unit sphere's coordinates
flat out uint id;       // (index + 1) | 0x80000000: shade.frag tells ellipsoids by the top bit

const vec2 corners[6] = vec2[](vec2(-1, -1), vec2(1, -1), vec2(1, 1), vec2(-1, -1), vec2(1, 1),
                               vec2(-1, 1));

void main() {
  int i = gl_VertexID / 6;
  vec3 center = vec3(spheres[5 * i], spheres[5 * i + 1], spheres[5 * i + 2]);
  id = (uint(i) + 1u) | 0x80000000u;
  vec3 shape = shapes[2 * i].xyz;
  mat3 stretch;
  ellipsoid_frame(mat3(view), rotation(normalize(shapes[2 * i + 1])), shape, stretch, to_unit);
  center_view = (view * vec4(center, 1.0)).xyz;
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
