// One camera-facing quad (two triangles, six vertices) per sphere, just covering its silhouette.
// Spheres are pulled from a buffer by gl_VertexID: five words each, as struct Sphere packs them.
layout(std430, binding = 0) readonly buffer Spheres { float spheres[]; };
// With occlusion culling: per sphere the pixels where it may be in front (x0 | y0 << 16, then
// x1 | y1 << 16, inclusive), from OcclusionCuller::rects. The quad is clipped to them: on dense
// data most of a kept sphere's quad lies behind its neighbours, and llvmpipe would run the
// fragment shader there all the same (it writes gl_FragDepth: no early depth test).
layout(std430, binding = 1) readonly buffer Rects { uint rects[]; };
uniform bool clip_to_rects;
uniform vec2 pixel_to_view_scale;  // window position to view-space xy (impostor.glsl's)
uniform vec2 pixel_to_view_offset;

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
    if (clip_to_rects) {
      // The rectangle's edges in window coordinates are x0 and x1 + 1 (pixel centres at + 0.5);
      // clamping the corners of an axis-aligned quad gives its intersection with them.
      uint lo = rects[2 * i], hi = rects[2 * i + 1];
      vec2 lo_view = vec2(float(lo & 0xffffu), float(lo >> 16)) * pixel_to_view_scale +
                     pixel_to_view_offset;
      vec2 hi_view = vec2(float((hi & 0xffffu) + 1u), float((hi >> 16) + 1u)) *
                         pixel_to_view_scale + pixel_to_view_offset;
      p.xy = clamp(p.xy, lo_view, hi_view);
    }
  }
  gl_Position = projection * vec4(p, 1.0);
}
