// Local lighting of `dump image`, in view space (x right, y up, z towards the camera):
// a key, a fill and a back light, diffuse plus a Blinn-Phong highlight of the key light.
uniform vec3 key_dir;   // unit vectors towards the lights
uniform vec3 fill_dir;
uniform vec3 back_dir;
uniform vec3 key_half;  // normalize(key_dir + view direction)
uniform vec3 light_strength;  // key, fill, back
uniform float shiny;  // `shiny` S: dump image's highlight, exponent 16 S and intensity S

vec3 local_lighting(vec3 base, vec3 n) {
  float key = max(dot(n, key_dir), 0.0);
  float fill = max(dot(n, fill_dir), 0.0);
  float back = max(dot(n, back_dir), 0.0);
  float facing = max(dot(n, key_half), 0.0);
  // One pow, not one per case: llvmpipe evaluates every side of a choice.
  float highlight = shiny > 0.0 ? pow(facing, 16.0 * shiny) * shiny : 0.0;
  float specular = highlight * light_strength.x;
  vec3 diffuse =
      base * (light_strength.x * key + light_strength.y * fill + light_strength.z * back);
  return diffuse + vec3(specular);
}
