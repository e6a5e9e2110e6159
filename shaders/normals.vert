#version 410 core
// Transform-feedback pass 2: area-weighted normal of the DEFORMED surface at each vertex,
// n_i = normalize(sum over incident triangles (i, b, c) of (p_b - p_i) x (p_c - p_i)) — the same
// formula as cw::vertex_normals, evaluated on the positions written by deform.vert. The incident
// triangles come as fans of neighbours (runs q0 q1 ... separated by -1; consecutive entries of a run
// are the triangle (i, q_k, q_k+1)), so each neighbour position is fetched once.
uniform samplerBuffer u_positions;  // RGBA32F, deformed positions
uniform isamplerBuffer u_ring;      // R32I, fan runs

layout(location = 0) in ivec2 a_ring_span;  // (offset, count) into u_ring

out vec4 tf_normal;

void main() {
  vec3 p = texelFetch(u_positions, gl_VertexID).xyz;
  vec3 n = vec3(0.0);
  vec3 previous = vec3(0.0);  // edge to the previous run entry; zero at a run start (adds nothing)
  for (int k = 0; k < a_ring_span.y; ++k) {
    int q = texelFetch(u_ring, a_ring_span.x + k).x;
    vec3 edge = q >= 0 ? texelFetch(u_positions, q).xyz - p : vec3(0.0);
    n += cross(previous, edge);
    previous = edge;
  }
  float len = length(n);
  tf_normal = vec4(len > 0.0 ? n / len : vec3(0.0), 0.0);
}
