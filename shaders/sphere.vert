// One camera-facing quad (two triangles, six vertices) per sphere, just covering its silhouette.
// Spheres are pulled from a buffer by gl_VertexID: five words each, as struct Sphere packs them.
layout(std430, binding = 0) readonly buffer Spheres { float spheres[]; };
uniform mat4 view;
uniform mat4 projection;
uniform bool perspective;

flat out vec3 center_view;
flat out float radius;
flat out uint id;  // index + 1 (0: no particle), as shade.frag reads it

const vec2 corners[6] = vec2[](vec2(-1, -1), vec2(1, -1), vec2(1, 1), vec2(-1, -1), vec2(1, 1),
                               vec2(-1, 1));

void main() {
  int i = gl_VertexID / 6;
  vec3 center = vec3(spheres[5 * i], spheres[5 * i + 1], spheres[5 * i + 2]);
  radius = spheres[5 * i + 3];
  id = uint(i) + 1u;
  center_view = (view * vec4(center, 1.0)).xyz;
  vec2 corner = corners[gl_VertexID % 6];
  vec3 p;
  if (perspective) {
    // A quad through the centre, facing the eye, circumscribing the tangent cone's circle.
    float d = length(center_view);
    if (d <= radius * 1.0001) {  // the eye is inside the sphere: draw nothing
      gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
      return;
    }
    vec3 axis = center_view / d;
    vec3 u = normalize(abs(axis.y) < 0.99 ? cross(axis, vec3(0, 1, 0)) : cross(axis, vec3(1, 0, 0)));
    vec3 v = cross(u, axis);
    float half_size = radius * d / sqrt(d * d - radius * radius);
    p = center_view + 1.01 * half_size * (corner.x * u + corner.y * v);
  } else {
    // A hair larger than the disc, so pixel centres on the rim are never lost to edge rules.
    p = center_view + vec3(1.01 * radius * corner, 0.0);
  }
  gl_Position = projection * vec4(p, 1.0);
}
