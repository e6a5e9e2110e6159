#pragma once
// Animated glTF 2.0 export (.glb binary, or .gltf with an embedded base64 buffer), through tinygltf.
//
// Morph-target animation (any deformation): one primitive with the base mesh (rest positions, smooth
// vertex normals, TEXCOORD_0 when the mesh has UVs; vertices split where OBJ corners differ in UV),
// one morph target per sampled frame k holding POSITION (and NORMAL) displacements frame_k - base
// (accessor min/max set), and an animation on the node's "weights" with input = frame times and
// output = one-hot weight vectors, so at t_k exactly target k has weight 1 (LINEAR between frames
// blends neighbouring frames; STEP holds each frame).
//
// Skinned animation (linear blend skinning): the rest mesh, a skin whose joints are a node hierarchy
// (rest translation/rotation per joint), inverse bind matrices = inverse global rest transforms,
// JOINTS_0 (uint8, or uint16 beyond 255 joints) / WEIGHTS_0 (float, top-4, normalised) and one rotation
// channel per joint (local rotation = rest rotation * pose rotation at each time).
//
// Cage skin (a cage-pose animation as a skin): the rest mesh, one root node with one child joint per
// cage vertex (translation = rest cage vertex, no rotation), inverse bind matrices = translation by
// minus the rest vertex, JOINTS_n / WEIGHTS_n (n = influences / 4; uint8 up to 256 joints, else uint16)
// and one translation channel per joint (the posed cage vertex at each time). The mesh then moves
// by v + sum_j w_j (c'_j - c_j); the weights come from core/animation/skin_weight_fit.
//
// Errors (cw::Error naming the output path): an extension other than .glb/.gltf, times not strictly
// increasing or non-finite, a frame whose vertex count differs from the mesh, non-finite positions,
// weights that do not match the mesh/skeleton, an unwritable file. Files are written atomically.
// A glTF source mesh keeps its materials, textures and images: one primitive per material, all
// sharing the vertex attributes and morph targets.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/animation/linear_blend_skinning.h"
#include "core/animation/skin_weight_fit.h"
#include "core/geometry/mesh.h"

namespace cw {

struct MorphExportOptions {
  bool step = false;     // STEP instead of LINEAR weight interpolation
  bool normals = true;   // NORMAL on the base and per target
  std::string name = "cagewarp";
};

// Bytes of a .glb (binary) or .gltf file. frames[k] is #V x 3 at times[k].
std::string format_morph_animation(const Mesh& base, const std::vector<double>& times,
                                   const std::vector<Eigen::MatrixXd>& frames, bool binary,
                                   const MorphExportOptions& options = {}, const std::string& path = "");
void write_morph_animation(const std::string& path, const Mesh& base, const std::vector<double>& times,
                           const std::vector<Eigen::MatrixXd>& frames, const MorphExportOptions& options = {});

struct SkinnedAnimation {
  Skeleton skeleton;
  Eigen::MatrixXd weights;                          // #V x #joints, rows sum to 1, <= 4 non-zeros used
  std::vector<double> times;                        // strictly increasing
  std::vector<std::vector<Eigen::Quaterniond>> poses;  // per time: local pose rotation per joint
  bool step = false;
  std::string name = "cagewarp";
};

std::string format_skinned_animation(const Mesh& mesh, const SkinnedAnimation& animation, bool binary,
                                     const std::string& path = "");
void write_skinned_animation(const std::string& path, const Mesh& mesh, const SkinnedAnimation& animation);

// At most this many joints in a cage skin (JOINTS_n as unsigned short).
constexpr int kMaxCageSkinJoints = 65535;

struct CageSkinAnimation {
  Eigen::MatrixXd rest_joints;                  // #J x 3: the rest cage vertices
  std::vector<Eigen::MatrixXd> joint_positions;  // per time: #J x 3 posed cage vertices
  SkinInfluences influences;                     // #V x K, K a multiple of 4
  std::vector<double> times;                     // strictly increasing
  bool step = false;
  std::string name = "cagewarp";
};

// Errors as above, plus more than kMaxCageSkinJoints joints, K not a positive multiple of 4, a joint
// index out of range, negative or non-finite weights.
std::string format_cage_skin_animation(const Mesh& mesh, const CageSkinAnimation& animation, bool binary,
                                       const std::string& path = "");
void write_cage_skin_animation(const std::string& path, const Mesh& mesh, const CageSkinAnimation& animation);

// Top-4 joints and weights per vertex as written to JOINTS_0 / WEIGHTS_0 (float-normalised):
// joints #V x 4 (unused slots joint 0, weight 0), weights #V x 4.
void top4_influences(const Eigen::MatrixXd& weights, Eigen::MatrixXi& joints, Eigen::MatrixXf& top_weights);

}  // namespace cw
