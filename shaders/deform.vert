#version 410 core
// Transform-feedback pass 1: deformed position of each mesh vertex, p_i = sum_j W_ij C_j (+ o_i).
// Sparse W: per-vertex span (offset, count) of texels, each holding two (control index, weight)
// pairs, an odd row padded with (0, 0) (any K; K = 1 is the identity path used for CPU-deformed
// positions). Dense W: row-major floats, one row of #controls per vertex. Also outputs W_ic for the heatmap column c (0 when c < 0).
// C and the output are vec4 (w unused): llvmpipe fetches RGBA32F texels several times faster than RGB32F.
uniform int u_dense;               // 0 = sparse pairs, 1 = dense rows
uniform int u_num_controls;
uniform int u_heat_column;         // -1 = none
uniform samplerBuffer u_controls;  // RGBA32F, #controls
uniform samplerBuffer u_pairs;     // RGBA32F (index, weight, index, weight)
uniform samplerBuffer u_dense_w;   // R32F, #vertices * #controls
uniform int u_has_offsets;         // 1: add u_offsets (Renderer::set_vertex_offsets)
uniform samplerBuffer u_offsets;   // RGBA32F, #vertices

layout(location = 0) in ivec2 a_span;  // sparse: (offset, count) of texels in u_pairs

out vec4 tf_position;
out float tf_heat;

void main() {
  vec3 p = vec3(0.0);
  float heat = 0.0;
  if (u_dense == 0) {
    // Two loops so that the common case (no heatmap) does not pay for the column test per weight.
    if (u_heat_column < 0) {
      for (int k = 0; k < a_span.y; ++k) {
        vec4 pair = texelFetch(u_pairs, a_span.x + k);
        p += pair.y * texelFetch(u_controls, int(pair.x)).xyz + pair.w * texelFetch(u_controls, int(pair.z)).xyz;
      }
    } else {
      for (int k = 0; k < a_span.y; ++k) {
        vec4 pair = texelFetch(u_pairs, a_span.x + k);
        int i = int(pair.x), j = int(pair.z);
        p += pair.y * texelFetch(u_controls, i).xyz + pair.w * texelFetch(u_controls, j).xyz;
        heat += (i == u_heat_column ? pair.y : 0.0) + (j == u_heat_column ? pair.w : 0.0);  // padding adds 0
      }
    }
  } else {
    int base = gl_VertexID * u_num_controls;
    for (int j = 0; j < u_num_controls; ++j) p += texelFetch(u_dense_w, base + j).x * texelFetch(u_controls, j).xyz;
    if (u_heat_column >= 0) heat = texelFetch(u_dense_w, base + u_heat_column).x;
  }
  if (u_has_offsets != 0) p += texelFetch(u_offsets, gl_VertexID).xyz;
  tf_position = vec4(p, 1.0);
  tf_heat = heat;
}
