#version 410 core
// The static layer's copy (render/static_layer.cpp): colour and depth of the layer texel under this
// pixel, so the triangles drawn after it are depth-tested as if the whole mesh had been drawn.
uniform sampler2D u_layer_color;
uniform sampler2D u_layer_depth;
uniform ivec2 u_origin;  // the viewport's origin in framebuffer pixels
out vec4 frag_color;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy) - u_origin;
  frag_color = texelFetch(u_layer_color, p, 0);
  gl_FragDepth = texelFetch(u_layer_depth, p, 0).r;
}
