#pragma once
// The renderer: draws a mesh deformed on the GPU by a weight matrix, a cage wireframe with vertex
// handles, an optional weight heatmap, a ground grid and a gradient background. One implementation
// for both context backends (context.h); it only needs a current OpenGL >= 4.1 core context.
//
// Per-frame flow, and the file (render/) that does each step; one Renderer, its state in
// Renderer::Impl (renderer_internal.h):
//  1. set_weights: upload W once per bind (sparse pairs or dense rows)   deform_pass.cpp
//  2. set_controls: upload C every frame (and O, set_vertex_offsets)     deform_pass.cpp
//  3. draw / render_image: renderer.cpp runs the frame (update_deformation, then draw), owns the
//     GL objects, the offscreen target and the read-backs:
//     a. deform pass: transform feedback W * C (+ O) -> positions, heat  deform_pass.cpp
//     b. normals pass: transform feedback -> deformed vertex normals     normals_pass.cpp
//     c. background, then the shaded (or heatmap) mesh draw              renderer.cpp, mesh_pass.cpp
//        or, with materials (set_materials), the material draw            material_pass.cpp
//     d. overlays: grid, wireframe, cage lines, handles                  overlays.cpp
//  On software rasterisers an upload that moves only some controls of a sparse W makes a and b
//  partial updates over the vertices it reaches (and their neighbours)   partial_updates.cpp
//
// Skinning by the weight matrix (the central idea of cagewarp): deformed = W * C.
//  - set_weights(W) uploads W ONCE per bind. Sparse W (e.g. W.top_k(K), any K) becomes a texture
//    buffer of (control index, weight) pairs plus a per-vertex (offset, count) attribute; dense W
//    becomes a row-major float texture buffer (rows = vertices).
//  - set_controls(C) uploads only C (#controls rows, a texture buffer padded to RGBA32F, which
//    llvmpipe fetches much faster than RGB32F; any number of controls fits: cage vertices, Green
//    coordinates' face terms, lattice points...).
//  - Each frame a transform-feedback pass evaluates sum_j W_ij C_j per vertex into a position buffer;
//    a second transform-feedback pass computes smooth area-weighted vertex normals of the DEFORMED
//    surface from each vertex's incident triangles, stored as fans of neighbours so each neighbour
//    is fetched once (same formula as cw::vertex_normals); the draw passes read both buffers. So
//    normals always match the deformed shape, and the deformed positions can be read back
//    (read_back_deformed_positions) exactly as the GPU drew them.
//  - Non-linear deformers (twist, bend, ...): call set_deformed_positions(V), which binds W = identity
//    (sparse, K = 1: one fetch per vertex) once and then uploads V as C.
//  - Partial updates (llvmpipe): when an upload changes only some controls of a sparse W (a drag, a few
//    CPU-moved vertices through the identity), only the vertices whose rows use them are re-deformed
//    and only their and their neighbours' normals recomputed; anything else is one full pass.
//
// Lighting: soft key light + cool fill + rim, hemispheric ambient, in view space; back faces (open
// meshes, or all meshes with cull_closed_back_faces off) get a red tint that shows inside-out regions.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/weights/weight_matrix.h"
#include "render/camera.h"
#include "render/colormap.h"
#include "render/image.h"

namespace cw {

struct MeshMaterials;

struct RenderStyle {
  bool show_mesh = true;
  bool show_cage = true;       // cage wireframe (hidden edges drawn faintly)
  bool show_handles = true;    // cage vertex handles
  bool show_grid = true;       // ground grid under the mesh
  bool show_wireframe = false; // mesh edges over the shading
  bool show_heatmap = false;   // colour the mesh by heatmap values (see set_heatmap_column)
  // The mesh's own materials (set_materials) instead of clay. A shown heatmap replaces both.
  bool show_materials = true;
  // Skip back faces when the mesh is closed (they are hidden unless the deformation folds the
  // surface; halves the rasteriser's work). false: draw them, tinted red where inside-out.
  bool cull_closed_back_faces = true;
  Colormap colormap = Colormap::Viridis;
  float handle_size = 7.0f;    // handle diameter in pixels (scaled by pixel_scale)
  float pixel_scale = 1.0f;    // HiDPI factor for line widths / handle sizes
  glm::vec3 mesh_color{0.80f, 0.76f, 0.70f};   // clay
  glm::vec3 cage_color{0.20f, 0.55f, 0.95f};
  glm::vec3 handle_color{0.95f, 0.95f, 0.98f};
  glm::vec3 selected_color{1.00f, 0.55f, 0.10f};
  glm::vec3 hovered_color{1.00f, 0.85f, 0.30f};
  glm::vec3 background_top{0.30f, 0.33f, 0.38f};
  glm::vec3 background_bottom{0.12f, 0.13f, 0.15f};
};

// Wall time of each pass of the last frame, measured with glFinish before and after each pass (so
// only meaningful with pass timing on; it serialises the GPU and slows the frame). Milliseconds.
struct PassTimes {
  double deform_ms = 0;      // transform feedback: W * C
  double normals_ms = 0;     // transform feedback: deformed vertex normals
  double clear_ms = 0;       // clear + background gradient
  double mesh_ms = 0;        // the shaded mesh draw
  double overlays_ms = 0;    // grid, wireframe, cage lines, handles
  // The mesh pass copied the static layer and drew only the triangles the moving controls reach
  // (software rasterisers, multisampling off: see render/static_layer.cpp). Set whatever the timing.
  bool static_layer = false;
};

class Renderer {
 public:
  // Requires a current OpenGL >= 4.1 core context (OffscreenContext or WindowContext). Loads and
  // compiles shaders/ (via cw::resource_path); throws cw::Error naming the shader file and the GL log
  // on a compile/link failure, or the version when the context is too old.
  Renderer();
  ~Renderer();  // releases GL objects; the context must still be current
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // ---- geometry --------------------------------------------------------------------------------
  // Uploads topology (fan-triangulated polygons) and rest positions. Until set_weights is called the
  // mesh is drawn at rest (identity weights). Clears weights, heatmap values, materials and selection
  // of the previous mesh. Throws cw::Error (mesh.path) on an invalid mesh.
  void set_mesh(const Mesh& mesh);
  int num_vertices() const;
  // Materials of the mesh given to set_mesh (core/io/mesh_materials.h): each face drawn with its base
  // colour factor times its base colour texture at the mesh's UVs (TEXCOORD_0), faces without a
  // material in clay, while style().show_materials is on and no heatmap is shown. Deformed through the
  // same W * C passes. Textures are uploaded once, here (sRGB, mipmapped); an empty `materials` clears
  // them, as set_mesh does. Throws cw::Error (mesh.path) when the mesh's vertex or face count or
  // materials.face_material differ from set_mesh's mesh.
  void set_materials(const Mesh& mesh, const MeshMaterials& materials);
  bool has_materials() const;

  // Uploads W (rows must equal the mesh's vertex count). Call once per bind. Controls are reset to
  // zero until set_controls. Throws cw::Error on a shape mismatch.
  void set_weights(const WeightMatrix& W);
  // Per frame: C is #W.cols x 3. Throws cw::Error on a shape mismatch.
  void set_controls(const Eigen::MatrixXd& C);
  // Per-vertex offsets O (#V x 3) added to W * C: deformed = W * C + O. A truncated W_K with
  // O = W * C0 - W_K * C0 draws W * C0 exactly and errs only by the truncated part of C - C0
  // (the editor's drag frames on big dense bindings). Cleared by set_weights, set_deformed_positions
  // and an empty O. Throws cw::Error on a shape mismatch or non-finite values.
  void set_vertex_offsets(const Eigen::MatrixXd& O);
  // For non-linear deformers / precomputed positions (#V x 3): identity W (bound once) + C = V.
  void set_deformed_positions(const Eigen::MatrixXd& V);
  // Bytes of GPU memory used by the current W.
  std::size_t weight_gpu_bytes() const;

  // Cage wireframe and handles (positions are drawn as given: pass the posed cage).
  void set_cage(const Eigen::MatrixXd& cage_V, const Polygons& cage_F);
  void set_cage_positions(const Eigen::MatrixXd& cage_V);  // same vertex count as set_cage
  void clear_cage();

  // Handles drawn in selected_color / hovered_color. Out-of-range indices are ignored.
  void set_selected_handles(const std::vector<int>& indices);
  void set_hovered_handle(int index);  // -1 = none
  // Handles not drawn at all (the editor's hidden handles); their cage lines stay.
  void set_hidden_handles(const std::vector<int>& indices);

  // Heatmap of column `column` of the current W (a control's influence), mapped through the
  // colormap over [lo, hi] (defaults: [0, max of the column], or [min, max] when it has negative
  // values). -1 turns the heatmap values off. Sets style().show_heatmap accordingly.
  void set_heatmap_column(int column);
  // Arbitrary per-vertex scalar (#V) mapped over [lo, hi].
  void set_heatmap_values(const Eigen::VectorXd& values, double lo, double hi);
  // Range used by the current heatmap (for the editor's legend).
  void heatmap_range(double& lo, double& hi) const;

  RenderStyle& style();
  const RenderStyle& style() const;

  // ---- drawing ---------------------------------------------------------------------------------
  // Runs the GPU deformation if controls/weights changed, then clears and draws everything into the
  // currently bound framebuffer (0 = the window), viewport (0, 0, width, height) in pixels.
  // Leaves program 0, vertex array 0, blending off and depth test on (ImGui sets its own state).
  void draw(const Camera& camera, int width, int height);
  // Same into the viewport (x, y, width, height) of the bound framebuffer (GL pixels, origin at the
  // bottom left); clear and drawing stay inside it (scissor), e.g. for side-by-side comparison views.
  void draw(const Camera& camera, int x, int y, int width, int height);
  // Draws into an internal framebuffer object (colour + depth, 4x MSAA resolved; fixed so output
  // is deterministic) and reads the pixels back. Leaves framebuffer 0 bound afterwards.
  Image render_image(const Camera& camera, int width, int height);
  // MSAA samples of the internal framebuffer (default 4, clamped to the GPU's maximum; 0 = none).
  void set_offscreen_samples(int samples);
  // Multisample rasterisation when drawing into a multisampled framebuffer (default on). Off, every
  // pixel is covered and shaded once (aliased edges), which halves the raster cost on llvmpipe: the
  // editor turns it off while a drag is live and back on for the still frame. Off on a software
  // rasteriser, frames that move only the controls of the frame before reuse a static layer of the
  // triangles those controls cannot reach (render/static_layer.cpp).
  void set_multisample(bool on);
  // True when every triangle edge is shared with its opposite (closed, consistently oriented).
  bool mesh_is_closed() const;
  // True on a software rasteriser (llvmpipe, softpipe): vertex work runs on the calling CPU thread.
  bool software_rasterizer() const;
  // render_image without the read-back: draws into the internal framebuffer only (benchmarks,
  // warming up). Leaves framebuffer 0 bound afterwards.
  void render_offscreen(const Camera& camera, int width, int height);

  // Profiling (benchmarks): with timing on, every pass is bracketed by glFinish and timed.
  void set_pass_timing(bool on);
  const PassTimes& last_pass_times() const;

  // ---- read-back -------------------------------------------------------------------------------
  // GPU-deformed positions / normals (#V x 3) from the transform-feedback buffers (runs the
  // deformation pass first if needed).
  Eigen::MatrixXf read_back_deformed_positions();
  Eigen::MatrixXf read_back_deformed_normals();
  // Per-vertex heatmap values the GPU computed for set_heatmap_column (W's column; 0 when none).
  Eigen::VectorXf read_back_heat_column();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cw
