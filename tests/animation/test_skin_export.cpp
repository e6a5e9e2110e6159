// A cage-pose animation as a glTF skin (core/animation/cage_skin, skin_weight_fit, the cage skin of
// gltf_animation_export, `export-anim` with "export": "skin"): every frame of the file, evaluated as
// glTF specifies (joint matrices from the node hierarchy and its translation channels, times the
// inverse bind matrices, blended over every JOINTS_n / WEIGHTS_n set), deviates from the exact W * C
// as reported; with every weight kept it is W * C to float precision; the fitted weights beat top-K +
// renormalisation, on the default scene by the issue's margins; files pass the validator with 0
// errors and 0 warnings; bad input is one error and no file.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/animation/cage_skin.h"
#include "core/animation/keyframe_track.h"
#include "core/base/error.h"
#include "core/base/resources.h"
#include "core/geometry/box_cage.h"
#include "core/io/obj_io.h"
#include "tests/gltf_reread.h"
#include "tests/test_meshes.h"
#include "tests/test_util.h"

using namespace cw;
namespace fs = std::filesystem;

namespace {

fs::path out_dir() {
  const fs::path dir = fs::path(CAGEWARP_BUILD_DIR) / "test_output" / "skin_export";
  fs::create_directories(dir);
  return dir;
}

// A cage animation: the times, the posed cage and the exact deformed mesh (double-precision W * C)
// of every frame.
struct CageAnimation {
  std::vector<double> times;
  std::vector<Eigen::MatrixXd> cages, exact;
};

CageAnimation sample(const CageBinding& binding, const KeyframeTrack& track, double fps) {
  CageAnimation a;
  const int frames = static_cast<int>(std::floor(track.end_time() * fps + 1e-9)) + 1;
  for (int f = 0; f < frames; ++f) {
    const double t = f / fps;
    a.times.push_back(t);
    a.cages.push_back(track.evaluate(t));
    a.exact.push_back(binding.W.apply_exact(binding.controls(a.cages.back())));
  }
  return a;
}

// A bar in a twice-subdivided box cage (26 vertices) keyed rest -> bent -> twisted at 8 fps.
struct BarScene {
  Mesh bar = cw_test::make_bar(12, 8, 0.2, 2.0);
  Mesh cage;
  KeyframeTrack track{"cage_pose"};
  BarScene() {
    cage = make_box_cage(Eigen::AlignedBox3d(bbox_min(bar.V), bbox_max(bar.V)), 2, 0.1);
    Eigen::MatrixXd bent = cage.V, twisted = cage.V;
    for (Eigen::Index i = 0; i < cage.V.rows(); ++i) {
      const double z = cage.V(i, 2);
      bent(i, 0) += 0.5 * z * z;  // the top slides along +x, the middle half as far... quadratically
      const double a = 0.6 * z;
      twisted(i, 0) = std::cos(a) * cage.V(i, 0) - std::sin(a) * cage.V(i, 1);
      twisted(i, 1) = std::sin(a) * cage.V(i, 0) + std::cos(a) * cage.V(i, 1);
    }
    track.add_key(0, cage.V, Interpolation::Smooth);
    track.add_key(0.5, bent, Interpolation::Smooth);
    track.add_key(1, twisted, Interpolation::Smooth);
  }
};

// Frame k of a skinned file as glTF specifies it: v' = sum_s w_s (G_{j_s}(t_k) IBM_{j_s}) [v; 1], with
// G the global transform of the joint node (its and its parents' TRS, translation and rotation
// overridden by the animation's channels at key k). Returns the positions of the file's vertices.
Eigen::MatrixXd skin_frame_from_file(const tinygltf::Model& m, size_t k) {
  using cw_test::read_accessor;
  std::vector<int> parent(m.nodes.size(), -1);
  for (size_t n = 0; n < m.nodes.size(); ++n)
    for (int c : m.nodes[n].children) parent[static_cast<size_t>(c)] = static_cast<int>(n);
  std::vector<Eigen::Vector3d> translation(m.nodes.size(), Eigen::Vector3d::Zero());
  std::vector<Eigen::Quaterniond> rotation(m.nodes.size(), Eigen::Quaterniond::Identity());
  for (size_t n = 0; n < m.nodes.size(); ++n) {
    const auto& t = m.nodes[n].translation;
    const auto& r = m.nodes[n].rotation;
    if (t.size() == 3) translation[n] = Eigen::Vector3d(t[0], t[1], t[2]);
    if (r.size() == 4) rotation[n] = Eigen::Quaterniond(r[3], r[0], r[1], r[2]);
    EXPECT_TRUE(m.nodes[n].scale.empty() && m.nodes[n].matrix.empty());
  }
  for (const auto& ch : m.animations.at(0).channels) {
    const auto& s = m.animations[0].samplers.at(static_cast<size_t>(ch.sampler));
    const std::vector<double> out = read_accessor(m, s.output);
    const size_t n = static_cast<size_t>(ch.target_node);
    if (ch.target_path == "translation") translation[n] = Eigen::Vector3d(out[3 * k], out[3 * k + 1], out[3 * k + 2]);
    else if (ch.target_path == "rotation") rotation[n] = Eigen::Quaterniond(out[4 * k + 3], out[4 * k], out[4 * k + 1], out[4 * k + 2]);
    else ADD_FAILURE() << "unexpected channel " << ch.target_path;
  }
  auto global = [&](int n) {
    Eigen::Affine3d G = Eigen::Affine3d::Identity();
    for (int p = n; p >= 0; p = parent[static_cast<size_t>(p)]) {
      Eigen::Affine3d L = Eigen::Affine3d::Identity();
      L.translate(translation[static_cast<size_t>(p)]).rotate(rotation[static_cast<size_t>(p)].normalized());
      G = L * G;
    }
    return G.matrix();
  };
  const tinygltf::Skin& skin = m.skins.at(0);
  const std::vector<double> ibm = read_accessor(m, skin.inverseBindMatrices);
  std::vector<Eigen::Matrix4d> joint_matrix;
  for (size_t j = 0; j < skin.joints.size(); ++j) {
    Eigen::Matrix4d inv;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) inv(r, c) = ibm[16 * j + static_cast<size_t>(4 * c + r)];
    joint_matrix.push_back(global(skin.joints[j]) * inv);
  }
  const auto& prim = m.meshes.at(0).primitives.at(0);
  const std::vector<double> pos = read_accessor(m, prim.attributes.at("POSITION"));
  const size_t nv = pos.size() / 3;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(nv), 3);
  for (int set = 0; prim.attributes.count("JOINTS_" + std::to_string(set)); ++set) {
    const std::vector<double> joints = read_accessor(m, prim.attributes.at("JOINTS_" + std::to_string(set)));
    const std::vector<double> weights = read_accessor(m, prim.attributes.at("WEIGHTS_" + std::to_string(set)));
    for (size_t i = 0; i < nv; ++i) {
      const Eigen::Vector4d v(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2], 1.0);
      for (size_t c = 0; c < 4; ++c) {
        const double w = weights[4 * i + c];
        if (w != 0) P.row(static_cast<Eigen::Index>(i)) += w * (joint_matrix.at(static_cast<size_t>(joints[4 * i + c])) * v).head<3>().transpose();
      }
    }
  }
  return P;
}

// Max and RMS of |file frame - exact| over every frame and vertex (the bar's glTF vertices are its
// vertices: no UVs).
SkinDeviation file_deviation(const std::string& path, const CageAnimation& a) {
  const tinygltf::Model m = cw_test::load_gltf(path);
  SkinDeviation d;
  double sum = 0;
  size_t count = 0;
  for (size_t k = 0; k < a.times.size(); ++k) {
    const Eigen::MatrixXd P = skin_frame_from_file(m, k);
    EXPECT_EQ(P.rows(), a.exact[k].rows());
    if (P.rows() != a.exact[k].rows()) return d;
    const Eigen::VectorXd e = (P - a.exact[k]).rowwise().norm();
    d.max = std::max(d.max, e.maxCoeff());
    sum += e.squaredNorm();
    count += static_cast<size_t>(e.size());
  }
  d.rms = std::sqrt(sum / static_cast<double>(count));
  return d;
}

void expect_no_issues(const std::string& path) {
  const cw_test::CommandResult r = cw_test::validate_gltf({path});
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("errors: 0 warnings: 0"), std::string::npos) << r.output;
}

}  // namespace

TEST(CageSkin, FileFramesMatchTheReportedDeviation) {
  const BarScene s;
  const CageBinding binding = bind_cage(s.bar.V, s.cage, CoordMethod::MeanValue);
  const CageAnimation a = sample(binding, s.track, 8);
  const double diag = bbox_diagonal(s.bar.V);
  for (int K : {4, 8}) {
    const std::string path = (out_dir() / ("bar_skin" + std::to_string(K) + ".glb")).string();
    const CageSkin skin = make_cage_skin(s.bar.V, binding, a.times, a.cages, a.exact, K, path);
    write_cage_skin_animation(path, s.bar, skin.animation);
    const tinygltf::Model m = cw_test::load_gltf(path);
    // One joint per cage vertex, each a child of one root with a translation and nothing else, one
    // translation channel per joint following its cage vertex.
    ASSERT_EQ(m.skins.size(), 1u);
    ASSERT_EQ(m.skins[0].joints.size(), static_cast<size_t>(s.cage.V.rows()));
    std::set<int> roots;
    for (int j : m.skins[0].joints)
      for (size_t n = 0; n < m.nodes.size(); ++n)
        for (int c : m.nodes[n].children)
          if (c == j) roots.insert(static_cast<int>(n));
    EXPECT_EQ(roots.size(), 1u);
    EXPECT_EQ(m.animations.at(0).channels.size(), static_cast<size_t>(s.cage.V.rows()));
    for (const auto& ch : m.animations[0].channels) EXPECT_EQ(ch.target_path, "translation");
    const auto& prim = m.meshes.at(0).primitives.at(0);
    EXPECT_EQ(prim.attributes.count("WEIGHTS_1"), K == 8 ? 1u : 0u);
    // The file, evaluated as glTF specifies, is as far from W * C as reported.
    const SkinDeviation file = file_deviation(path, a);
    const SkinDeviation& reported = skin.report.fitted;
    std::printf("bar, MVC, %d influences: fitted max %.4f%% RMS %.4f%%, top-K max %.4f%% RMS %.4f%%, file max %.4f%%\n", K,
                100 * reported.max / diag, 100 * reported.rms / diag, 100 * skin.report.topk.max / diag,
                100 * skin.report.topk.rms / diag, 100 * file.max / diag);
    EXPECT_NEAR(file.max, reported.max, 2e-6 * diag);
    EXPECT_NEAR(file.rms, reported.rms, 2e-6 * diag);
    EXPECT_GT(reported.max, 1e-5 * diag) << "this animation is not exactly representable with " << K << " joints";
    EXPECT_LT(reported.max, 0.5 * skin.report.topk.max);
    EXPECT_LT(reported.rms, 0.5 * skin.report.topk.rms);
    expect_no_issues(path);
  }
}

TEST(CageSkin, EveryWeightKeptIsWTimesCToFloatPrecision) {
  // Inside a convex cage MVC are positive, so with K = all joints (26, stored in 7 sets of 4) the fit
  // keeps W's row and the skin is the cage deformation itself.
  const BarScene s;
  const CageBinding binding = bind_cage(s.bar.V, s.cage, CoordMethod::MeanValue);
  ASSERT_GT(binding.W.to_dense().minCoeff(), 0);
  const CageAnimation a = sample(binding, s.track, 8);
  const int K = 4 * ((static_cast<int>(s.cage.V.rows()) + 3) / 4);
  const std::string path = (out_dir() / "bar_skin_all.gltf").string();
  const CageSkin skin = make_cage_skin(s.bar.V, binding, a.times, a.cages, a.exact, K, path);
  write_cage_skin_animation(path, s.bar, skin.animation);
  const double diag = bbox_diagonal(s.bar.V);
  EXPECT_LT(skin.report.fitted.max, 1e-6 * diag);
  EXPECT_LT(file_deviation(path, a).max, 1e-6 * diag);
  expect_no_issues(path);
}

TEST(CageSkin, GreenCoordinatesAreFittedAndTheirDeviationReported) {
  // Green coordinates' face terms are no function of the cage vertices: no skin of translation
  // joints is exact, but the fit still beats top-K and the report says what the file does.
  const BarScene s;
  const CageBinding binding = bind_cage(s.bar.V, s.cage, CoordMethod::Green);
  const CageAnimation a = sample(binding, s.track, 8);
  const std::string path = (out_dir() / "bar_skin_gc.glb").string();
  const CageSkin skin = make_cage_skin(s.bar.V, binding, a.times, a.cages, a.exact, 4, path);
  write_cage_skin_animation(path, s.bar, skin.animation);
  const double diag = bbox_diagonal(s.bar.V);
  const SkinDeviation file = file_deviation(path, a);
  std::printf("bar, GC, 4 influences: fitted max %.4f%% RMS %.4f%%, top-K max %.4f%% RMS %.4f%%\n",
              100 * skin.report.fitted.max / diag, 100 * skin.report.fitted.rms / diag,
              100 * skin.report.topk.max / diag, 100 * skin.report.topk.rms / diag);
  EXPECT_NEAR(file.max, skin.report.fitted.max, 2e-6 * diag);
  EXPECT_NEAR(file.rms, skin.report.fitted.rms, 2e-6 * diag);
  EXPECT_GT(skin.report.fitted.max, 1e-4 * diag);
  EXPECT_LT(skin.report.fitted.rms, skin.report.topk.rms);
  expect_no_issues(path);
}

TEST(CageSkin, WithoutPosesTheWeightsFitABasisOfCageMotions) {
  const BarScene s;
  const CageBinding binding = bind_cage(s.bar.V, s.cage, CoordMethod::MeanValue);
  const CageSkin skin = make_cage_skin(s.bar.V, binding, {}, {}, {}, 4, "basis");
  EXPECT_TRUE(skin.report.fitted_to_basis);
  const SkinInfluences& inf = skin.animation.influences;
  ASSERT_EQ(inf.weights.rows(), s.bar.V.rows());
  EXPECT_GE(inf.weights.minCoeff(), 0.0f);
  for (Eigen::Index i = 0; i < inf.weights.rows(); ++i) EXPECT_NEAR(inf.weights.row(i).sum(), 1.0f, 1e-6);
  // Weights that never saw the animation, measured on it against top-K.
  const CageAnimation a = sample(binding, s.track, 8);
  std::vector<Eigen::MatrixXd> t;
  for (const auto& c : a.cages) t.push_back(c - binding.rest_cage);
  const SkinDeviation basis = skin_deviation(s.bar.V, inf, t, a.exact);
  const SkinDeviation topk = skin_deviation(s.bar.V, topk_skin_weights(binding.W.to_dense(), 4), t, a.exact);
  const double diag = bbox_diagonal(s.bar.V);
  std::printf("bar, MVC, 4 influences fitted to the basis: max %.4f%% RMS %.4f%% on the animation (top-K %.4f%% / %.4f%%)\n",
              100 * basis.max / diag, 100 * basis.rms / diag, 100 * topk.max / diag, 100 * topk.rms / diag);
  EXPECT_LT(basis.rms, topk.rms);
}

// The issue's figures: the default scene's cage animation (rest -> posed -> rest, smooth, 24 fps,
// 121 frames): a file of at most 2 MB at 4 influences, and fitted weights at most 0.7% (4) and 0.4%
// (8) of the diagonal at the worst vertex and frame, at most half of what top-K + renormalisation gives.
TEST(CageSkin, DefaultSceneMeetsTheTargets) {
  const Mesh mesh = read_obj(resource_path("assets/creature.obj"));
  const Mesh cage = read_obj(resource_path("assets/creature_cage.obj"));
  const Mesh posed = read_obj(resource_path("assets/creature_cage_posed.obj"));
  const CageBinding binding = bind_cage(mesh.V, cage, CoordMethod::MeanValue);
  KeyframeTrack track("cage_pose");
  track.add_key(0, cage.V, Interpolation::Smooth);
  track.add_key(2.5, posed.V, Interpolation::Smooth);
  track.add_key(5, cage.V, Interpolation::Smooth);
  const CageAnimation a = sample(binding, track, 24);
  ASSERT_EQ(a.times.size(), 121u);
  const double diag = bbox_diagonal(mesh.V);
  for (int K : {4, 8}) {
    const CageSkin skin = make_cage_skin(mesh.V, binding, a.times, a.cages, a.exact, K, "default scene");
    const double fitted = skin.report.fitted.max / diag, topk = skin.report.topk.max / diag;
    const size_t bytes = format_cage_skin_animation(mesh, skin.animation, true).size();
    std::printf("default scene, %s\n", describe_cage_skin(skin.report, bytes).c_str());
    EXPECT_LE(fitted, K == 4 ? 0.007 : 0.004);
    EXPECT_LE(fitted, 0.5 * topk);
    if (K == 4) EXPECT_LE(bytes, 2000000u);
  }
}

TEST(CageSkin, BadInputIsAnErrorAndNoFile) {
  const BarScene s;
  const CageBinding binding = bind_cage(s.bar.V, s.cage, CoordMethod::MeanValue);
  const CageAnimation a = sample(binding, s.track, 4);
  const std::string path = (out_dir() / "bad_skin.glb").string();
  fs::remove(path);
  EXPECT_NE(cw_test::error_of([&] { make_cage_skin(s.bar.V, binding, a.times, a.cages, a.exact, 5, path); })
                .find("influences must be a positive multiple of 4, got 5"),
            std::string::npos);
  // More joints than JOINTS_n can index: a synthetic cage of 65,536 vertices.
  CageBinding huge;
  huge.rest_cage = Eigen::MatrixXd::Random(65536, 3);
  const std::string too_many = cw_test::error_of([&] { make_cage_skin(s.bar.V, huge, {}, {}, {}, 4, path); });
  EXPECT_NE(too_many.find(path + ": a cage skin needs one joint per cage vertex: 65536 joints is more than the 65,535"),
            std::string::npos)
      << too_many;
  CageSkinAnimation anim = make_cage_skin(s.bar.V, binding, a.times, a.cages, a.exact, 4, path).animation;
  CageSkinAnimation big = anim;
  big.rest_joints = huge.rest_cage;
  EXPECT_NE(cw_test::error_of([&] { write_cage_skin_animation(path, s.bar, big); }).find("65,535"), std::string::npos);
  CageSkinAnimation odd = anim;
  odd.influences.joints.conservativeResize(Eigen::NoChange, 5);
  odd.influences.weights.conservativeResize(Eigen::NoChange, 5);
  EXPECT_NE(cw_test::error_of([&] { write_cage_skin_animation(path, s.bar, odd); }).find("multiple of 4"),
            std::string::npos);
  CageSkinAnimation short_poses = anim;
  short_poses.joint_positions.pop_back();
  EXPECT_THROW(write_cage_skin_animation(path, s.bar, short_poses), Error);
  EXPECT_FALSE(fs::exists(path));
}

// ---- `cagewarp export-anim` with "export": "skin" ----

namespace {

struct CliSkin : ::testing::Test {
  fs::path dir = out_dir();
  BarScene s;
  void SetUp() override {
    write_obj((dir / "bar.obj").string(), s.bar);
    write_obj((dir / "cage.obj").string(), s.cage);
    Mesh posed = s.cage;
    posed.V = s.track.evaluate(0.5);
    write_obj((dir / "cage_posed.obj").string(), posed);
  }
  // A scene animating the cage rest -> posed -> rest, with `extra` inside "animation".
  std::string scene(const std::string& name, const std::string& extra) const {
    const std::string path = (dir / name).string();
    std::ofstream(path) << R"({"mesh": "bar.obj", "cage": "cage.obj", "coords": "mvc", "animation": {"fps": 8, )" << extra
                        << R"(, "cage_pose": {"interpolation": "smooth", "keys": [{"time": 0, "pose": "rest"},
        {"time": 0.5, "pose": "cage_posed.obj"}, {"time": 1, "pose": "rest"}]}}})";
    return path;
  }
  cw_test::CommandResult export_anim(const std::string& scene_path, const std::string& out) const {
    return cw_test::run_command("'" + std::string(CAGEWARP_BINARY) + "' export-anim '" + scene_path + "' -o '" + out + "'");
  }
};

}  // namespace

TEST_F(CliSkin, WritesASkinAndReportsTheDeviation) {
  for (const char* k : {"4", "8"}) {
    const std::string out = (dir / (std::string("cli_skin") + k + ".glb")).string();
    const cw_test::CommandResult r =
        export_anim(scene(std::string("skin") + k + ".json", std::string(R"("export": "skin", "influences": )") + k), out);
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find(std::string("skin: 26 joints, ") + k + " influences, deviation from the exact frames max "),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find(std::string("(top-") + k + " + renormalisation: max "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(" MB (morph targets ~"), std::string::npos) << r.output;
    const tinygltf::Model m = cw_test::load_gltf(out);
    ASSERT_EQ(m.skins.size(), 1u);
    EXPECT_EQ(m.skins[0].joints.size(), 26u);
    EXPECT_EQ(m.meshes.at(0).primitives.at(0).attributes.count("WEIGHTS_1"), k == std::string("8") ? 1u : 0u);
    expect_no_issues(out);
  }
}

TEST_F(CliSkin, BadInfluencesOrAnimationIsOneErrorAndNoFile) {
  const std::string out = (dir / "cli_bad_skin.glb").string();
  fs::remove(out);
  cw_test::CommandResult r = export_anim(scene("bad5.json", R"("export": "skin", "influences": 5)"), out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("bad5.json: animation.influences: expected 4 or 8 (joints per vertex of a cage skin), got 5"),
            std::string::npos)
      << r.output;
  r = export_anim(scene("bad_morph.json", R"("export": "morph", "influences": 8)"), out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("bad_morph.json: animation.influences applies only to a cage-pose animation exported as "
                          "\"skin\""),
            std::string::npos)
      << r.output;
  r = export_anim(scene("bad_path.json", R"("export": "skin", "object_path": {"translation": [{"time": 0, "value": [0, 0, 0]}]})"), out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("needs a skeleton-only or a cage-pose-only animation"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliSkin, MoreThan65535CageVerticesIsAnError) {
  // A (degenerate) cage of 65,536 vertices: refused before any binding, with the scene file named.
  {
    std::ofstream obj(dir / "huge_cage.obj");
    for (int i = 0; i < 65536; ++i) obj << "v " << (i % 256) << " " << (i / 256) << " 0\n";
    obj << "f 1 2 257\n";
  }
  const std::string path = (dir / "huge.json").string(), out = (dir / "cli_huge.glb").string();
  std::ofstream(path) << R"({"mesh": "bar.obj", "cage": "huge_cage.obj", "coords": "mvc", "animation": {
    "export": "skin", "cage_pose": [{"time": 0, "pose": "rest"}, {"time": 1, "pose": "rest"}]}})";
  fs::remove(out);
  const cw_test::CommandResult r = export_anim(path, out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("huge.json: animation.export \"skin\": the cage has 65536 vertices, more than the 65,535 joints"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out));
}
