#version 410 core
// Cage vertex handles as screen-space discs: one instance per handle, 4-vertex strip.
uniform samplerBuffer u_points;  // RGB32F
uniform mat4 u_view_projection;
uniform vec2 u_viewport;         // pixels
uniform float u_size;            // diameter in pixels

layout(location = 0) in float a_state;  // per instance: 0 normal, 1 selected, 2 hovered, -1 hidden

out vec2 v_offset_pixels;
flat out float v_state;

void main() {
  vec4 c = u_view_projection * vec4(texelFetch(u_points, gl_InstanceID).xyz, 1.0);
  vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1)) * 2.0 - 1.0;
  float radius = 0.5 * u_size * (a_state > 0.5 ? 1.35 : 1.0) + 1.0;
  v_offset_pixels = corner * radius;
  c.xy += corner * radius * 2.0 / u_viewport * c.w;
  c.z -= 0.002 * c.w;
  v_state = a_state;
  gl_Position = a_state < -0.5 ? vec4(0.0, 0.0, 2.0, 1.0) : c;  // hidden: outside the clip volume
}
