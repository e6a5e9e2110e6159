#version 410 core
// Transform-feedback pass 2: area-weighted normal of the DEFORMED surface at each vertex,
// n_i = normalize(sum over incident triangles (i, b, c) of (p_b - p_i) x (p_c - p_i)) — the same
// formula as cw::vertex_normals, evaluated on the positions written by deform.vert.
uniform samplerBuffer u_positions;  // RGB32F, deformed positions
uniform isamplerBuffer u_ring;      // RG32I, the other two corners (b, c) of each incident triangle

layout(location = 0) in ivec2 a_ring_span;  // (offset, count) into u_ring

out vec3 tf_normal;

void main() {
  vec3 p = texelFetch(u_positions, gl_VertexID).xyz;
  vec3 n = vec3(0.0);
  for (int k = 0; k < a_ring_span.y; ++k) {
    ivec2 bc = texelFetch(u_ring, a_ring_span.x + k).xy;
    n += cross(texelFetch(u_positions, bc.x).xyz - p, texelFetch(u_positions, bc.y).xyz - p);
  }
  float len = length(n);
  tf_normal = len > 0.0 ? n / len : vec3(0.0);
}
