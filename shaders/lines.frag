#version 410 core
uniform vec4 u_color;
uniform float u_width;
in float v_across_pixels;
out vec4 frag_color;
void main() {
  float coverage = clamp(0.5 * u_width + 0.5 - abs(v_across_pixels), 0.0, 1.0);
  frag_color = vec4(u_color.rgb, u_color.a * coverage);
}
