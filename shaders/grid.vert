#version 410 core
// Ground quad at height u_ground, centred under the mesh, half size u_extent.
uniform mat4 u_view_projection;
uniform vec3 u_center;  // (x, ground y, z)
uniform float u_extent;
out vec2 v_plane;       // world xz
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1)) * 2.0 - 1.0;
  vec3 p = u_center + vec3(corner.x, 0.0, corner.y) * u_extent;
  v_plane = p.xz;
  gl_Position = u_view_projection * vec4(p, 1.0);
}
