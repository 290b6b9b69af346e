// Object-space ambient occlusion: the ambient factor from the density volume, a 3D texture with
// trilinear filtering (repeating on periodic axes, clamped onto an empty border elsewhere).
uniform sampler3D density;
uniform vec3 density_scale;   // world position to texture coordinate: p * scale + offset
uniform vec3 density_offset;
uniform float ao_strength;
uniform float ao_offset;      // world units from the surface (fragment) or the rim (vertex)

float ambient_at(vec3 world) {
  float rho = textureLod(density, world * density_scale + density_offset, 0.0).r;
  return 1.0 - clamp(ao_strength * rho, 0.0, 1.0);
}
