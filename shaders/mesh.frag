#version 410 core
// Clay-like shading: warm key light, cool fill, rim, hemispheric ambient (lights fixed in view space
// so the model always reads well while orbiting). Back faces (inside-out regions) get a red tint.
// Optional heatmap: colormap of the normalised value with faint iso-lines every 0.1. The colormap
// is a lookup texture filled from cw::colormap (render/colormap.cpp), so CPU legend and GPU agree.
// The heatmap is a compile-time variant (HEATMAP): llvmpipe runs both sides of a branch, so a
// uniform-off heatmap block cost about half of this shader.
#include "common.glsl"

uniform vec3 u_albedo;          // linear mesh colour
#ifdef MATERIAL
// The face's material (core/io/mesh_materials.h): linear base colour factor times the base colour
// texture, an sRGB texture the GPU decodes to linear (and filters in linear); a 1x1 white one when the
// material has none. The result is encoded with the exact sRGB curve.
uniform vec4 u_base_color;
uniform sampler2D u_base_color_texture;
in vec2 v_uv;
#endif
uniform vec3 u_view_up;         // world +y in view space
#ifdef HEATMAP
uniform float u_colormap_row;   // v coordinate of the colormap's row in u_colormaps
uniform sampler2D u_colormaps;  // 256 x #maps, display RGB
uniform vec2 u_heat_range;      // lo, hi
#endif

in vec3 v_view_position;
in vec3 v_view_normal;
#ifdef HEATMAP
in float v_heat;
#endif

out vec4 frag_color;

void main() {
  vec3 n = v_view_normal;
  // Vertices without incident triangles have no normal: fall back to the facet normal (derivatives
  // taken outside the branch, where they are defined).
  vec3 facet = cross(dFdx(v_view_position), dFdy(v_view_position));
  if (dot(n, n) < 1e-12) n = facet;
  n = normalize(n);
  if (!gl_FrontFacing) n = -n;
  vec3 v = normalize(-v_view_position);

#ifdef MATERIAL
  vec3 albedo = u_base_color.rgb * texture(u_base_color_texture, v_uv).rgb;
#else
  vec3 albedo = u_albedo;
#endif
#ifdef HEATMAP
  {
    float t = (v_heat - u_heat_range.x) / max(u_heat_range.y - u_heat_range.x, 1e-12);
    albedo = to_linear(texture(u_colormaps, vec2(clamp(t, 0.0, 1.0) * (255.0 / 256.0) + 0.5 / 256.0, u_colormap_row)).rgb);
    float bands = t * 10.0;
    float d = abs(fract(bands + 0.5) - 0.5);
    float line = 1.0 - smoothstep(0.0, 1.5 * fwidth(bands), d);
    albedo *= 1.0 - 0.3 * line * step(0.0, t) * step(t, 1.0);
  }
#endif
  if (!gl_FrontFacing) albedo = mix(albedo, to_linear(vec3(0.75, 0.22, 0.25)), 0.65);

  const vec3 key_dir = normalize(vec3(-0.45, 0.65, 0.62));
  const vec3 fill_dir = normalize(vec3(0.75, 0.05, 0.45));
  const vec3 rim_dir = normalize(vec3(0.25, 0.45, -0.85));
  const vec3 key_color = vec3(1.00, 0.95, 0.88);
  const vec3 fill_color = vec3(0.55, 0.65, 0.85);
  const vec3 rim_color = vec3(0.85, 0.90, 1.00);

  float key = max((dot(n, key_dir) + 0.15) / 1.15, 0.0);  // slightly wrapped: soft terminator
  float fill = max(dot(n, fill_dir), 0.0);
  float facing = 1.0 - max(dot(n, v), 0.0);
  float rim = facing * facing * facing * max(dot(n, rim_dir) + 0.6, 0.0);
  vec3 h = normalize(key_dir + v);
  float s1 = max(dot(n, h), 0.0), s2 = s1 * s1, s4 = s2 * s2, s8 = s4 * s4, s32 = s8 * s8 * s8 * s8;
  float spec = s32 * s8 * 0.12;  // Blinn-Phong exponent 40 by repeated squaring

  float sky = 0.5 + 0.5 * dot(n, u_view_up);
  vec3 ambient = mix(vec3(0.16, 0.14, 0.13), vec3(0.34, 0.37, 0.42), sky);

  vec3 color = albedo * (ambient + 0.95 * key * key_color + 0.30 * fill * fill_color) +
               spec * key_color + 0.22 * rim * rim_color;
#ifdef MATERIAL
  frag_color = vec4(to_srgb(color), 1.0);
#else
  frag_color = vec4(to_display(color), 1.0);
#endif
}
