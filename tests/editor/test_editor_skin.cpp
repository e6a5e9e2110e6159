// The editor's Skin tool (issue #6). Model level, without a window: the bone-chain commands through the
// History against cw::linear_blend_skinning, the view-axis rotation, undo, the scene-file round trip
// (what core/scene/scene_animation reads back equals what the editor shows) and bad input. End to end, under
// Xvfb: a script creates a chain, picks and drags joints, exports and saves; the exported mesh is the
// LBS of the rest mesh, undo restores it, and `cagewarp export-anim` of the saved scene writes a glTF
// skin that passes the Khronos validator.
#include <gtest/gtest.h>

#include "tests/test_meshes.h"
#include "tests/test_util.h"
#include <sys/wait.h>
#include <tiny_gltf.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/editor_skin.h"
#include "core/animation/euler_angles.h"
#include "core/base/error.h"
#include "core/io/mesh_io.h"
#include "core/base/resources.h"
#include "core/scene/scene.h"
#include "core/scene/scene_animation.h"

namespace fs = std::filesystem;
using cw::app::BoneChainParams;
using cw::app::History;
using cw::app::SkinState;
using cw_test::error_of;

namespace {

// Reference LBS for a chain and an axis-angle pose, straight from core (not through W * C).
Eigen::MatrixXd reference_lbs(const cw::Mesh& mesh, const BoneChainParams& c, const Eigen::MatrixXd& pose) {
  const cw::Skeleton skeleton = cw::make_bone_chain(c.start, c.end, c.bones, "bone");
  cw::BoneWeightOptions options;
  options.power = c.power;
  options.smoothing_iterations = c.smoothing;
  const Eigen::MatrixXd weights = cw::bone_weights(mesh.V, mesh.F, skeleton, options);
  return cw::linear_blend_skinning(mesh.V, weights, skeleton.skinning_transforms(cw::axis_angle_rotations(pose)));
}

class SkinModel : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = cw_test::fresh_test_dir("cagewarp_editor_skin");
    const cw::Mesh bar = cw_test::make_bar(17, 12, 0.15, 2.0);
    cw::save_mesh((dir / "bar.obj").string(), bar);
    scene = cw::scene_from_files((dir / "bar.obj").string());
    diagonal = cw::bbox_diagonal(scene.mesh->V);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir);
  }
  fs::path dir;
  cw::Scene scene;
  SkinState skin;
  History history;
  double diagonal = 1;
};

}  // namespace

TEST_F(SkinModel, DefaultChainRunsAlongTheLongestAxis) {
  const BoneChainParams c = cw::app::default_bone_chain(*scene.mesh, 3);
  EXPECT_EQ(c.bones, 3);
  EXPECT_LT((c.start - Eigen::Vector3d(0, 0, 0)).norm(), 1e-12);
  EXPECT_LT((c.end - Eigen::Vector3d(0, 0, 2)).norm(), 1e-12);
}

TEST_F(SkinModel, ScriptChainArguments) {
  const BoneChainParams c = cw::app::parse_bone_chain_args("5 power=2.5 smoothing=3 start=0,0,0.5 end=0,1,2", *scene.mesh);
  EXPECT_EQ(c.bones, 5);
  EXPECT_EQ(c.power, 2.5);
  EXPECT_EQ(c.smoothing, 3);
  EXPECT_EQ(c.start, Eigen::Vector3d(0, 0, 0.5));
  EXPECT_EQ(c.end, Eigen::Vector3d(0, 1, 2));
  EXPECT_TRUE(cw::app::parse_bone_chain_args("2", *scene.mesh) == cw::app::default_bone_chain(*scene.mesh, 2));
  using cw::app::parse_bone_chain_args;
  EXPECT_NE(error_of([&] { parse_bone_chain_args("x", *scene.mesh); }).find("bone count first, got 'x'"), std::string::npos);
  EXPECT_NE(error_of([&] { parse_bone_chain_args("2 power=", *scene.mesh); }).find("power expects a number"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_bone_chain_args("2 smoothing=1.5", *scene.mesh); }).find("whole number"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_bone_chain_args("2 end=1,2", *scene.mesh); }).find("end expects x,y,z"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_bone_chain_args("2 twist=1", *scene.mesh); }).find("unknown option 'twist=1'"),
            std::string::npos);
}

TEST_F(SkinModel, ChainPoseUndoAgainstLinearBlendSkinning) {
  BoneChainParams c = cw::app::default_bone_chain(*scene.mesh, 4);
  c.power = 3;
  c.smoothing = 2;
  history.execute(cw::app::make_create_bone_chain(scene, skin, c), scene);
  ASSERT_TRUE(skin.present());
  EXPECT_EQ(history.undo_name(), "Create bone chain (4 bones)");
  EXPECT_EQ(skin.binding->W.rows(), scene.mesh->V.rows());
  EXPECT_EQ(skin.binding->W.cols(), 16);
  EXPECT_LT((cw::app::skinned_positions(skin) - scene.mesh->V).cwiseAbs().maxCoeff(), 1e-12 * diagonal)
      << "the rest pose reproduces the mesh";

  // A slider drag on joint 1 (merged: one undo step), then joint 2 set numerically.
  for (double deg : {10.0, 20.0, 30.0})
    history.execute(cw::app::make_set_joint_rotation(skin, 1, Eigen::Vector4d(1, 0, 0, deg)), scene, true);
  history.close_merge();
  history.execute(cw::app::make_set_joint_rotation(skin, 2, Eigen::Vector4d(0, 1, 0, -25)), scene);
  EXPECT_EQ(history.undo_count(), 3u);
  Eigen::MatrixXd pose = cw::app::rest_pose_values(4);
  pose.row(1) << 1, 0, 0, 30;
  pose.row(2) << 0, 1, 0, -25;
  const Eigen::MatrixXd expected = reference_lbs(*scene.mesh, c, pose);
  const Eigen::MatrixXd shown = cw::app::skinned_positions(skin);
  EXPECT_LT((shown - expected).cwiseAbs().maxCoeff(), 1e-9 * diagonal);
  EXPECT_GT((shown - scene.mesh->V).rowwise().norm().maxCoeff(), 0.2) << "the pose must move the far end";
  // The first bone is not rotated: the root end barely moves (inverse-distance weights are never 0).
  EXPECT_LT((shown.row(0) - scene.mesh->V.row(0)).norm(), 0.05 * (shown - scene.mesh->V).rowwise().norm().maxCoeff());

  history.undo(scene);
  history.undo(scene);
  EXPECT_LT((cw::app::skinned_positions(skin) - scene.mesh->V).cwiseAbs().maxCoeff(), 1e-12 * diagonal)
      << "undo restores the rest pose";
  history.redo(scene);
  pose.row(2) << 1, 0, 0, 0;
  EXPECT_LT((cw::app::skinned_positions(skin) - reference_lbs(*scene.mesh, c, pose)).cwiseAbs().maxCoeff(),
            1e-9 * diagonal);
  history.undo(scene);
  history.undo(scene);
  EXPECT_FALSE(skin.present()) << "undo of the chain removes the skeleton";
}

TEST_F(SkinModel, RotateJointTurnsTheBoneAboutTheAxisThroughTheJoint) {
  history.execute(cw::app::make_create_bone_chain(scene, skin, cw::app::default_bone_chain(*scene.mesh, 4)), scene);
  history.execute(cw::app::make_set_joint_rotation(skin, 1, Eigen::Vector4d(0, 1, 0, 20)), scene);
  Eigen::MatrixXd j0, t0, j1, t1;
  cw::app::posed_bones(skin, j0, t0);
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, -0.5).normalized();
  SkinState turned = skin;
  turned.pose = cw::app::rotate_joint(skin, 2, axis, 35);
  cw::app::posed_bones(turned, j1, t1);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(35 * M_PI / 180, axis).toRotationMatrix();
  EXPECT_LT((j1.row(2) - j0.row(2)).norm(), 1e-12) << "the joint stays where its parents put it";
  for (int b = 2; b < 4; ++b)  // the bone and its child turn rigidly about the joint
    EXPECT_LT((t1.row(b).transpose() - (j0.row(2).transpose() + R * (t0.row(b) - j0.row(2)).transpose())).norm(),
              1e-9);
  EXPECT_LT((t1.topRows(2) - t0.topRows(2)).norm(), 1e-12) << "parents do not move";
  EXPECT_NEAR(turned.pose.row(1).norm(), skin.pose.row(1).norm(), 1e-12);
}

TEST_F(SkinModel, AxisAngleRoundTrip) {
  for (const Eigen::Vector4d& aa : {Eigen::Vector4d(0, 0, 1, 30), Eigen::Vector4d(1, 1, 0, -120),
                                    Eigen::Vector4d(0, 1, 0, 179), Eigen::Vector4d(1, 0, 0, 0)}) {
    Eigen::MatrixXd row = aa.transpose();
    const Eigen::Quaterniond q = cw::axis_angle_rotations(row)[0];
    Eigen::MatrixXd back = cw::app::axis_angle_degrees(q).transpose();
    EXPECT_LT(q.angularDistance(cw::axis_angle_rotations(back)[0]), 1e-12);
    EXPECT_GE(back(0, 3), 0.0);
    EXPECT_LE(back(0, 3), 180.0 + 1e-9);
  }
}

TEST_F(SkinModel, SceneRoundTripIsWhatExportAnimReads) {
  BoneChainParams c = cw::app::default_bone_chain(*scene.mesh, 3);
  c.power = 5;
  c.smoothing = 1;
  history.execute(cw::app::make_create_bone_chain(scene, skin, c), scene);
  Eigen::MatrixXd bent = cw::app::rest_pose_values(3);
  bent.row(1) << 1, 0, 0, 40;
  bent.row(2) << 0, 1, 0, 30;
  history.execute(cw::app::make_set_skin_keys(skin, cw::with_key(skin.keys, 0.0, skin.pose), "key"), scene);
  history.execute(cw::app::make_set_skin_pose(skin, bent, "bend"), scene);
  history.execute(cw::app::make_set_skin_keys(skin, cw::with_key(skin.keys, 2.0, skin.pose), "key"), scene);
  ASSERT_EQ(skin.keys.size(), 2);

  cw::app::store_skeleton(scene, skin);
  const std::string saved = (dir / "skinned.json").string();
  cw::save_scene(scene, saved);
  cw::Scene loaded = cw::load_scene(saved);
  const SkinState back = cw::app::skin_from_scene(loaded);
  ASSERT_TRUE(back.present());
  EXPECT_TRUE(back.binding->chain == c);
  EXPECT_EQ(back.keys.size(), 2);
  EXPECT_LT((back.binding->weights - skin.binding->weights).cwiseAbs().maxCoeff(), 1e-12);

  // export-anim's evaluation at t = 1 (halfway, linear in the axis-angle numbers) equals the editor's
  // mesh after scrubbing to t = 1.
  cw::SceneAnimation anim = cw::load_scene_animation(saved, loaded);
  ASSERT_TRUE(anim.skeleton_only());
  anim.bind(loaded);
  SkinState scrubbed = back;
  scrubbed.pose = back.keys.evaluate(1.0);
  Eigen::MatrixXd half = cw::app::rest_pose_values(3);
  half.row(1) << 1, 0, 0, 20;
  half.row(2) << 0.5, 0.5, 0, 15;
  EXPECT_LT((scrubbed.pose - half).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((anim.positions_at(1.0) - cw::app::skinned_positions(scrubbed)).cwiseAbs().maxCoeff(), 1e-9 * diagonal);

  // Removing the skeleton removes it from the file; other animation fields stay.
  history.execute(cw::app::make_remove_skeleton(skin), scene);
  cw::app::store_skeleton(scene, skin);
  EXPECT_EQ(scene.timeline.other_animation, "");
  EXPECT_FALSE(cw::app::skin_from_scene(scene).present());
}

TEST_F(SkinModel, UnkeyedPoseIsSavedAsOneKey) {
  history.execute(cw::app::make_create_bone_chain(scene, skin, cw::app::default_bone_chain(*scene.mesh, 2)), scene);
  history.execute(cw::app::make_set_joint_rotation(skin, 1, Eigen::Vector4d(1, 0, 0, 45)), scene);
  const nlohmann::json j = cw::app::skeleton_json(skin);
  ASSERT_EQ(j["pose"]["keys"].size(), 1u);
  EXPECT_EQ(j["pose"]["keys"][0]["rotations"][1][3].get<double>(), 45.0);
}

TEST_F(SkinModel, BadInputIsAClearError) {
  BoneChainParams c = cw::app::default_bone_chain(*scene.mesh, 0);
  EXPECT_NE(error_of([&] { cw::app::bind_skin(scene.mesh, c); }).find("bone count must be 1 to 32, got 0"),
            std::string::npos);
  c.bones = 33;
  EXPECT_NE(error_of([&] { cw::app::bind_skin(scene.mesh, c); }).find("got 33"), std::string::npos);
  c.bones = 2;
  c.end = c.start;
  EXPECT_NE(error_of([&] { cw::app::bind_skin(scene.mesh, c); }).find("start and end must be finite and differ"),
            std::string::npos);
  c = cw::app::default_bone_chain(*scene.mesh, 2);
  c.power = 0;
  EXPECT_NE(error_of([&] { cw::app::bind_skin(scene.mesh, c); }).find("power"), std::string::npos);
  EXPECT_NE(error_of([&] { cw::app::make_set_joint_rotation(skin, 0, Eigen::Vector4d(1, 0, 0, 1)); })
                .find("no skeleton"),
            std::string::npos);
  EXPECT_EQ(history.undo_count(), 0u) << "a failed command is not recorded";

  // A scene that animates the cage cannot get a skeleton (export-anim would reject both).
  cw::Scene caged = scene;
  caged.cage = std::make_shared<const cw::Mesh>(cw_test::cube_cage());
  caged.posed_cage = caged.cage->V;
  caged.timeline.pose = cw::with_key(caged.timeline.pose, 0.0, caged.posed_cage);
  EXPECT_NE(error_of([&] {
              cw::app::make_create_bone_chain(caged, skin, cw::app::default_bone_chain(*caged.mesh, 2));
            }).find("cage pose keys"),
            std::string::npos);

  // A malformed skeleton in a scene file names the file and the JSON location.
  const fs::path bad = dir / "bad.json";
  std::ofstream(bad) << R"({"mesh": "bar.obj", "animation": {"skeleton": {"chain": {"bones": 2},
      "pose": [{"time": 0, "rotations": [[1, 0, 0, 0]]}]}}})";
  const cw::Scene loaded = cw::load_scene(bad.string());
  const std::string message = error_of([&] { cw::app::skin_from_scene(loaded); });
  EXPECT_NE(message.find(bad.string()), std::string::npos) << message;
  EXPECT_NE(message.find("animation.skeleton.pose key 1.rotations"), std::string::npos) << message;
}

// ---- end to end: the real editor under Xvfb ----

namespace {

using CommandRun = cw_test::CommandResult;
CommandRun run(const std::string& command) { return cw_test::run_command(command); }

Eigen::MatrixXd pose_of_key(const nlohmann::json& scene, size_t key) {
  const nlohmann::json& rotations = scene["animation"]["skeleton"]["pose"]["keys"][key]["rotations"];
  Eigen::MatrixXd pose(Eigen::Index(rotations.size()), 4);
  for (size_t b = 0; b < rotations.size(); ++b)
    for (int k = 0; k < 4; ++k) pose(Eigen::Index(b), k) = rotations[b][size_t(k)].get<double>();
  return pose;
}

}  // namespace

TEST_F(SkinModel, EditorScriptCreatesPosesExportsAndSavesASkin) {
  ASSERT_TRUE(cw_test::on_path("xvfb-run")) << "needs xvfb-run (Debian: apt-get install xvfb xauth)";
  ASSERT_TRUE(cw_test::on_path("node")) << "needs node for the glTF validator";
  const std::string scene_path = cw::resource_path("assets/default_scene.json");
  const cw::Scene original = cw::load_scene(scene_path);
  const fs::path posed = dir / "posed.obj", rest = dir / "rest.obj", keyed = dir / "keyed.obj";
  const fs::path saved = dir / "saved.json", saved_keys = dir / "saved_keys.json";
  const fs::path deleted = dir / "deleted.obj", restored = dir / "restored.obj";
  std::ofstream(dir / "script.txt") << "bone-chain 4 power=4 smoothing=2\n"
                                       "frame-all\n"
                                       "click-joint 2\n"
                                       "expect-joint 2\n"
                                       "drag-joint 2 0 -60\n"
                                       "pose-joint 1 1 0 0 30\n"
                                       "check-gpu\n"
                                       "export " << posed.string() << "\n"
                                    << "save-scene " << saved.string() << "\n"
                                    << "undo\nundo\n"
                                       "export " << rest.string() << "\n"
                                    << "key-pose 0\n"
                                       "pose-joint 3 0 1 0 60\n"
                                       "key-pose 2\n"
                                       "time 1\n"
                                       "check-gpu\n"
                                       "export " << keyed.string() << "\n"
                                    << "save-scene " << saved_keys.string() << "\n"
                                    << "delete-key 2\n"
                                       "time 1\n"
                                       "export " << deleted.string() << "\n"
                                    << "undo\n"
                                       "time 1\n"
                                       "export " << restored.string() << "\n"
                                    << "quit\n";
  const CommandRun r = run(cw_test::xvfb_prefix() + "'" + CAGEWARP_BINARY + "' '" + scene_path + "' --size 1024x640 --script '" +
                    (dir / "script.txt").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;

  // The saved chain and pose (one key at t = 0 holds the unkeyed pose).
  const nlohmann::json doc = nlohmann::json::parse(cw_test::read_text(saved));
  BoneChainParams c = cw::app::default_bone_chain(*original.mesh, 4);
  c.power = 4;
  c.smoothing = 2;
  const Eigen::MatrixXd pose = pose_of_key(doc, 0);
  ASSERT_EQ(pose.rows(), 4);
  EXPECT_LT((pose.row(1) - Eigen::RowVector4d(1, 0, 0, 30)).norm(), 1e-12);
  EXPECT_GT(std::abs(pose(2, 3)), 5.0) << "dragging joint 2 by 60 px must turn it";
  EXPECT_LT(pose(0, 3), 1e-12);

  // OBJ keeps vertex order and precision: the export is the LBS of the rest mesh.
  const double diag = cw::bbox_diagonal(original.mesh->V);
  const cw::Mesh got = cw::load_mesh(posed.string());
  ASSERT_EQ(got.V.rows(), original.mesh->V.rows());
  const Eigen::MatrixXd expected = reference_lbs(*original.mesh, c, pose);
  EXPECT_LT((got.V - expected).cwiseAbs().maxCoeff(), 1e-5 * diag);
  EXPECT_GT((got.V - original.mesh->V).rowwise().norm().maxCoeff(), 0.05 * diag) << "the pose must show";
  const cw::Mesh got_rest = cw::load_mesh(rest.string());
  EXPECT_LT((got_rest.V - original.mesh->V).cwiseAbs().maxCoeff(), 1e-5 * diag) << "undo restores the rest mesh";

  // Keys at 0 (rest) and 2 (joint 3 at 60 degrees about y); at t = 1 the editor shows the halfway pose.
  Eigen::MatrixXd half = cw::app::rest_pose_values(4);
  half.row(3) << 0.5, 0.5, 0, 30;
  const cw::Mesh got_keyed = cw::load_mesh(keyed.string());
  EXPECT_LT((got_keyed.V - reference_lbs(*original.mesh, c, half)).cwiseAbs().maxCoeff(), 1e-5 * diag);
  EXPECT_GT((got_keyed.V - original.mesh->V).rowwise().norm().maxCoeff(), 0.02 * diag);
  // Deleting the key at 2 leaves the rest key only; undo brings it back.
  EXPECT_LT((cw::load_mesh(deleted.string()).V - original.mesh->V).cwiseAbs().maxCoeff(), 1e-5 * diag);
  EXPECT_LT((cw::load_mesh(restored.string()).V - got_keyed.V).cwiseAbs().maxCoeff(), 1e-9 * diag);

  // export-anim of the saved scene writes a skin (4 joints, one rotation channel each) that validates.
  const std::string glb = (dir / "skin.glb").string();
  const CommandRun e = run("'" + std::string(CAGEWARP_BINARY) + "' export-anim '" + saved_keys.string() + "' -o '" + glb + "'");
  ASSERT_EQ(e.status, 0) << e.output;
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, glb)) << err;
  ASSERT_EQ(model.skins.size(), 1u);
  EXPECT_EQ(model.skins[0].joints.size(), 4u);
  ASSERT_EQ(model.animations.size(), 1u);
  EXPECT_EQ(model.animations[0].channels.size(), 4u);
  const CommandRun v = run("node '" + std::string(CAGEWARP_SOURCE_DIR) + "/tests/validate_gltf.js' '" + glb + "'");
  EXPECT_EQ(v.status, 0) << v.output;
}

// The Euler field's script form: pose-joint-euler stores the axis-angle of Rz Ry Rx.
TEST_F(SkinModel, EditorPosesAJointByEulerAngles) {
  ASSERT_TRUE(cw_test::on_path("xvfb-run")) << "needs xvfb-run (Debian: apt-get install xvfb xauth)";
  const std::string scene_path = cw::resource_path("assets/default_scene.json");
  const fs::path saved = dir / "saved.json";
  std::ofstream(dir / "script.txt") << "bone-chain 3\n"
                                       "pose-joint-euler 1 30 20 -110\n"
                                       "check-gpu\n"
                                       "save-scene " << saved.string() << "\n"
                                    << "quit\n";
  const CommandRun r = run(cw_test::xvfb_prefix() + "'" + CAGEWARP_BINARY + "' '" + scene_path + "' --size 800x500 --script '" +
                           (dir / "script.txt").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const Eigen::MatrixXd pose = pose_of_key(nlohmann::json::parse(cw_test::read_text(saved)), 0);
  ASSERT_EQ(pose.rows(), 3);
  EXPECT_LT((pose.row(1).transpose() - cw::axis_angle_from_euler_xyz(Eigen::Vector3d(30, 20, -110))).norm(), 1e-9);
  EXPECT_LT((cw::euler_xyz_from_axis_angle(pose.row(1).transpose()) - Eigen::Vector3d(30, 20, -110)).norm(), 1e-6);

  std::ofstream(dir / "bad.txt") << "bone-chain 3\npose-joint-euler 1.5 0 0 10\nquit\n";
  const CommandRun bad = run(cw_test::gui_env() + "'" + CAGEWARP_BINARY + "' '" + scene_path + "' --script '" +
                             (dir / "bad.txt").string() + "'");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("must be a non-negative integer"), std::string::npos) << bad.output;
}
