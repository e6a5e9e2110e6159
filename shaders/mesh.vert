#version 410 core
// Draw pass: the mesh from the transform-feedback buffers (deformed positions and normals).
// HEATMAP (defined by the renderer for its heatmap variant) adds the per-vertex heat value.
uniform mat4 u_view;
uniform mat4 u_projection;

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
#ifdef HEATMAP
layout(location = 2) in float a_heat;
#endif

out vec3 v_view_position;
out vec3 v_view_normal;
#ifdef HEATMAP
out float v_heat;
#endif

void main() {
  vec4 view_position = u_view * vec4(a_position, 1.0);
  v_view_position = view_position.xyz;
  v_view_normal = mat3(u_view) * a_normal;  // the view matrix is a rigid motion
#ifdef HEATMAP
  v_heat = a_heat;
#endif
  gl_Position = u_projection * view_position;
}
