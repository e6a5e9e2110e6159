// Shared helpers, included by fragment shaders. Shading is done in linear space with gamma 2
// (square / square root): close to sRGB and much cheaper than pow() on software rasterisers.
vec3 to_linear(vec3 c) { return c * c; }
vec3 to_display(vec3 c) { return sqrt(max(c, vec3(0.0))); }
// The exact sRGB encoding (IEC 61966-2-1), for colours that came in as sRGB (material textures).
vec3 to_srgb(vec3 c) {
  c = clamp(c, 0.0, 1.0);
  return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
}
