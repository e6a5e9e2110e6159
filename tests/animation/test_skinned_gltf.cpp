// Rigged glTF characters stay rigged: a generated skinned bar (3 joints, the middle one with a rest
// rotation, an animation bending it and moving the last joint) deformed by `cagewarp deform` keeps its
// skin and animations; the bind pose is the cage deformation of the stored positions; the source's
// animation, evaluated here with an independent linear blend skinning, drives the new mesh; with
// --move-joints the joints follow the cage. Bad skins are one-line errors naming the file.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/coordinates/cage_binding.h"
#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"
#include "core/io/obj_io.h"
#include "tests/gltf_fixtures.h"
#include "tests/gltf_reread.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using namespace cw;

namespace {

using cw_test::read_accessor;

constexpr int kRings = 9;  // bar cross-sections at x = 0, 0.25, ..., 2
constexpr double kHalf = 0.25;
const double kDeg = M_PI / 180.0;

// The bar's joints: j0 at the origin, j1 at x = 1 with a rest rotation of 90 degrees about z, j2 at
// x = 2 (its local translation (0, -1, 0) in j1's rotated frame).
struct SkinnedBar {
  cw_test::GltfBuilder b;
  std::vector<float> positions;
  std::vector<uint8_t> joints;
  std::vector<float> weights;
  std::vector<int> skin_joints = {1, 2, 3};
  Eigen::Matrix3d rest_rotation_j1 = Eigen::Matrix3d(Eigen::AngleAxisd(90 * kDeg, Eigen::Vector3d::UnitZ()));
  // Animation of j1: rotation about z by 0, 30, 60 degrees (on top of its rest rotation) at t = 0, 1, 2;
  // j2's translation from (0, -1, 0) to (0, -1.2, 0).
  std::vector<double> bend = {0, 30, 60};

  explicit SkinnedBar(const std::vector<int>& joints_of_skin = {1, 2, 3}, int bad_joint_value = -1)
      : skin_joints(joints_of_skin) {
    for (int r = 0; r < kRings; ++r) {
      const double x = 0.25 * r;
      for (auto [y, z] : {std::pair{-kHalf, -kHalf}, {kHalf, -kHalf}, {kHalf, kHalf}, {-kHalf, kHalf}}) {
        positions.insert(positions.end(), {float(x), float(y), float(z)});
        // j0 up to x = 0.75, blend at x = 1, j1 from 1.25 to 1.75, j1/j2 half and half at the tip.
        const float w1 = x < 0.9 ? 0.f : x < 1.1 ? 0.5f : x < 1.9 ? 1.f : 0.5f;
        const float w0 = x < 1.1 ? 1.f - w1 : 0.f;
        const float w2 = x > 1.9 ? 0.5f : 0.f;
        joints.insert(joints.end(), {0, uint8_t(w1 > 0 ? 1 : 0), uint8_t(w2 > 0 ? 2 : 0), 0});  // unused: joint 0
        weights.insert(weights.end(), {w0, w1, w2, 0.f});
      }
    }
    if (bad_joint_value >= 0) joints[4 * 5 + 1] = static_cast<uint8_t>(bad_joint_value);
    std::vector<uint16_t> idx;
    for (int r = 0; r + 1 < kRings; ++r)
      for (int k = 0; k < 4; ++k) {
        const uint16_t a = static_cast<uint16_t>(4 * r + k), c = static_cast<uint16_t>(4 * r + (k + 1) % 4);
        const uint16_t a2 = static_cast<uint16_t>(a + 4), c2 = static_cast<uint16_t>(c + 4);
        idx.insert(idx.end(), {a, c, c2, a, c2, a2});
      }
    idx.insert(idx.end(), {0, 3, 2, 0, 2, 1});  // x = 0 cap, facing -x
    const uint16_t t = 4 * (kRings - 1);
    idx.insert(idx.end(), {t, uint16_t(t + 1), uint16_t(t + 2), t, uint16_t(t + 2), uint16_t(t + 3)});
    const int pos = b.add_floats(positions, 3, "VEC3", true);
    const int jv = b.add_view(joints.data(), joints.size(), 34962);
    const int jnt = b.add_accessor(jv, 5121, joints.size() / 4, "VEC4");
    const int wgt = b.add_floats(weights, 4, "VEC4", false);
    const int ind = b.add_indices(idx);
    std::vector<float> ibm;
    for (int j = 0; j < 3; ++j) {
      const Eigen::Matrix4d inverse = bind_matrix(j).inverse();
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) ibm.push_back(static_cast<float>(inverse(r, c)));
    }
    const int ibm_view = b.add_view(ibm.data(), ibm.size() * 4);
    const int ibm_acc = b.add_accessor(ibm_view, 5126, 3, "MAT4");
    b.j["meshes"].push_back({{"name", "bar"},
                             {"primitives",
                              {{{"attributes", {{"POSITION", pos}, {"JOINTS_0", jnt}, {"WEIGHTS_0", wgt}}},
                                {"indices", ind}}}}});
    const Eigen::Quaterniond q1(rest_rotation_j1);
    b.j["nodes"].push_back({{"name", "bar"}, {"mesh", 0}, {"skin", 0}});
    b.j["nodes"].push_back({{"name", "j0"}, {"children", {2}}});
    b.j["nodes"].push_back(
        {{"name", "j1"}, {"translation", {1.0, 0.0, 0.0}}, {"rotation", {q1.x(), q1.y(), q1.z(), q1.w()}}, {"children", {3}}});
    b.j["nodes"].push_back({{"name", "j2"}, {"translation", {0.0, -1.0, 0.0}}});
    b.j["skins"].push_back({{"joints", skin_joints}, {"inverseBindMatrices", ibm_acc}, {"skeleton", 1}});
    b.j["scenes"].push_back({{"nodes", {0, 1}}});
    b.j["scene"] = 0;
    const int times = b.add_floats({0.f, 1.f, 2.f}, 1, "SCALAR", true, 0);
    std::vector<float> rotations;
    for (double degrees : bend) {
      const Eigen::Quaterniond q(Eigen::AngleAxisd(degrees * kDeg, Eigen::Vector3d::UnitZ()) * q1);
      rotations.insert(rotations.end(), {float(q.x()), float(q.y()), float(q.z()), float(q.w())});
    }
    const int rot = b.add_floats(rotations, 4, "VEC4", false, 0);
    const int tra = b.add_floats({0.f, -1.f, 0.f, 0.f, -1.1f, 0.f, 0.f, -1.2f, 0.f}, 3, "VEC3", false, 0);
    b.j["animations"].push_back(
        {{"name", "bend"},
         {"samplers", {{{"input", times}, {"output", rot}, {"interpolation", "LINEAR"}},
                       {{"input", times}, {"output", tra}, {"interpolation", "LINEAR"}}}},
         {"channels", {{{"sampler", 0}, {"target", {{"node", 2}, {"path", "rotation"}}}},
                       {{"sampler", 1}, {"target", {{"node", 3}, {"path", "translation"}}}}}}});
  }

  // Global bind (= rest) transform of joint j.
  Eigen::Matrix4d bind_matrix(int j) const {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    if (j >= 1) {
      M.block<3, 3>(0, 0) = rest_rotation_j1;
      M(0, 3) = j;  // j1 at x = 1, j2 at x = 2, both with j1's rotation
    }
    return M;
  }

  Eigen::MatrixXd bind_positions() const {
    Eigen::MatrixXd V(static_cast<Eigen::Index>(positions.size() / 3), 3);
    for (Eigen::Index i = 0; i < V.rows(); ++i)
      for (int c = 0; c < 3; ++c) V(i, c) = positions[static_cast<size_t>(3 * i + c)];
    return V;
  }
};

Eigen::Matrix4d local_matrix(const tinygltf::Node& node, const std::vector<double>* t, const std::vector<double>* r) {
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  const std::vector<double>& tr = t ? *t : node.translation;
  const std::vector<double>& ro = r ? *r : node.rotation;
  if (tr.size() == 3) T.translate(Eigen::Vector3d(tr[0], tr[1], tr[2]));
  if (ro.size() == 4) T.rotate(Eigen::Quaterniond(ro[3], ro[0], ro[1], ro[2]).normalized());
  if (node.scale.size() == 3) T.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return T.matrix();
}

// The file's skinned mesh posed by its first animation at key `key` (or at rest when key < 0), by
// linear blend skinning written for this test: v = sum_j w_j G_j IBM_j p, G from the node hierarchy.
struct Posed {
  Eigen::MatrixXd V;                    // posed vertices
  std::vector<Eigen::Matrix4d> global;  // global transform of each node
};

Posed pose_model(const tinygltf::Model& m, int key) {
  std::map<int, std::vector<double>> translation, rotation;
  if (key >= 0)
    for (const auto& ch : m.animations.at(0).channels) {
      const auto& sampler = m.animations[0].samplers.at(static_cast<size_t>(ch.sampler));
      const std::vector<double> out = read_accessor(m, sampler.output);
      const size_t n = ch.target_path == "rotation" ? 4 : 3;
      std::vector<double> value(out.begin() + static_cast<long>(n * key), out.begin() + static_cast<long>(n * key + n));
      (ch.target_path == "rotation" ? rotation : translation)[ch.target_node] = value;
    }
  Posed posed;
  posed.global.assign(m.nodes.size(), Eigen::Matrix4d::Identity());
  std::function<void(int, const Eigen::Matrix4d&)> visit = [&](int n, const Eigen::Matrix4d& parent) {
    const auto t = translation.find(n);
    const auto r = rotation.find(n);
    posed.global[static_cast<size_t>(n)] = parent * local_matrix(m.nodes[static_cast<size_t>(n)],
                                                                 t == translation.end() ? nullptr : &t->second,
                                                                 r == rotation.end() ? nullptr : &r->second);
    for (int c : m.nodes[static_cast<size_t>(n)].children) visit(c, posed.global[static_cast<size_t>(n)]);
  };
  for (int root : m.scenes.at(0).nodes) visit(root, Eigen::Matrix4d::Identity());
  const tinygltf::Skin& skin = m.skins.at(0);
  const std::vector<double> ibm = read_accessor(m, skin.inverseBindMatrices);
  const tinygltf::Primitive& prim = m.meshes.at(0).primitives.at(0);
  const std::vector<double> p = read_accessor(m, prim.attributes.at("POSITION"));
  const std::vector<double> j = read_accessor(m, prim.attributes.at("JOINTS_0"));
  const std::vector<double> w = read_accessor(m, prim.attributes.at("WEIGHTS_0"));
  posed.V.resize(static_cast<Eigen::Index>(p.size() / 3), 3);
  for (Eigen::Index i = 0; i < posed.V.rows(); ++i) {
    Eigen::Vector4d sum = Eigen::Vector4d::Zero();
    for (int k = 0; k < 4; ++k) {
      const int joint = static_cast<int>(j[static_cast<size_t>(4 * i + k)]);
      Eigen::Matrix4d inverse_bind;
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) inverse_bind(r, c) = ibm[static_cast<size_t>(16 * joint + 4 * c + r)];
      const Eigen::Vector4d h(p[static_cast<size_t>(3 * i)], p[static_cast<size_t>(3 * i + 1)], p[static_cast<size_t>(3 * i + 2)], 1);
      sum += w[static_cast<size_t>(4 * i + k)] *
             (posed.global[static_cast<size_t>(skin.joints[static_cast<size_t>(joint)])] * inverse_bind * h);
    }
    posed.V.row(i) = sum.head<3>().transpose();
  }
  return posed;
}

class SkinnedGltf : public ::testing::Test {
 protected:
  fs::path dir = cw_test::fresh_test_dir("cagewarp_test_skinned");
  std::string path(const std::string& name) const { return (dir / name).string(); }
  void TearDown() override { fs::remove_all(dir); }

  // The bar's box cage and a pose that is longer and fatter towards the tip (not affine).
  Mesh cage, pose;
  void SetUp() override {
    cage = parse_obj("v -0.4 -0.5 -0.5\nv 2.4 -0.5 -0.5\nv 2.4 0.5 -0.5\nv -0.4 0.5 -0.5\n"
                     "v -0.4 -0.5 0.5\nv 2.4 -0.5 0.5\nv 2.4 0.5 0.5\nv -0.4 0.5 0.5\n"
                     "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n",
                     "cage.obj");
    pose = cage;
    for (int i : {1, 2, 5, 6}) {  // the tip end: longer and 1.6 times as thick
      pose.V(i, 0) += 0.5;
      pose.V.row(i).tail<2>() *= 1.6;
    }
    write_obj(path("cage.obj"), cage);
    write_obj(path("pose.obj"), pose);
  }

  cw_test::CommandResult deform(const std::string& in, const std::string& out, const std::string& extra = "") {
    return cw_test::run_command(std::string("'") + CAGEWARP_BINARY + "' deform '" + in + "' --cage '" + path("cage.obj") +
                                "' --pose '" + path("pose.obj") + "' -o '" + out + "' --quiet " + extra);
  }

  Eigen::MatrixXd cage_deformation(const Eigen::MatrixXd& points) const {
    const CageBinding binding = bind_cage(points, cage, CoordMethod::MeanValue);
    return binding.W.apply_exact(binding.controls(pose.V));
  }
};

void expect_near(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double tolerance, const std::string& what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), tolerance) << what;
}

// At animation key `key`, every vertex bound to j1 alone is its rest place turned about `pivot` (j1)
// by the key's angle about z.
void expect_j1_vertices_turn(const SkinnedBar& bar, const Eigen::MatrixXd& posed, const Eigen::MatrixXd& rest,
                             const Eigen::Vector3d& pivot, int key) {
  const Eigen::AngleAxisd turn(bar.bend[static_cast<size_t>(key)] * kDeg, Eigen::Vector3d::UnitZ());
  int checked = 0;
  for (Eigen::Index i = 0; i < posed.rows(); ++i) {
    if (bar.weights[static_cast<size_t>(4 * i + 1)] != 1.f) continue;
    const Eigen::Vector3d expected = turn * (rest.row(i).transpose() - pivot) + pivot;
    EXPECT_LT((posed.row(i).transpose() - expected).norm(), 1e-5) << "key " << key << " vertex " << i;
    ++checked;
  }
  EXPECT_EQ(checked, 12);  // the rings at x = 1.25, 1.5, 1.75
}

}  // namespace

TEST_F(SkinnedGltf, ReadsTheBindPoseNotTheNodeTransform) {
  SkinnedBar bar;
  bar.b.j["nodes"][0]["translation"] = {5.0, 0.0, 0.0};  // ignored by the spec for skinned meshes
  const std::string in = path("bar.gltf");
  std::ofstream(in) << bar.b.gltf_text();
  const Mesh m = load_mesh(in);
  expect_near(m.V, bar.bind_positions(), 1e-12, "bind pose");
  ASSERT_EQ(m.gltf->blocks.size(), 1u);
  EXPECT_EQ(m.gltf->blocks[0].skin, 0);
  Eigen::MatrixXd joints(3, 3);
  joints << 0, 0, 0, 1, 0, 0, 2, 0, 0;
  expect_near(skin_joint_positions(m), joints, 1e-6, "joint bind positions");
}

TEST_F(SkinnedGltf, DeformKeepsTheSkinAndTheAnimationDrivesTheDeformedMesh) {
  SkinnedBar bar;
  const std::string in = path("bar.glb");
  std::ofstream(in, std::ios::binary) << bar.b.glb_bytes();
  const std::string out = path("out.glb");
  const cw_test::CommandResult r = deform(in, out);
  ASSERT_EQ(r.status, 0) << r.output;
  const cw_test::ValidatorReport report = cw_test::validator_report(out);
  EXPECT_EQ(report.errors, 0) << report.output;
  EXPECT_EQ(report.warnings, 0) << report.output;

  const Eigen::MatrixXd expected = cage_deformation(bar.bind_positions());
  expect_near(load_mesh(out).V, expected, 1e-5, "deformed bind pose");
  const tinygltf::Model src = cw_test::load_gltf(in, true), m = cw_test::load_gltf(out, true);
  ASSERT_EQ(m.skins.size(), 1u);
  EXPECT_EQ(m.skins[0].joints, bar.skin_joints);
  EXPECT_EQ(read_accessor(m, m.skins[0].inverseBindMatrices), read_accessor(src, src.skins[0].inverseBindMatrices));
  const auto& prim = m.meshes.at(0).primitives.at(0);
  const auto& src_prim = src.meshes.at(0).primitives.at(0);
  for (const char* name : {"JOINTS_0", "WEIGHTS_0"})
    EXPECT_EQ(read_accessor(m, prim.attributes.at(name)), read_accessor(src, src_prim.attributes.at(name))) << name;
  ASSERT_EQ(m.animations.size(), 1u);
  EXPECT_EQ(m.animations[0].channels.size(), 2u);
  EXPECT_GE(prim.material, 0);  // the default material

  // At rest the skinned mesh is the cage deformation; at every key, vertices bound to j1 alone turn
  // about j1 (x = 1) by the key's angle, and the tip moved away from its rest place.
  expect_near(pose_model(m, -1).V, expected, 1e-5, "rest pose");
  for (int key = 0; key < 3; ++key) {
    const Eigen::MatrixXd V = pose_model(m, key).V;
    expect_j1_vertices_turn(bar, V, expected, Eigen::Vector3d(1, 0, 0), key);
    if (key == 2) {
      EXPECT_GT((V.row(V.rows() - 1) - expected.row(V.rows() - 1)).norm(), 0.3);
    }
  }
}

TEST_F(SkinnedGltf, MoveJointsCarriesTheJointsWithTheCage) {
  SkinnedBar bar;
  const std::string in = path("bar.gltf");
  std::ofstream(in) << bar.b.gltf_text();
  const std::string out = path("moved.glb");
  const cw_test::CommandResult r = deform(in, out, "--move-joints");
  ASSERT_EQ(r.status, 0) << r.output;
  const cw_test::ValidatorReport report = cw_test::validator_report(out);
  EXPECT_EQ(report.errors, 0) << report.output;
  EXPECT_EQ(report.warnings, 0) << report.output;

  const Mesh original = load_mesh(in);
  const Eigen::MatrixXd expected = cage_deformation(bar.bind_positions());
  const Eigen::MatrixXd joints = cage_deformation(skin_joint_positions(original));
  const Mesh moved = load_mesh(out);
  expect_near(moved.V, expected, 1e-5, "deformed bind pose");
  expect_near(skin_joint_positions(moved), joints, 1e-5, "joint bind positions");
  EXPECT_GT((joints.row(2) - skin_joint_positions(original).row(2)).norm(), 0.3);  // the tip joint did move

  const tinygltf::Model m = cw_test::load_gltf(out, true);
  const std::vector<double> ibm = read_accessor(m, m.skins.at(0).inverseBindMatrices);
  for (int j = 0; j < 3; ++j) {  // rotation part kept
    Eigen::Matrix4d inverse_bind;
    for (int c = 0; c < 4; ++c)
      for (int r2 = 0; r2 < 4; ++r2) inverse_bind(r2, c) = ibm[static_cast<size_t>(16 * j + 4 * c + r2)];
    EXPECT_LT((inverse_bind.topLeftCorner<3, 3>() - bar.bind_matrix(j).inverse().topLeftCorner<3, 3>()).norm(), 1e-6) << j;
  }
  // The rest pose still matches the (new) bind pose: the rest skinned mesh is the cage deformation and
  // each joint's rest position is its moved bind position.
  const Posed rest = pose_model(m, -1);
  expect_near(rest.V, expected, 1e-5, "rest pose");
  for (int j = 0; j < 3; ++j)
    EXPECT_LT((rest.global[static_cast<size_t>(bar.skin_joints[static_cast<size_t>(j)])].block<3, 1>(0, 3) -
               joints.row(j).transpose()).norm(), 1e-5) << "joint " << j;
  // The animation plays around the moved joints: j1's vertices turn about j1's new position, and at
  // key 0 (the rest values, offset like the rest translation) j2 sits at its moved place.
  for (int key = 0; key < 3; ++key) {
    const Posed posed = pose_model(m, key);
    expect_j1_vertices_turn(bar, posed.V, expected, joints.row(1).transpose(), key);
    if (key == 0) {
      EXPECT_LT((posed.global[3].block<3, 1>(0, 3) - joints.row(2).transpose()).norm(), 1e-5);
    }
  }
}

TEST_F(SkinnedGltf, BadSkinsAreOneLineErrorsAndNothingIsWritten) {
  struct Case {
    SkinnedBar bar;
    std::string expect;
  };
  Case cases[] = {{SkinnedBar({1, 2, 9}), "skin 0 joint 2 refers to node 9, which does not exist"},
                  {SkinnedBar({1, 2, 3}, 7), "JOINTS_0 (accessor 1) vertex 5 uses joint 7 but skin 0 has 3 joints"}};
  for (const Case& c : cases) {
    const std::string in = path("bad.gltf"), out = path("bad_out.glb");
    std::ofstream(in) << c.bar.b.gltf_text();
    const cw_test::CommandResult r = deform(in, out);
    EXPECT_EQ(r.status, 1) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_NE(r.output.find(in), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
  }
  // --move-joints needs a skin and a glTF output.
  std::ofstream(path("plain.obj")) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  cw_test::CommandResult r = deform(path("plain.obj"), path("plain.glb"), "--move-joints");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("no skinned primitive"), std::string::npos) << r.output;
  std::ofstream(path("bar.gltf")) << SkinnedBar().b.gltf_text();
  r = deform(path("bar.gltf"), path("bar.obj"), "--move-joints");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("needs a .gltf or .glb output"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("plain.glb")));
  EXPECT_FALSE(fs::exists(path("bar.obj")));
}
