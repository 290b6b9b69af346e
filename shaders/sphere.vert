// One point sprite per sphere, sized to cover the sphere's projection.
layout(location = 0) in vec4 sphere;  // centre xyz, radius w (world units)
layout(location = 1) in uint rgba;    // packed colour

uniform mat4 view;
uniform mat4 projection;
uniform float focal_pixels;  // perspective: pixels per unit of tan(angle); ortho: pixels per unit
uniform bool perspective;

flat out vec3 center_view;
flat out float radius;
flat out uint color;

void main() {
  vec4 c = view * vec4(sphere.xyz, 1.0);
  center_view = c.xyz;
  radius = sphere.w;
  color = rgba;
  gl_Position = projection * c;
  float r_pixels;
  if (perspective) {
    // The far side of the silhouette lies at most tan(a + b) - tan(a) from the projected centre,
    // a the centre's angle off the axis and b the sphere's angular radius.
    float d = length(c.xyz);
    float z = max(-c.z, 1e-6);
    float b = asin(min(radius / d, 0.999));
    float a = acos(clamp(z / d, -1.0, 1.0));
    r_pixels = focal_pixels * (tan(min(a + b, 1.5)) - tan(a));
    if (radius >= d || -c.z <= radius) r_pixels = 4096.0;  // the eye is inside or at the sphere
  } else {
    r_pixels = focal_pixels * radius;
  }
  // One pixel of margin on each side: pixel centres, not sprite edges, decide coverage.
  gl_PointSize = 2.0 * r_pixels + 2.0;
}
