#pragma once
// Polygon mesh with optional per-corner UVs and normals, as read from OBJ or glTF.
// Positions V (#V x 3, double). Faces F are polygons of indices into V, counter-clockwise seen from
// outside. FUV / FN are either empty or have exactly F's shape and index into UV / N.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace cw {

using Polygons = std::vector<std::vector<int>>;

struct GltfSource;  // the parsed glTF a mesh came from, or an OBJ's MTL materials (gltf_io.h); kept for export

struct Mesh {
  Eigen::MatrixXd V;   // #V x 3 positions
  Polygons F;          // polygon faces into V
  Eigen::MatrixXd UV;  // #UV x 2 texture coordinates (may be empty), OBJ convention: v = 0 at the image bottom
  Polygons FUV;        // per-corner indices into UV (empty or same shape as F)
  Eigen::MatrixXd N;   // #N x 3 normals (may be empty)
  Polygons FN;         // per-corner indices into N (empty or same shape as F)
  std::shared_ptr<const GltfSource> gltf;  // non-null when loaded from .gltf/.glb (blocks non-empty), or
                                           // from an OBJ with materials (material-only: no blocks)
  std::string path;                        // file it was loaded from (for messages)

  int num_vertices() const { return static_cast<int>(V.rows()); }
  int num_faces() const { return static_cast<int>(F.size()); }
};

// Fan triangulation of polygon faces: #T x 3.
Eigen::MatrixXi triangulate(const Polygons& F);

// Axis-aligned bounds and diagonal length of a point set (#P x 3).
Eigen::Vector3d bbox_min(const Eigen::MatrixXd& P);
Eigen::Vector3d bbox_max(const Eigen::MatrixXd& P);
double bbox_diagonal(const Eigen::MatrixXd& P);
// The bounding box's longest axis (the first of equal ones) and the segment along it through the box
// centre, from the box's low side to its high side: the default line of bone chains and polylines.
struct AxisSegment {
  int axis = 0;
  Eigen::Vector3d start, end;
};
AxisSegment longest_axis_segment(const Eigen::MatrixXd& P);

// Area-weighted per-vertex normals of the triangulated faces (#V x 3, unit length, zero for isolated vertices).
Eigen::MatrixXd vertex_normals(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T);

// Throws cw::Error("<path>: ...") when V has NaN/Inf, when the mesh is empty, or an index is out of range.
void check_mesh(const Mesh& mesh);

}  // namespace cw
