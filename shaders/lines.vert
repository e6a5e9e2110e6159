#version 410 core
// Screen-space thick lines: one instance per edge (indices into u_points), a 4-vertex strip
// expanded perpendicular to the projected edge by half the width (+1 px for anti-aliasing).
uniform samplerBuffer u_points;  // RGB32F
uniform mat4 u_view_projection;
uniform vec2 u_viewport;         // pixels
uniform float u_width;           // pixels
uniform float u_depth_bias;      // NDC units toward the camera

layout(location = 0) in ivec2 a_edge;  // per instance

out float v_across_pixels;

void main() {
  vec4 c0 = u_view_projection * vec4(texelFetch(u_points, a_edge.x).xyz, 1.0);
  vec4 c1 = u_view_projection * vec4(texelFetch(u_points, a_edge.y).xyz, 1.0);
  float along = float(gl_VertexID & 1);
  float side = gl_VertexID < 2 ? -1.0 : 1.0;
  vec2 s0 = c0.xy / max(c0.w, 1e-6) * u_viewport;
  vec2 s1 = c1.xy / max(c1.w, 1e-6) * u_viewport;
  vec2 d = s1 - s0;
  vec2 dir = dot(d, d) > 1e-12 ? normalize(d) : vec2(1.0, 0.0);
  vec2 normal = vec2(-dir.y, dir.x);
  float half_extent = 0.5 * u_width + 1.0;
  vec4 c = mix(c0, c1, along);
  c.xy += normal * side * half_extent * 2.0 / u_viewport * c.w;
  c.z -= u_depth_bias * c.w;
  v_across_pixels = side * half_extent;
  gl_Position = c;
}
