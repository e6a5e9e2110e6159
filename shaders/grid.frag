#version 410 core
// Anti-aliased grid lines (minor every u_spacing, major every 5), fading with distance, plus a soft
// contact shadow under the mesh.
uniform vec3 u_center;
uniform float u_extent;
uniform float u_spacing;
uniform float u_shadow_radius;
in vec2 v_plane;
out vec4 frag_color;

float grid_line(vec2 coord, float width) {
  vec2 w = fwidth(coord);
  vec2 g = abs(fract(coord - 0.5) - 0.5) / max(w, vec2(1e-6));
  return 1.0 - clamp(min(g.x, g.y) - width + 1.0, 0.0, 1.0);
}

void main() {
  vec2 rel = v_plane - u_center.xz;
  float r = length(rel) / u_extent;
  float fade = 1.0 - smoothstep(0.35, 1.0, r);
  float minor = grid_line(v_plane / u_spacing, 0.5);
  float major = grid_line(v_plane / (5.0 * u_spacing), 0.9);
  float lines = max(0.35 * minor, 0.75 * major) * fade;
  float shadow = 0.45 * (1.0 - smoothstep(0.0, 1.0, length(rel) / u_shadow_radius));
  vec3 line_color = vec3(0.62, 0.65, 0.70);
  float alpha = max(lines, shadow);
  vec3 color = mix(vec3(0.0), line_color, lines / max(alpha, 1e-4));
  frag_color = vec4(color, alpha);
}
