// Animated glTF export: frames re-read from the written file (tinygltf) match the deformed positions,
// every file passes the Khronos glTF validator, bad input is a clear error; the export-anim command.
#include <gtest/gtest.h>

#include "tests/test_meshes.h"
#include "tests/test_util.h"
#include <tiny_gltf.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/animation/animated_ffd.h"
#include "core/geometry/box_cage.h"
#include "core/coordinates/cage_binding.h"
#include "core/base/error.h"
#include "core/deformers/ffd_lattice.h"
#include "core/deformers/global_deformations.h"
#include "core/animation/gltf_animation_export.h"
#include "core/animation/linear_blend_skinning.h"
#include "core/io/gltf_io.h"
#include "core/io/obj_io.h"
#include "tests/gltf_fixtures.h"
#include "tests/gltf_reread.h"

using namespace cw;
using cw_test::make_bar;
namespace fs = std::filesystem;


static std::string out_dir() {
  const fs::path dir = fs::path(CAGEWARP_BUILD_DIR) / "test_output" / "gltf_animation";
  fs::create_directories(dir);
  return dir.string();
}

// Runs the validator on the files; returns its output, sets ok when every file has 0 errors.
static std::string validate(const std::vector<std::string>& files, bool& ok) {
  const cw_test::CommandResult r = cw_test::validate_gltf(files);
  ok = r.status == 0;
  return r.output;
}

using cw_test::read_accessor;
static tinygltf::Model load(const std::string& path) { return cw_test::load_gltf(path); }

// A twisting bar: frame k twists with k_twist = 0.6 * t.
static std::vector<Eigen::MatrixXd> twist_frames(const Mesh& mesh, const std::vector<double>& times) {
  std::vector<Eigen::MatrixXd> frames;
  for (double t : times) {
    TwistParams p;
    p.k = 0.6 * t;
    frames.push_back(twist(mesh.V, p));
  }
  return frames;
}

// Positions of animation frame k rebuilt from the file: base + sum_j w_kj * target_j, where w_k is the
// sampler output at input time t_k (what a viewer evaluates at t_k).
static Eigen::MatrixXd morph_frame_from_file(const tinygltf::Model& m, int k, double t_expected) {
  const tinygltf::Primitive& prim = m.meshes.at(0).primitives.at(0);
  const std::vector<double> base = read_accessor(m, prim.attributes.at("POSITION"));
  const tinygltf::AnimationSampler& s = m.animations.at(0).samplers.at(0);
  const std::vector<double> input = read_accessor(m, s.input);
  const std::vector<double> weights = read_accessor(m, s.output);
  const size_t K = prim.targets.size();
  EXPECT_EQ(weights.size(), K * input.size());
  EXPECT_NEAR(input.at(static_cast<size_t>(k)), t_expected, 1e-6);
  const size_t n = base.size() / 3;
  Eigen::MatrixXd P(static_cast<Eigen::Index>(n), 3);
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) P(static_cast<Eigen::Index>(i), c) = base[3 * i + static_cast<size_t>(c)];
  for (size_t j = 0; j < K; ++j) {
    const double w = weights[static_cast<size_t>(k) * K + j];
    if (w == 0) continue;
    const std::vector<double> d = read_accessor(m, prim.targets[j].at("POSITION"));
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) P(static_cast<Eigen::Index>(i), c) += w * d[3 * i + static_cast<size_t>(c)];
  }
  return P;
}

TEST(GltfAnimation, MorphFramesRereadMatchTheDeformedPositions) {
  const Mesh bar = make_bar(16, 8, 0.2, 2.0);
  const std::vector<double> times = {0.0, 0.25, 0.5, 1.0, 1.75};
  const std::vector<Eigen::MatrixXd> frames = twist_frames(bar, times);
  const std::string glb = out_dir() + "/morph.glb", gltf = out_dir() + "/morph.gltf";
  write_morph_animation(glb, bar, times, frames);
  MorphExportOptions step;
  step.step = true;
  write_morph_animation(gltf, bar, times, frames, step);
  const double tol = 1e-5 * bbox_diagonal(bar.V);
  for (const std::string& path : {glb, gltf}) {
    const tinygltf::Model m = load(path);
    ASSERT_EQ(m.meshes.size(), 1u);
    ASSERT_EQ(m.meshes[0].primitives[0].targets.size(), times.size());
    EXPECT_EQ(m.animations.at(0).channels.at(0).target_path, "weights");
    EXPECT_EQ(m.animations[0].samplers[0].interpolation, path == glb ? "LINEAR" : "STEP");
    const auto& pos = m.accessors.at(static_cast<size_t>(m.meshes[0].primitives[0].targets[2].at("POSITION")));
    EXPECT_EQ(pos.minValues.size(), 3u);
    EXPECT_EQ(pos.maxValues.size(), 3u);
    for (size_t k = 0; k < times.size(); ++k) {
      const Eigen::MatrixXd P = morph_frame_from_file(m, static_cast<int>(k), times[k]);
      ASSERT_EQ(P.rows(), bar.V.rows());
      EXPECT_LT((P - frames[k]).cwiseAbs().maxCoeff(), tol) << path << " frame " << k;
    }
  }
  bool ok = false;
  const std::string report = validate({glb, gltf}, ok);
  EXPECT_TRUE(ok) << report;
  EXPECT_NE(report.find("errors: 0"), std::string::npos) << report;
}

TEST(GltfAnimation, MeshWithUVsIsSplitAndValid) {
  Mesh bar = make_bar(6, 6, 0.2, 1.0);
  // Quad faces get a per-corner UV; caps reuse one UV: vertices with several UVs are split.
  bar.UV.resize(5, 2);
  bar.UV << 0, 0, 1, 0, 1, 1, 0, 1, 0.5, 0.5;
  for (const auto& f : bar.F) {
    std::vector<int> ft;
    for (size_t c = 0; c < f.size(); ++c) ft.push_back(f.size() == 4 ? static_cast<int>(c) : 4);
    bar.FUV.push_back(ft);
  }
  const std::vector<double> times = {0.0, 1.0};
  const std::string path = out_dir() + "/morph_uv.glb";
  write_morph_animation(path, bar, times, twist_frames(bar, times));
  const tinygltf::Model m = load(path);
  const auto& prim = m.meshes.at(0).primitives.at(0);
  ASSERT_TRUE(prim.attributes.count("TEXCOORD_0"));
  EXPECT_GT(m.accessors.at(static_cast<size_t>(prim.attributes.at("POSITION"))).count, static_cast<size_t>(bar.V.rows()));
  bool ok = false;
  const std::string report = validate({path}, ok);
  EXPECT_TRUE(ok) << report;
}

// A glTF source with two materials (one textured) keeps both in morph and skin exports: one
// primitive per material with that material's triangles, the texture's image embedded unchanged.
TEST(GltfAnimation, MaterialsAndTexturesOfAGltfSourceAreKept) {
  cw_test::GltfBuilder b;
  // Two quads side by side along z (so a twist about z and a bone chain along z both apply).
  const std::vector<float> pos = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
  const int p = b.add_floats(pos, 3, "VEC3", true);
  const int uv = b.add_floats({0, 1, 1, 1, 1, 0, 0, 0, 0, 1, 1, 1, 1, 0, 0, 0}, 2, "VEC2", false);
  const int first = b.add_indices(std::vector<uint16_t>{0, 1, 2, 0, 2, 3});
  const int second = b.add_indices(std::vector<uint16_t>{4, 5, 6, 4, 6, 7, 0, 4, 7});
  b.add_texture(cw_test::tiny_png());
  b.j["materials"].push_back({{"name", "painted"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}});
  b.j["materials"].push_back({{"name", "plain"}, {"pbrMetallicRoughness", {{"baseColorFactor", {0.2, 0.4, 0.6, 1.0}}}}});
  b.j["meshes"].push_back({{"primitives",
                            {{{"attributes", {{"POSITION", p}, {"TEXCOORD_0", uv}}}, {"indices", first}, {"material", 0}},
                             {{"attributes", {{"POSITION", p}, {"TEXCOORD_0", uv}}}, {"indices", second}, {"material", 1}}}}});
  b.j["nodes"].push_back({{"mesh", 0}});
  b.j["scenes"].push_back({{"nodes", {0}}});
  const Mesh mesh = parse_gltf(b.glb_bytes(), "two_materials.glb", "");
  ASSERT_EQ(mesh.num_faces(), 5);

  const std::vector<double> times = {0.0, 1.0};
  const std::string morph = out_dir() + "/materials_morph.glb", skin = out_dir() + "/materials_skin.gltf";
  write_morph_animation(morph, mesh, times, twist_frames(mesh, times));
  SkinnedAnimation anim;
  anim.skeleton = make_bone_chain(Eigen::Vector3d(0.5, 0.5, 0), Eigen::Vector3d(0.5, 0.5, 1), 2);
  anim.weights = bone_weights(mesh.V, mesh.F, anim.skeleton);
  anim.times = times;
  anim.poses = {rest_pose(anim.skeleton), rest_pose(anim.skeleton)};
  anim.poses[1][1] = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()));
  write_skinned_animation(skin, mesh, anim);
  for (const std::string& path : {morph, skin}) {
    const tinygltf::Model m = load(path);
    ASSERT_EQ(m.materials.size(), 2u) << path;
    EXPECT_EQ(m.materials[0].name, "painted");
    EXPECT_EQ(m.materials[1].pbrMetallicRoughness.baseColorFactor[2], 0.6);
    ASSERT_EQ(m.materials[0].pbrMetallicRoughness.baseColorTexture.index, 0);
    ASSERT_EQ(m.textures.size(), 1u);
    ASSERT_EQ(m.images.size(), 1u);
    // The image travels as the same encoded bytes, inside the file (tinygltf decodes it on load).
    EXPECT_EQ(m.images[0].width, 2) << path;
    EXPECT_GE(m.images[0].bufferView, 0) << path;
    const auto& prims = m.meshes.at(0).primitives;
    ASSERT_EQ(prims.size(), 2u) << path;
    for (const auto& prim : prims) {
      const size_t count = m.accessors.at(static_cast<size_t>(prim.indices)).count;
      EXPECT_EQ(count, prim.material == 0 ? 6u : 9u) << path;
      EXPECT_EQ(prim.attributes.at("POSITION"), prims[0].attributes.at("POSITION"));  // shared vertices
      EXPECT_EQ(prim.targets.size(), prims[0].targets.size());
    }
  }
  bool ok = false;
  const std::string report = validate({morph, skin}, ok);
  EXPECT_TRUE(ok) << report;
}

TEST(GltfAnimation, SkinnedExportRereadMatchesLinearBlendSkinning) {
  const Mesh bar = make_bar(24, 8, 0.2, 3.0);
  const Skeleton skeleton = make_bone_chain({0, 0, 0}, {0, 0, 3}, 4, "spine");
  SkinnedAnimation anim;
  anim.skeleton = skeleton;
  BoneWeightOptions options;
  options.smoothing_iterations = 2;
  anim.weights = bone_weights(bar.V, bar.F, skeleton, options);
  anim.times = {0.0, 0.5, 1.0, 2.0};
  for (double t : anim.times) {
    std::vector<Eigen::Quaterniond> pose = rest_pose(skeleton);
    for (int b = 1; b < skeleton.size(); ++b)
      pose[static_cast<size_t>(b)] = Eigen::AngleAxisd(0.4 * t * b, Eigen::Vector3d(1, 0.3, 0).normalized());
    anim.poses.push_back(pose);
  }
  const std::string path = out_dir() + "/skinned.glb";
  write_skinned_animation(path, bar, anim);

  const tinygltf::Model m = load(path);
  ASSERT_EQ(m.skins.size(), 1u);
  const tinygltf::Skin& skin = m.skins[0];
  ASSERT_EQ(skin.joints.size(), 4u);
  const auto& prim = m.meshes.at(0).primitives.at(0);
  const std::vector<double> pos = read_accessor(m, prim.attributes.at("POSITION"));
  const std::vector<double> joints = read_accessor(m, prim.attributes.at("JOINTS_0"));
  const std::vector<double> weights = read_accessor(m, prim.attributes.at("WEIGHTS_0"));
  EXPECT_EQ(m.accessors.at(static_cast<size_t>(prim.attributes.at("JOINTS_0"))).componentType,
            TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE);
  const std::vector<double> ibm = read_accessor(m, skin.inverseBindMatrices);
  const tinygltf::Animation& a = m.animations.at(0);
  ASSERT_EQ(a.channels.size(), 4u);
  std::vector<int> parent(m.nodes.size(), -1);
  for (size_t n = 0; n < m.nodes.size(); ++n)
    for (int c : m.nodes[n].children) parent[static_cast<size_t>(c)] = static_cast<int>(n);

  const double tol = 1e-5 * bbox_diagonal(bar.V);
  for (size_t k = 0; k < anim.times.size(); ++k) {
    // Local node transforms at t_k: the rest TRS with the animated rotation.
    std::vector<Eigen::Matrix4d> local(m.nodes.size(), Eigen::Matrix4d::Identity());
    for (size_t n = 0; n < m.nodes.size(); ++n) {
      const auto& node = m.nodes[n];
      Eigen::Affine3d T = Eigen::Affine3d::Identity();
      if (node.translation.size() == 3) T.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
      Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
      if (node.rotation.size() == 4) q = Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
      for (const auto& ch : a.channels)
        if (ch.target_node == static_cast<int>(n) && ch.target_path == "rotation") {
          const auto& s = a.samplers.at(static_cast<size_t>(ch.sampler));
          const std::vector<double> in = read_accessor(m, s.input), out = read_accessor(m, s.output);
          EXPECT_NEAR(in.at(k), anim.times[k], 1e-6);
          q = Eigen::Quaterniond(out[4 * k + 3], out[4 * k], out[4 * k + 1], out[4 * k + 2]);
        }
      T.rotate(q.normalized());
      local[n] = T.matrix();
    }
    auto global = [&](int n) {
      Eigen::Matrix4d G = Eigen::Matrix4d::Identity();
      for (int p = n; p >= 0; p = parent[static_cast<size_t>(p)]) G = local[static_cast<size_t>(p)] * G;
      return G;
    };
    std::vector<Eigen::Matrix4d> joint_matrix;
    for (size_t j = 0; j < skin.joints.size(); ++j) {
      Eigen::Matrix4d inv;
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) inv(r, c) = ibm[16 * j + 4 * static_cast<size_t>(c) + static_cast<size_t>(r)];
      joint_matrix.push_back(global(skin.joints[j]) * inv);
    }
    const Eigen::MatrixXd expected =
        linear_blend_skinning(bar.V, anim.weights, skeleton.skinning_transforms(anim.poses[k]));
    ASSERT_EQ(pos.size(), 3 * static_cast<size_t>(bar.V.rows()));
    double max_err = 0;
    for (Eigen::Index i = 0; i < bar.V.rows(); ++i) {
      const size_t u = static_cast<size_t>(i);
      const Eigen::Vector4d v(pos[3 * u], pos[3 * u + 1], pos[3 * u + 2], 1.0);
      Eigen::Vector4d out = Eigen::Vector4d::Zero();
      double wsum = 0;
      for (int s = 0; s < 4; ++s) {
        const double w = weights[4 * u + static_cast<size_t>(s)];
        out += w * (joint_matrix[static_cast<size_t>(joints[4 * u + static_cast<size_t>(s)])] * v);
        wsum += w;
      }
      EXPECT_NEAR(wsum, 1.0, 1e-6);
      max_err = std::max(max_err, (out.head<3>() - expected.row(i).transpose()).norm());
    }
    EXPECT_LT(max_err, tol) << "frame " << k;
  }
  bool ok = false;
  const std::string report = validate({path}, ok);
  EXPECT_TRUE(ok) << report;
}

TEST(GltfAnimation, Top4InfluencesAreNormalisedInFloat) {
  Eigen::MatrixXd w(2, 6);
  w << 0.1, 0.2, 0.3, 0.15, 0.05, 0.2, 0, 0, 1, 0, 0, 0;
  Eigen::MatrixXi j;
  Eigen::MatrixXf f;
  top4_influences(w, j, f);
  EXPECT_EQ(j(0, 0), 2);  // largest first
  EXPECT_FLOAT_EQ(f.row(0).sum(), 1.0f);
  EXPECT_NEAR(f(0, 0), 0.3 / 0.85, 1e-6);
  EXPECT_EQ(j(1, 0), 2);
  EXPECT_EQ(f(1, 0), 1.0f);
  EXPECT_EQ(f(1, 1), 0.0f);
  EXPECT_EQ(j(1, 1), 0);  // unused slots: joint 0, weight 0
  EXPECT_THROW(top4_influences(Eigen::MatrixXd::Zero(1, 3), j, f), Error);
}

TEST(GltfAnimation, BadInputIsAnError) {
  const Mesh bar = make_bar(4, 4, 0.2, 1.0);
  const std::string dir = out_dir();
  const std::vector<Eigen::MatrixXd> two = {bar.V, bar.V};
  auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message([&] { write_morph_animation(dir + "/a.obj", bar, {0, 1}, two); }).find("writes .glb or .gltf"),
            std::string::npos);
  EXPECT_NE(message([&] { write_morph_animation(dir + "/a.glb", bar, {1, 1}, two); }).find("frame times must increase"),
            std::string::npos);
  EXPECT_THROW(write_morph_animation(dir + "/a.glb", bar, {0}, two), Error);
  EXPECT_THROW(write_morph_animation(dir + "/a.glb", bar, {}, {}), Error);
  EXPECT_THROW(write_morph_animation(dir + "/a.glb", bar, {0, 1}, {bar.V, bar.V.topRows(3)}), Error);
  Eigen::MatrixXd nan = bar.V;
  nan(2, 1) = NAN;
  EXPECT_THROW(write_morph_animation(dir + "/a.glb", bar, {0, 1}, {bar.V, nan}), Error);
  EXPECT_THROW(write_morph_animation(dir + "/no/such/folder/a.glb", bar, {0, 1}, two), Error);
  EXPECT_FALSE(fs::exists(dir + "/a.glb"));
  SkinnedAnimation anim;
  anim.skeleton = make_bone_chain({0, 0, 0}, {0, 0, 1}, 2);
  anim.weights = Eigen::MatrixXd::Constant(bar.V.rows(), 3, 1.0 / 3);  // 3 columns for 2 joints
  anim.times = {0};
  anim.poses = {rest_pose(anim.skeleton)};
  EXPECT_THROW(write_skinned_animation(dir + "/s.glb", bar, anim), Error);
  anim.weights = Eigen::MatrixXd::Constant(bar.V.rows(), 2, 0.5);
  anim.poses = {{Eigen::Quaterniond::Identity()}};
  EXPECT_THROW(write_skinned_animation(dir + "/s.glb", bar, anim), Error);
}

// ---- the export-anim command ----

using RunResult = cw_test::CommandResult;

static RunResult run_cagewarp(const std::string& args) {
  return cw_test::run_command("'" + std::string(CAGEWARP_BINARY) + "' " + args);
}

static void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// A small bar with a 1-subdivision box cage, written next to the scene files.
struct CliFixture : ::testing::Test {
  std::string dir = out_dir();
  Mesh bar = make_bar(12, 8, 0.2, 2.0);
  Mesh cage;
  void SetUp() override {
    Eigen::AlignedBox3d box(bbox_min(bar.V), bbox_max(bar.V));
    cage = make_box_cage(box, 1, 0.1);
    write_obj(dir + "/cli_bar.obj", bar);
    write_obj(dir + "/cli_cage.obj", cage);
    Mesh posed = cage;
    for (Eigen::Index i = 0; i < posed.V.rows(); ++i)
      if (posed.V(i, 2) > 1.0) posed.V(i, 0) += 0.5;  // top of the cage slides along +x
    write_obj(dir + "/cli_cage_posed.obj", posed);
  }
};

TEST_F(CliFixture, CagePoseAnimationMatchesTheBindingPerFrame) {
  write_text(dir + "/cli_cage_scene.json", R"({"mesh": "cli_bar.obj", "cage": "cli_cage.obj", "coords": "mvc",
    "animation": {"fps": 4, "cage_pose": {"keys": [{"time": 0, "pose": "rest"},
      {"time": 1, "pose": "cli_cage_posed.obj", "interpolation": "smooth"}, {"time": 2, "pose": "rest"}]}}})");
  const std::string out = dir + "/cli_cage.glb";
  std::filesystem::remove(out);
  const RunResult r = run_cagewarp("export-anim '" + dir + "/cli_cage_scene.json' -o '" + out + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const tinygltf::Model m = load(out);
  ASSERT_EQ(m.meshes.at(0).primitives.at(0).targets.size(), 9u);  // frames 0..8 at 4 fps over 2 s
  // Reference: the same cage binding, poses from the same track.
  const Mesh rest_cage = read_obj(dir + "/cli_cage.obj");
  const Mesh posed_cage = read_obj(dir + "/cli_cage_posed.obj");
  const Mesh bar_read = read_obj(dir + "/cli_bar.obj");
  const CageBinding binding = bind_cage(bar_read.V, rest_cage, CoordMethod::MeanValue);
  KeyframeTrack track("pose");
  track.add_key(0, rest_cage.V);
  track.add_key(1, posed_cage.V, Interpolation::Smooth);
  track.add_key(2, rest_cage.V);
  const double tol = 1e-5 * bbox_diagonal(bar_read.V);
  double max_motion = 0;
  for (int k = 0; k < 9; ++k) {
    const double t = k / 4.0;
    const Eigen::MatrixXd expected = binding.deform(track.evaluate(t));
    const Eigen::MatrixXd P = morph_frame_from_file(m, k, t);
    ASSERT_EQ(P.rows(), expected.rows());
    EXPECT_LT((P - expected).cwiseAbs().maxCoeff(), tol) << "frame " << k;
    max_motion = std::max(max_motion, (expected - bar_read.V).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(max_motion, 0.1);
  bool ok = false;
  const std::string report = validate({out}, ok);
  EXPECT_TRUE(ok) << report;
}

TEST_F(CliFixture, SkeletonToolPathAndParametersExportValidFiles) {
  write_text(dir + "/cli_skin_scene.json", R"({"mesh": "cli_bar.obj", "animation": {"fps": 8,
    "skeleton": {"chain": {"start": [0, 0, 0], "end": [0, 0, 2], "bones": 3}, "weights": {"smoothing": 1},
      "pose": {"keys": [{"time": 0, "rotations": [[1, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]]},
                        {"time": 1, "rotations": [[1, 0, 0, 10], [1, 0, 0, 40], [0, 1, 0, 40]]}]}}}})");
  write_text(dir + "/cli_tool_scene.json", R"({"mesh": "cli_bar.obj", "animation": {"fps": 8, "loop": false,
    "tool": {"size": [0.8, 0.8, 0.8], "degrees": [2, 2, 2],
             "displacements": [{"index": [1, 1, 1], "offset": [0.6, 0, 0]}],
             "path": {"translation": [{"time": 0, "value": [0, 0, -1]}, {"time": 1, "value": [0, 0, 3]}],
                      "rotation": [{"time": 0, "value": [0, 0, 0]}, {"time": 1, "value": [0, 0, 90]}]}},
    "object_path": {"translation": [{"time": 0, "value": [0, 0, 0]}, {"time": 1, "value": [0, 0.1, 0]}]},
    "deformers": [{"type": "twist", "axis": "z", "k": {"keys": [{"time": 0, "value": 0}, {"time": 1, "value": 0.4}]}},
                  {"type": "taper", "profile": "linear", "s0": 1, "s1": 0.8}]}})");
  const std::string skin = dir + "/cli_skin.glb", tool = dir + "/cli_tool.gltf";
  RunResult r = run_cagewarp("export-anim '" + dir + "/cli_skin_scene.json' -o '" + skin + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_cagewarp("export-anim '" + dir + "/cli_tool_scene.json' -o '" + tool + "' --fps 10 --frames 2:6");
  ASSERT_EQ(r.status, 0) << r.output;
  const tinygltf::Model ms = load(skin);
  ASSERT_EQ(ms.skins.size(), 1u);
  EXPECT_EQ(ms.skins[0].joints.size(), 3u);
  EXPECT_EQ(ms.animations.at(0).channels.size(), 3u);
  const tinygltf::Model mt = load(tool);
  EXPECT_EQ(mt.meshes.at(0).primitives.at(0).targets.size(), 5u);  // frames 2..6
  // Frame 2 at t = 0.2: tool centre at z = -0.2 (its box covers the bar up to z = 0.2), object moved by 0.02 in y,
  // then twist k = 0.08 and a linear taper.
  const Eigen::MatrixXd P = morph_frame_from_file(mt, 0, 0.2);
  Eigen::MatrixXd moved = bar.V;
  moved.col(1).array() += 0.02;
  TwistParams tw;
  tw.k = 0.4 * 0.2;
  TaperParams tp;
  tp.profile = TaperProfile::Linear;
  tp.s0 = 1;
  tp.s1 = 0.8;
  Eigen::MatrixXd expected = taper(twist(moved, tw), tp);
  LatticeTool lt(Eigen::Vector3d::Constant(0.8), 2, 2, 2);
  lt.set_displacement(1, 1, 1, Eigen::Vector3d(0.6, 0, 0));
  Eigen::Affine3d pose = Eigen::Affine3d::Identity();
  pose.translate(Eigen::Vector3d(0, 0, -1 + 4 * 0.2));
  pose.rotate(Eigen::AngleAxisd(0.2 * M_PI / 2, Eigen::Vector3d::UnitZ()));
  expected = lt.apply(expected, pose);
  EXPECT_LT((P - expected).cwiseAbs().maxCoeff(), 1e-5 * bbox_diagonal(bar.V));
  EXPECT_GT((expected - moved).cwiseAbs().maxCoeff(), 0.01);
  bool ok = false;
  const std::string report = validate({skin, tool}, ok);
  EXPECT_TRUE(ok) << report;
}

TEST_F(CliFixture, LatticePointsAnimation) {
  // The same lattice the command fits (2x2x2 trilinear, margin 0.05), sheared at t = 1.
  const Lattice lattice = fit_lattice(bar.V, {2, 2, 2}, LatticeInterpolation::Trilinear, 0.05);
  Eigen::MatrixXd sheared = lattice.rest_points();
  sheared.col(0) += 0.25 * sheared.col(2);
  std::string points = "[";
  char buf[128];
  for (Eigen::Index i = 0; i < sheared.rows(); ++i) {
    std::snprintf(buf, sizeof buf, "%s[%.17g, %.17g, %.17g]", i ? ", " : "", sheared(i, 0), sheared(i, 1), sheared(i, 2));
    points += buf;
  }
  points += "]";
  write_text(dir + "/cli_lattice_scene.json",
             std::string(R"({"mesh": "cli_bar.obj", "animation": {"fps": 2, "lattice": {"dims": [2, 2, 2],
    "interpolation": "trilinear", "margin": 0.05, "pose": [{"time": 0, "points": "rest"}, {"time": 1, "points": )") +
                 points + "}]}}}");
  const std::string out = dir + "/cli_lattice.glb";
  const RunResult r = run_cagewarp("export-anim '" + dir + "/cli_lattice_scene.json' -o '" + out + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const tinygltf::Model m = load(out);
  const Mesh bar_read = read_obj(dir + "/cli_bar.obj");
  Eigen::MatrixXd expected = bar_read.V;
  expected.col(0) += 0.25 * expected.col(2);  // trilinear lattices reproduce affine maps
  const double tol = 1e-5 * bbox_diagonal(bar_read.V);
  EXPECT_LT((morph_frame_from_file(m, 0, 0.0) - bar_read.V).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((morph_frame_from_file(m, 2, 1.0) - expected).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((morph_frame_from_file(m, 1, 0.5) - 0.5 * (expected + bar_read.V)).cwiseAbs().maxCoeff(), tol);
  bool ok = false;
  const std::string report = validate({out}, ok);
  EXPECT_TRUE(ok) << report;
}

TEST_F(CliFixture, BadScenesAndArgumentsAreOneLineErrors) {
  const std::string scene = dir + "/cli_bad_scene.json", out = dir + "/cli_bad.glb";
  std::filesystem::remove(out);
  write_text(scene, R"({"mesh": "cli_bar.obj", "animation": {"fps": 0,
    "object_path": {"translation": [{"time": 0, "value": [0, 0, 0]}, {"time": 1, "value": [1, 0, 0]}]}}})");
  RunResult r = run_cagewarp("export-anim '" + scene + "' -o '" + out + "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("cli_bad_scene.json: animation.fps must be positive"), std::string::npos) << r.output;

  write_text(scene, R"({"mesh": "cli_bar.obj", "animation": {
    "object_path": {"translation": [{"time": 1, "value": [0, 0, 0]}, {"time": 0, "value": [1, 0, 0]}]}}})");
  r = run_cagewarp("export-anim '" + scene + "' -o '" + out + "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("track 'animation.object_path.translation': key 2 is out of order"), std::string::npos)
      << r.output;

  write_text(scene, R"({"mesh": "cli_bar.obj", "animation": {
    "object_path": {"translation": [{"time": 0, "value": [0, 0, 0]}, {"time": 1, "value": [1, 0]}]}}})");
  r = run_cagewarp("export-anim '" + scene + "' -o '" + out + "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("key 2.value: expected [x, y, z]"), std::string::npos) << r.output;

  write_text(scene, R"({"mesh": "cli_bar.obj", "animation": {"fps": 10,
    "object_path": {"translation": [{"time": 0, "value": [0, 0, 0]}, {"time": 1, "value": [1, 0, 0]}]}}})");
  r = run_cagewarp("export-anim '" + scene + "' -o '" + out + "' --frames 3:11");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("outside the timeline's frames 0:10"), std::string::npos) << r.output;
  r = run_cagewarp("export-anim '" + scene + "' -o '" + out + "' --fps -2");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--fps"), std::string::npos) << r.output;
  r = run_cagewarp("export-anim '" + scene + "' -o '" + dir + "/cli_bad.obj'");
  EXPECT_EQ(r.status, 1);

  write_text(scene, R"({"mesh": "cli_bar.obj", "animation": {"wobble": 3}})");
  r = run_cagewarp("export-anim '" + scene + "' -o '" + out + "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("unknown field \"wobble\""), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));

  r = run_cagewarp("export-anim --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("usage: cagewarp export-anim"), std::string::npos);
}
