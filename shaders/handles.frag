#version 410 core
uniform float u_size;
uniform float u_alpha;
uniform vec3 u_color;
uniform vec3 u_selected_color;
uniform vec3 u_hovered_color;
in vec2 v_offset_pixels;
flat in float v_state;
out vec4 frag_color;
void main() {
  float radius = 0.5 * u_size * (v_state > 0.5 ? 1.35 : 1.0);
  float r = length(v_offset_pixels);
  float coverage = clamp(radius + 0.5 - r, 0.0, 1.0);
  if (coverage <= 0.0) discard;
  vec3 fill = v_state > 1.5 ? u_hovered_color : (v_state > 0.5 ? u_selected_color : u_color);
  float ring = min(1.5, 0.3 * radius);  // dark ring for contrast, thinner on tiny handles
  float outline = smoothstep(radius - ring - 0.5, radius - ring + 0.5, r);
  frag_color = vec4(mix(fill, vec3(0.08, 0.09, 0.11), outline), u_alpha * coverage);
}
