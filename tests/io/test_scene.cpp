// Scene files: loading, validation errors that name the scene file, save/load round trips with
// relative paths and inline poses, atomic saves.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/geometry/box_cage.h"
#include "core/base/error.h"
#include "core/scene/scene.h"

namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

// Unit cube corners, as an OBJ; `offset` shifts them (a "posed" cage).
std::string cube_obj(double scale, double offset) {
  std::ostringstream o;
  for (int i = 0; i < 8; ++i)
    o << "v " << scale * ((i & 1) ? 1 : -1) + offset << " " << scale * ((i & 2) ? 1 : -1) << " "
      << scale * ((i & 4) ? 1 : -1) << "\n";
  o << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
  return o.str();
}

std::string tetra_obj() { return "v 0 0 0\nv 0.5 0 0\nv 0 0.5 0\nv 0 0 0.5\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"; }

class SceneFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() /
          ("cagewarp_scene_test_" + std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    write_text(dir / "data" / "mesh.obj", tetra_obj());
    write_text(dir / "data" / "cage.obj", cube_obj(1.0, 0.0));
    write_text(dir / "data" / "posed.obj", cube_obj(1.0, 0.25));
    write_text(dir / "data" / "wrong_count.obj", tetra_obj());
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir / "readonly", fs::perms::owner_all, ec);
    fs::remove_all(dir, ec);
  }
  fs::path scene_file(const std::string& json) {
    const fs::path p = dir / "data" / "scene.json";
    write_text(p, json);
    return p;
  }
  // Loads and expects a cw::Error whose message names the scene file and contains `needle`.
  void expect_error(const std::string& json, const std::string& needle) {
    const fs::path p = scene_file(json);
    try {
      cw::load_scene(p.string());
      ADD_FAILURE() << "no error for " << json;
    } catch (const cw::Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
      EXPECT_NE(msg.find(needle), std::string::npos) << "expected '" << needle << "' in: " << msg;
    }
  }
  fs::path dir;
};

}  // namespace

TEST_F(SceneFiles, LoadsMinimalFieldsWithPoseFile) {
  const fs::path p = scene_file(R"({"mesh": "mesh.obj", "cage": "cage.obj", "pose": "posed.obj", "coords": "mvc"})");
  const cw::Scene s = cw::load_scene(p.string());
  ASSERT_TRUE(s.mesh && s.cage);
  EXPECT_EQ(s.mesh->num_vertices(), 4);
  EXPECT_EQ(s.cage_vertex_count(), 8);
  EXPECT_EQ(s.method, cw::CoordMethod::MeanValue);
  EXPECT_FALSE(s.camera_from_file);
  EXPECT_EQ(fs::path(s.mesh_file), (dir / "data" / "mesh.obj").lexically_normal());
  ASSERT_EQ(s.posed_cage.rows(), 8);
  for (int i = 0; i < 8; ++i) {
    EXPECT_DOUBLE_EQ(s.posed_cage(i, 0), s.cage->V(i, 0) + 0.25);
    EXPECT_DOUBLE_EQ(s.posed_cage(i, 1), s.cage->V(i, 1));
  }
  // No binding yet: the deformed mesh is the rest mesh.
  EXPECT_FALSE(s.binding_usable());
  EXPECT_TRUE(s.deformed_vertices().isApprox(s.mesh->V));
}

TEST_F(SceneFiles, MeshOnlySceneHasNoCage) {
  const cw::Scene s = cw::load_scene(scene_file(R"({"mesh": "mesh.obj"})").string());
  EXPECT_FALSE(s.has_cage());
  EXPECT_EQ(s.posed_cage.rows(), 0);
}

TEST_F(SceneFiles, RoundTripWritesRelativePathsAndInlinePose) {
  cw::Scene s = cw::load_scene(
      scene_file(R"({"mesh": "mesh.obj", "cage": "cage.obj", "coords": "hc", "bind": {"grid": 40},
                     "camera": {"target": [1, 2, 3], "yaw": 12.5, "pitch": -7, "distance": 4.5, "fov": 40}})")
          .string());
  s.posed_cage(3, 1) = 0.1 + 1.0 / 3.0;  // a value that needs full precision
  const fs::path out = dir / "elsewhere" / "deeper" / "saved.json";
  fs::create_directories(out.parent_path());
  cw::save_scene(s, out.string());

  const nlohmann::json doc = nlohmann::json::parse(read_text(out));
  EXPECT_EQ(doc["mesh"], "../../data/mesh.obj");
  EXPECT_EQ(doc["cage"], "../../data/cage.obj");
  ASSERT_TRUE(doc["posed_cage"].is_array());
  EXPECT_EQ(doc["posed_cage"].size(), 8u);
  EXPECT_FALSE(doc.contains("pose"));

  const cw::Scene back = cw::load_scene(out.string());
  EXPECT_EQ(back.mesh_file, s.mesh_file);
  EXPECT_EQ(back.cage_file, s.cage_file);
  EXPECT_EQ(back.posed_cage, s.posed_cage) << "inline pose must round-trip exactly";
  EXPECT_EQ(back.method, cw::CoordMethod::Harmonic);
  EXPECT_EQ(back.bind_options.grid, 40);
  EXPECT_TRUE(back.camera_from_file);
  EXPECT_EQ(back.camera.target, Eigen::Vector3d(1, 2, 3));
  EXPECT_DOUBLE_EQ(back.camera.yaw, 12.5);
  EXPECT_DOUBLE_EQ(back.camera.pitch, -7);
  EXPECT_DOUBLE_EQ(back.camera.distance, 4.5);
  EXPECT_DOUBLE_EQ(back.camera.fov, 40);
}

TEST_F(SceneFiles, GeneratedCageIsSavedInline) {
  cw::Scene s = cw::load_scene(scene_file(R"({"mesh": "mesh.obj"})").string());
  const Eigen::AlignedBox3d box(cw::bbox_min(s.mesh->V), cw::bbox_max(s.mesh->V));
  s.cage = std::make_shared<const cw::Mesh>(cw::make_box_cage(box, 2));
  s.posed_cage = s.cage->V;
  s.posed_cage(0, 2) -= 0.5;
  const fs::path out = dir / "inline.json";
  cw::save_scene(s, out.string());
  const cw::Scene back = cw::load_scene(out.string());
  ASSERT_TRUE(back.cage);
  EXPECT_TRUE(back.cage_file.empty());
  EXPECT_EQ(back.cage->V, s.cage->V);
  EXPECT_EQ(back.cage->F, s.cage->F);
  EXPECT_EQ(back.posed_cage, s.posed_cage);
}

TEST_F(SceneFiles, BadScenesNameTheSceneFileAndTheProblem) {
  expect_error(R"({"mesh": "nope.obj"})", "not found");
  expect_error(R"({"cage": "cage.obj"})", "missing \"mesh\"");
  expect_error(R"({"mesh": "mesh.obj", "cage": "missing_cage.obj"})", "not found");
  expect_error(R"({"mesh": "mesh.obj", "cage": "cage.obj", "pose": "wrong_count.obj"})", "pose count mismatch");
  expect_error(R"({"mesh": "mesh.obj", "cage": "cage.obj", "posed_cage": [[0,0,0]]})", "pose count mismatch");
  expect_error(R"({"mesh": "mesh.obj", "cage": "cage.obj", "posed_cage": [[0,0]]})", "[x, y, z]");
  expect_error(R"({"mesh": "mesh.obj", "cage": "cage.obj", "posed_cage": [[0,"a",0]]})", "must be a number");
  expect_error(R"({"mesh": "mesh.obj", "cage": "cage.obj", "coords": "splines"})", "coords");
  expect_error(R"({"mesh": "mesh.obj", "pose": "posed.obj"})", "needs a \"cage\"");
  expect_error(R"({"mesh": "mesh.obj", "colour": 3})", "unknown field");
  expect_error(R"({"mesh": "mesh.obj", "camera": {"distance": -1}})", "distance");
  expect_error(R"({"mesh": "mesh.obj", "bind": {"grid": 2.5}})", "grid");
  expect_error(R"({"mesh": "mesh.obj",)", "invalid JSON");
  expect_error(R"([1, 2])", "JSON object");
  expect_error(R"({"mesh": "mesh.obj", "cage": {"vertices": [[0,0,0]], "faces": [[0, 1, 2]]}})", "references vertex");
  // A broken mesh file: the message names the scene and passes on the mesh loader's problem.
  write_text(dir / "data" / "broken.obj", "v 0 0 0\nf 1 2 3\n");
  expect_error(R"({"mesh": "broken.obj"})", "broken.obj");
}

TEST_F(SceneFiles, MissingSceneFileIsAnError) {
  EXPECT_THROW(cw::load_scene((dir / "absent.json").string()), cw::Error);
}

TEST_F(SceneFiles, FailedSaveLeavesTheOldFileIntact) {
  const cw::Scene s = cw::load_scene(scene_file(R"({"mesh": "mesh.obj", "cage": "cage.obj"})").string());

  // 1. Read-only folder (only meaningful when not running as root, who may write anyway).
  const fs::path ro = dir / "readonly";
  fs::create_directories(ro);
  write_text(ro / "scene.json", "old contents");
  fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
  if (::access(ro.c_str(), W_OK) != 0) {
    EXPECT_THROW(cw::save_scene(s, (ro / "scene.json").string()), cw::Error);
    EXPECT_EQ(read_text(ro / "scene.json"), "old contents");
  }
  fs::permissions(ro, fs::perms::owner_all);

  // 2. The final rename fails (the target is a non-empty folder): it stays as it was, no temp files.
  const fs::path target = dir / "out" / "scene.json";
  write_text(target / "keep.txt", "old contents");
  EXPECT_THROW(cw::save_scene(s, target.string()), cw::Error);
  EXPECT_EQ(read_text(target / "keep.txt"), "old contents");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir / "out")) entries += e.path().filename() != "scene.json";
  EXPECT_EQ(entries, 0) << "temporary file left behind";

  // 3. A scene that cannot be serialised (no mesh) writes nothing.
  write_text(dir / "old.json", "old contents");
  EXPECT_THROW(cw::save_scene(cw::Scene{}, (dir / "old.json").string()), cw::Error);
  EXPECT_EQ(read_text(dir / "old.json"), "old contents");

  // 4. A successful save replaces the file completely.
  cw::save_scene(s, (dir / "old.json").string());
  EXPECT_NO_THROW(cw::load_scene((dir / "old.json").string()));
}

TEST_F(SceneFiles, SceneFromFilesStartsAtRest) {
  const cw::Scene s =
      cw::scene_from_files((dir / "data" / "mesh.obj").string(), (dir / "data" / "cage.obj").string());
  ASSERT_TRUE(s.cage);
  EXPECT_EQ(s.posed_cage, s.cage->V);
  EXPECT_TRUE(s.path.empty());
}

TEST(SceneSelection, SanitizeSortsDeduplicatesAndDropsOutOfRange) {
  cw::Scene s;
  s.cage = std::make_shared<const cw::Mesh>(
      cw::make_box_cage(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()), 1));
  s.selection = {5, 2, 99, 2, -1, 7};
  s.sanitize_selection();
  EXPECT_EQ(s.selection, (std::vector<int>{2, 5, 7}));
}

TEST_F(SceneFiles, TimelineKeysRoundTripAndOtherAnimationFieldsAreKept) {
  const fs::path p = scene_file(R"({"mesh": "mesh.obj", "cage": "cage.obj",
    "animation": {"fps": 30, "loop": true,
                  "object_path": {"translation": [{"time": 0, "value": [0, 0, 0]}]},
                  "cage_pose": {"interpolation": "smooth",
                                "keys": [{"time": 0, "pose": "rest"}, {"time": 2, "pose": "posed.obj"}]}},
    "stack_keys": {"0.k": [{"time": 0, "value": 0}, {"time": 2, "value": 3}]},
    "stack": {"deformers": [{"type": "twist", "k": 0}]}})");
  cw::Scene scene = cw::load_scene(p.string());
  ASSERT_EQ(scene.timeline.pose.size(), 2);
  EXPECT_EQ(scene.timeline.fps, 30);
  EXPECT_TRUE(scene.timeline.loop);
  EXPECT_EQ(scene.timeline.pose.keys()[0].interpolation, cw::Interpolation::Smooth);
  EXPECT_DOUBLE_EQ(scene.timeline.pose.keys()[1].value(0, 0), -0.75);  // posed cube: x shifted by 0.25
  ASSERT_EQ(scene.timeline.params.count("0.k"), 1u);

  // At t = 2 (looping wraps only beyond the last key): posed cage and k = 3.
  scene.timeline.time = 2.0;
  scene.timeline.loop = false;
  EXPECT_TRUE(cw::apply_timeline(scene));
  EXPECT_DOUBLE_EQ(scene.posed_cage(0, 0), -0.75);
  const nlohmann::json stack = nlohmann::json::parse(scene.stack->to_json_text());
  EXPECT_DOUBLE_EQ(stack["deformers"][0]["k"].get<double>(), 3.0);

  const fs::path saved = dir / "out" / "saved.json";
  fs::create_directories(saved.parent_path());
  cw::save_scene(scene, saved.string());
  const nlohmann::json doc = nlohmann::json::parse(read_text(saved));
  EXPECT_TRUE(doc["animation"].contains("object_path")) << "fields the editor does not edit are kept";
  EXPECT_EQ(doc["animation"]["cage_pose"]["keys"].size(), 2u);
  const cw::Scene again = cw::load_scene(saved.string());
  ASSERT_EQ(again.timeline.pose.size(), 2);
  EXPECT_LT((again.timeline.pose.keys()[1].value - scene.timeline.pose.keys()[1].value).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(again.timeline.params.at("0.k").size(), 2);
}

TEST_F(SceneFiles, BadTimelineKeysNameTheSceneAndTheKey) {
  auto error_of = [&](const std::string& json) {
    try {
      cw::load_scene(scene_file(json).string());
    } catch (const cw::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string wrong_count = error_of(R"({"mesh": "mesh.obj", "cage": "cage.obj",
    "animation": {"cage_pose": [{"time": 0, "pose": "rest"}, {"time": 1, "pose": [[0, 0, 0]]}]}})");
  EXPECT_NE(wrong_count.find("scene.json"), std::string::npos) << wrong_count;
  EXPECT_NE(wrong_count.find("key 2"), std::string::npos) << wrong_count;
  const std::string order = error_of(R"({"mesh": "mesh.obj", "cage": "cage.obj",
    "animation": {"cage_pose": [{"time": 1, "pose": "rest"}, {"time": 0, "pose": "rest"}]}})");
  EXPECT_NE(order.find("out of order"), std::string::npos) << order;
  const std::string no_cage = error_of(R"({"mesh": "mesh.obj",
    "animation": {"cage_pose": [{"time": 0, "pose": "rest"}]}})");
  EXPECT_NE(no_cage.find("needs a \"cage\""), std::string::npos) << no_cage;
  const std::string bad_keys = error_of(R"({"mesh": "mesh.obj", "stack_keys": {"0.k": [{"time": 0}]}})");
  EXPECT_NE(bad_keys.find("stack_keys.0.k"), std::string::npos) << bad_keys;
}
