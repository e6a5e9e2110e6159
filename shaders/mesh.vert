#version 410 core
// Draw pass: the mesh from the transform-feedback buffers (deformed positions and normals).
// HEATMAP (defined by the renderer for its heatmap variant) adds the per-vertex heat value.
// MATERIAL (the material variant, render/material_pass.cpp) draws corners split by UV instead: each
// names its mesh vertex, whose deformed position and normal are fetched from the same buffers.
uniform mat4 u_view;
uniform mat4 u_projection;

#ifdef MATERIAL
uniform samplerBuffer u_positions;  // RGBA32F views of the transform-feedback outputs
uniform samplerBuffer u_normals;
layout(location = 0) in int a_vertex;
layout(location = 1) in vec2 a_uv;  // glTF convention: (0, 0) is the image's top left
out vec2 v_uv;
#else
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
#endif
#ifdef HEATMAP
layout(location = 2) in float a_heat;
#endif

out vec3 v_view_position;
out vec3 v_view_normal;
#ifdef HEATMAP
out float v_heat;
#endif

void main() {
#ifdef MATERIAL
  vec3 a_position = texelFetch(u_positions, a_vertex).xyz;
  vec3 a_normal = texelFetch(u_normals, a_vertex).xyz;
  v_uv = a_uv;
#endif
  vec4 view_position = u_view * vec4(a_position, 1.0);
  v_view_position = view_position.xyz;
  v_view_normal = mat3(u_view) * a_normal;  // the view matrix is a rigid motion
#ifdef HEATMAP
  v_heat = a_heat;
#endif
  gl_Position = u_projection * view_position;
}
