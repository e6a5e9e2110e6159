// Shared helpers, included by fragment shaders. Shading is done in linear space with gamma 2
// (square / square root): close to sRGB and much cheaper than pow() on software rasterisers.
vec3 to_linear(vec3 c) { return c * c; }
vec3 to_display(vec3 c) { return sqrt(max(c, vec3(0.0))); }
