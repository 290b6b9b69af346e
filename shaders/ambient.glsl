// Object-space ambient occlusion: the ambient factor from the density volume, a 3D texture with
// trilinear filtering (repeating on periodic axes, clamped onto an empty border elsewhere).
uniform sampler3D density;
uniform vec3 density_scale;   // world position to texture coordinate: p * scale + offset
uniform vec3 density_offset;
uniform mat4 view_to_texture; // the same from view space, for the fragment shader
uniform float ao_strength;
uniform float ao_offset;      // world units from the surface (fragment) or the rim (vertex)

float ambient_of(vec3 texture_coordinate) {
  float rho = textureLod(density, texture_coordinate, 0.0).r;
  return 1.0 - clamp(ao_strength * rho, 0.0, 1.0);
}

float ambient_at(vec3 world) { return ambient_of(world * density_scale + density_offset); }
