#include "core/scene/scene.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/base/error.h"
#include "core/io/json_points.h"
#include "core/scene/scene_animation.h"
#include "core/io/json_depth.h"
#include "core/io/mesh_io.h"
#include "core/base/resources.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace cw {

bool BindInputs::same_as(const BindInputs& o) const {
  return mesh == o.mesh && cage == o.cage && method == o.method && options.grid == o.options.grid &&
         options.cache_dir == o.options.cache_dir && options.threads == o.options.threads;
}

BindInputs Scene::current_bind_inputs() const { return BindInputs{mesh, cage, method, bind_options}; }

bool Scene::binding_usable() const {
  return binding && mesh && cage && binding_inputs.mesh == mesh && binding_inputs.cage == cage &&
         binding->W.rows() == mesh->V.rows() && binding->rest_cage.rows() == posed_cage.rows();
}

Eigen::MatrixXd Scene::deformed_vertices() const {
  if (!mesh) return {};
  if (!binding_usable()) return mesh->V;
  return binding->deform(posed_cage);
}

void Scene::sanitize_selection() {
  const int n = cage_vertex_count();
  std::vector<int> kept;
  for (int i : selection)
    if (i >= 0 && i < n) kept.push_back(i);
  std::sort(kept.begin(), kept.end());
  kept.erase(std::unique(kept.begin(), kept.end()), kept.end());
  selection = std::move(kept);
}

// ---- reading ----

namespace {

struct SceneReader {
  std::string scene_path;
  fs::path dir;

  [[noreturn]] void fail(const std::string& problem) const { throw Error(scene_path, problem); }

  std::string resolve(const json& value, const char* field) const {
    if (!value.is_string() || value.get<std::string>().empty())
      fail(std::string("\"") + field + "\" must be a file name");
    fs::path p(value.get<std::string>());
    if (p.is_relative()) p = dir / p;
    p = p.lexically_normal();
    std::error_code ec;
    if (!fs::is_regular_file(p, ec))
      fail(std::string(field) + " file '" + value.get<std::string>() + "' not found (looked for " + p.string() + ")");
    return p.string();
  }

  Mesh load(const std::string& file) const {
    try {
      return load_mesh(file);
    } catch (const Error& e) {
      fail(e.what());
    }
  }

  double number(const json& value, const std::string& what) const {
    if (!value.is_number()) fail(what + " must be a number");
    const double x = value.get<double>();
    if (!std::isfinite(x)) fail(what + " must be finite");
    return x;
  }

  Eigen::MatrixXd points(const json& value, const std::string& what) const {
    if (!value.is_array()) fail("\"" + what + "\" must be an array of [x, y, z] points");
    Eigen::MatrixXd P(static_cast<Eigen::Index>(value.size()), 3);
    for (size_t i = 0; i < value.size(); ++i) {
      const json& p = value[i];
      const std::string where = what + "[" + std::to_string(i) + "]";
      if (!p.is_array() || p.size() != 3) fail(where + " must be [x, y, z]");
      for (int c = 0; c < 3; ++c) P(static_cast<Eigen::Index>(i), c) = number(p[c], where);
    }
    return P;
  }
};

}  // namespace

Eigen::MatrixXd load_pose(const std::string& path, const Mesh& cage) {
  Mesh pose = load_mesh(path);
  if (pose.V.rows() != cage.V.rows())
    throw Error(path, "pose has " + std::to_string(pose.V.rows()) + " vertices but the cage has " +
                          std::to_string(cage.V.rows()));
  return pose.V;
}

// The editor's part of "animation" (cage_pose keys, fps, loop) and "stack_keys"; the rest is kept as text.
static void read_timeline(const SceneReader& r, const json& doc, Scene& scene) {
  SceneTimeline& tl = scene.timeline;
  const json a = doc.contains("animation") ? doc["animation"] : json::object();
  if (!a.is_object()) r.fail("\"animation\" must be an object");
  if (doc.contains("animation")) tl.other_animation = a.dump();
  if (a.contains("fps")) tl.fps = r.number(a["fps"], "animation.fps");
  if (!(tl.fps > 0)) r.fail("animation.fps must be positive");
  if (a.contains("loop")) {
    if (!a["loop"].is_boolean()) r.fail("animation.loop must be true or false");
    tl.loop = a["loop"].get<bool>();
  }
  if (a.contains("cage_pose")) tl.pose = parse_cage_pose_track(a["cage_pose"], scene, r.scene_path);
  if (doc.contains("stack_keys")) {
    const json& sk = doc["stack_keys"];
    if (!sk.is_object()) r.fail("\"stack_keys\" must be an object of \"ENTRY.FIELD\": [keys]");
    for (auto it = sk.begin(); it != sk.end(); ++it) {
      KeyframeTrack track("stack_keys." + it.key(), r.scene_path);
      if (!it.value().is_array()) r.fail("stack_keys." + it.key() + ": expected a list of keys");
      for (const json& key : it.value()) {
        if (!key.is_object() || !key.contains("time") || !key.contains("value"))
          r.fail("stack_keys." + it.key() + ": expected {\"time\": t, \"value\": v} keys");
        const double t = r.number(key["time"], "stack_keys time");
        if (key["value"].is_array())  // control points: a lattice's "points", a polyline's "posed"
          track.add_key(t, r.points(key["value"], "stack_keys." + it.key() + " value"));
        else
          track.add_scalar_key(t, r.number(key["value"], "stack_keys value"));
      }
      try {
        track.validate();
      } catch (const Error& e) {
        r.fail(e.what());
      }
      tl.params[it.key()] = track;
    }
  }
}

Scene load_scene(const std::string& path) {
  SceneReader r{path, fs::absolute(fs::path(path)).parent_path()};
  std::ifstream in(path, std::ios::binary);
  if (!in) r.fail("cannot open scene file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  json doc;
  try {
    doc = json::parse(buffer.str());
  } catch (const json::exception& e) {  // syntax errors, and numbers out of double range (1e999)
    r.fail(std::string("invalid JSON: ") + e.what());
  }
  check_json_depth(doc, path);
  if (!doc.is_object()) r.fail("a scene must be a JSON object");
  static const char* known[] = {"mesh", "cage", "pose", "posed_cage", "coords", "bind", "camera", "stack",
                                "animation", "stack_keys"};  // "animation": read by export-anim (README's 'Animation')
  for (auto it = doc.begin(); it != doc.end(); ++it)
    if (std::find_if(std::begin(known), std::end(known), [&](const char* k) { return it.key() == k; }) ==
        std::end(known))
      r.fail("unknown field \"" + it.key() + "\"");

  Scene scene;
  scene.path = fs::absolute(fs::path(path)).lexically_normal().string();
  if (!doc.contains("mesh")) r.fail("missing \"mesh\" (the mesh file to deform)");
  scene.mesh_file = r.resolve(doc["mesh"], "mesh");
  scene.mesh = std::make_shared<const Mesh>(r.load(scene.mesh_file));

  if (doc.contains("cage")) {
    const json& c = doc["cage"];
    if (c.is_object()) {  // inline (generated) cage
      Mesh cage;
      if (!c.contains("vertices") || !c.contains("faces")) r.fail("inline \"cage\" needs \"vertices\" and \"faces\"");
      cage.V = r.points(c["vertices"], "cage.vertices");
      const json& faces = c["faces"];
      if (!faces.is_array()) r.fail("\"cage.faces\" must be an array of index lists");
      for (size_t f = 0; f < faces.size(); ++f) {
        if (!faces[f].is_array()) r.fail("cage.faces[" + std::to_string(f) + "] must be an index list");
        std::vector<int> face;
        for (const json& i : faces[f]) {
          // get<int>() would wrap a larger integer (2^32 + 1 -> 1) onto a valid index.
          if (!i.is_number_integer() || i.get<long long>() < 0 || i.get<long long>() > INT_MAX)
            r.fail("cage.faces[" + std::to_string(f) + "] must hold vertex indices (integers from 0)");
          face.push_back(static_cast<int>(i.get<long long>()));
        }
        cage.F.push_back(std::move(face));
      }
      cage.path = "inline cage";
      try {
        check_mesh(cage);
      } catch (const Error& e) {
        r.fail(e.what());
      }
      scene.cage = std::make_shared<const Mesh>(std::move(cage));
    } else {
      scene.cage_file = r.resolve(c, "cage");
      scene.cage = std::make_shared<const Mesh>(r.load(scene.cage_file));
    }
    scene.posed_cage = scene.cage->V;
  }

  if (doc.contains("pose") && doc.contains("posed_cage")) r.fail("give either \"pose\" or \"posed_cage\", not both");
  if (doc.contains("pose") || doc.contains("posed_cage")) {
    if (!scene.cage) r.fail("a pose needs a \"cage\"");
    Eigen::MatrixXd posed;
    std::string source;
    if (doc.contains("pose")) {
      source = r.resolve(doc["pose"], "pose");
      posed = r.load(source).V;
    } else {
      posed = r.points(doc["posed_cage"], "posed_cage");
      source = "\"posed_cage\"";
    }
    if (posed.rows() != scene.cage->V.rows())
      r.fail("pose count mismatch: " + source + " has " + std::to_string(posed.rows()) + " vertices but the cage has " +
             std::to_string(scene.cage->V.rows()));
    scene.posed_cage = posed;
  }

  if (doc.contains("coords")) {
    if (!doc["coords"].is_string()) r.fail("\"coords\" must be a method name such as \"mvc\"");
    try {
      scene.method = parse_coord_method(doc["coords"].get<std::string>());
    } catch (const Error& e) {
      r.fail(std::string("\"coords\": ") + e.what());
    }
  }

  if (doc.contains("bind")) {
    const json& b = doc["bind"];
    if (!b.is_object()) r.fail("\"bind\" must be an object");
    if (b.contains("grid")) {
      const double g = r.number(b["grid"], "bind.grid");
      if (g < 4 || g > 1024 || g != std::floor(g)) r.fail("bind.grid must be an integer in [4, 1024]");
      scene.bind_options.grid = static_cast<int>(g);
    }
  }

  if (doc.contains("camera")) {
    const json& c = doc["camera"];
    if (!c.is_object()) r.fail("\"camera\" must be an object");
    CameraParams& cam = scene.camera;
    if (c.contains("target")) {
      Eigen::MatrixXd t = r.points(json::array({c["target"]}), "camera.target");
      cam.target = t.row(0).transpose();
    }
    if (c.contains("yaw")) cam.yaw = r.number(c["yaw"], "camera.yaw");
    if (c.contains("pitch")) cam.pitch = r.number(c["pitch"], "camera.pitch");
    if (c.contains("distance")) cam.distance = r.number(c["distance"], "camera.distance");
    if (c.contains("fov")) cam.fov = r.number(c["fov"], "camera.fov");
    // The renderer's camera is float: a larger value would not even convert (undefined behaviour).
    const double largest = std::max({cam.target.cwiseAbs().maxCoeff(), std::abs(cam.yaw), std::abs(cam.pitch),
                                     std::abs(cam.distance)});
    if (largest > 1e30) r.fail("camera values must be at most 1e30 in magnitude (the view is single precision)");
    if (cam.distance <= 0) r.fail("camera.distance must be positive");
    if (cam.fov <= 1 || cam.fov >= 179) r.fail("camera.fov must be between 1 and 179 degrees");
    scene.camera_from_file = true;
  }

  if (doc.contains("stack") && doc["stack"].is_object()) {
    // Inline stack (what the editor saves after editing deformers); paths in it are relative to the scene.
    try {
      scene.stack = std::make_shared<const DeformerStack>(DeformerStack::parse(doc["stack"].dump(), path));
    } catch (const Error& e) {
      r.fail(e.what());
    }
  } else if (doc.contains("stack")) {
    scene.stack_file = r.resolve(doc["stack"], "stack");
    try {
      scene.stack = std::make_shared<const DeformerStack>(DeformerStack::load(scene.stack_file));
    } catch (const Error& e) {
      r.fail(e.what());
    }
  }
  if (doc.contains("animation") || doc.contains("stack_keys")) read_timeline(r, doc, scene);
  return scene;
}

Scene scene_from_files(const std::string& mesh_path, const std::string& cage_path) {
  Scene scene;
  scene.mesh_file = fs::absolute(fs::path(mesh_path)).lexically_normal().string();
  scene.mesh = std::make_shared<const Mesh>(load_mesh(mesh_path));
  if (!cage_path.empty()) {
    scene.cage_file = fs::absolute(fs::path(cage_path)).lexically_normal().string();
    scene.cage = std::make_shared<const Mesh>(load_mesh(cage_path));
    scene.posed_cage = scene.cage->V;
  }
  return scene;
}

// ---- writing ----

static std::string relative_to(const std::string& file, const fs::path& dir) {
  const fs::path rel = fs::path(file).lexically_relative(dir);
  return rel.empty() ? file : rel.generic_string();
}

std::string scene_to_json(const Scene& scene, const std::string& scene_path) {
  if (!scene.mesh || scene.mesh_file.empty()) throw Error(scene_path, "scene has no mesh file to save");
  const fs::path dir = fs::absolute(fs::path(scene_path)).lexically_normal().parent_path();
  json doc = json::object();
  doc["mesh"] = relative_to(scene.mesh_file, dir);
  if (scene.cage) {
    if (!scene.cage_file.empty()) {
      doc["cage"] = relative_to(scene.cage_file, dir);
    } else {
      json faces = json::array();
      for (const auto& f : scene.cage->F) faces.push_back(f);
      doc["cage"] = {{"vertices", points_json(scene.cage->V)}, {"faces", faces}};
    }
    doc["posed_cage"] = points_json(scene.posed_cage);
  }
  doc["coords"] = coord_method_name(scene.method);
  doc["bind"] = {{"grid", scene.bind_options.grid}};
  doc["camera"] = {{"target", point_json(scene.camera.target)},
                   {"yaw", scene.camera.yaw},
                   {"pitch", scene.camera.pitch},
                   {"distance", scene.camera.distance},
                   {"fov", scene.camera.fov}};
  if (!scene.stack_file.empty()) {
    doc["stack"] = relative_to(scene.stack_file, dir);
  } else if (scene.stack && scene.stack->size() > 0) {
    doc["stack"] = json::parse(scene.stack->to_json_text());  // edited in the editor: saved inline
  }
  const SceneTimeline& tl = scene.timeline;
  json animation = tl.other_animation.empty() ? json::object() : json::parse(tl.other_animation);
  animation.erase("cage_pose");
  if (!tl.pose.empty() && scene.cage) {
    json keys = json::array();
    for (const Keyframe& k : tl.pose.keys())
      keys.push_back({{"time", k.time}, {"pose", points_json(k.value)}, {"interpolation", interpolation_name(k.interpolation)}});
    animation["cage_pose"] = {{"keys", keys}};
  }
  if (!animation.empty() || tl.has_keys()) {
    animation["fps"] = tl.fps;
    animation["loop"] = tl.loop;
    doc["animation"] = animation;
  }
  if (!tl.params.empty()) {
    json sk = json::object();
    for (const auto& [name, track] : tl.params) {
      json keys = json::array();
      for (const Keyframe& k : track.keys()) {
        const bool scalar = k.value.rows() == 1 && k.value.cols() == 1;
        keys.push_back({{"time", k.time}, {"value", scalar ? json(k.value(0, 0)) : points_json(k.value)}});
      }
      sk[name] = keys;
    }
    doc["stack_keys"] = sk;
  }
  return doc.dump(2) + "\n";
}

void save_scene(const Scene& scene, const std::string& path) { write_file_atomic(path, scene_to_json(scene, path)); }

bool SceneTimeline::has_keys() const {
  if (!pose.empty()) return true;
  for (const auto& [name, track] : params)
    if (!track.empty()) return true;
  return false;
}

double SceneTimeline::end_time() const {
  double end = pose.empty() ? 0.0 : pose.end_time();
  for (const auto& [name, track] : params)
    if (!track.empty()) end = std::max(end, track.end_time());
  return end;
}

KeyframeTrack with_key(const KeyframeTrack& track, double t, const Eigen::MatrixXd& value, Interpolation interpolation) {
  if (!std::isfinite(t)) throw Error(track.source(), "track '" + track.name() + "': key time must be finite");
  KeyframeTrack out(track.name(), track.source());
  bool placed = false;
  for (const Keyframe& k : track.keys()) {
    if (!placed && std::abs(k.time - t) <= 1e-9) {
      out.add_key(t, value, interpolation);
      placed = true;
      continue;
    }
    if (!placed && k.time > t) {
      out.add_key(t, value, interpolation);
      placed = true;
    }
    out.add_key(k.time, k.value, k.interpolation);
  }
  if (!placed) out.add_key(t, value, interpolation);
  out.validate();
  return out;
}

KeyframeTrack without_key(const KeyframeTrack& track, double t) {
  KeyframeTrack out(track.name(), track.source());
  for (const Keyframe& k : track.keys())
    if (std::abs(k.time - t) > 1e-9) out.add_key(k.time, k.value, k.interpolation);
  return out;
}

std::shared_ptr<const DeformerStack> stack_at(const std::shared_ptr<const DeformerStack>& stack,
                                              const std::map<std::string, KeyframeTrack>& params, double t, bool loop) {
  if (params.empty() || !stack) return stack;
  json doc = json::parse(stack->to_json_text());
  json& list = doc["deformers"];
  bool stack_changed = false;
  for (const auto& [name, track] : params) {
    const auto dot = name.find('.');
    if (track.empty() || dot == std::string::npos) continue;
    const int entry = std::atoi(name.substr(0, dot).c_str());
    const std::string field = name.substr(dot + 1);
    if (entry < 0 || entry >= int(list.size())) continue;
    json& e = list[size_t(entry)];
    json value;
    if (track.rows() == 1 && track.cols() == 1) {
      value = track.evaluate_scalar(t, loop);
    } else {  // keyed control points (#points x 3)
      value = points_json(track.evaluate(t, loop));
    }
    if (!e.contains(field) || e[field] != value) {
      e[field] = value;
      stack_changed = true;
    }
  }
  if (!stack_changed) return stack;
  return std::make_shared<const DeformerStack>(DeformerStack::parse(doc.dump(), stack->path()));
}

bool apply_timeline(Scene& scene) {
  const SceneTimeline& tl = scene.timeline;
  bool changed = false;
  if (!tl.pose.empty() && scene.cage && tl.pose.rows() == scene.cage->V.rows() && tl.pose.cols() == 3) {
    Eigen::MatrixXd pose = tl.pose.evaluate(tl.time, tl.loop);
    if (pose != scene.posed_cage) {
      scene.posed_cage = std::move(pose);
      changed = true;
    }
  }
  if (!tl.params.empty() && scene.stack) {
    std::shared_ptr<const DeformerStack> keyed = stack_at(scene.stack, tl.params, tl.time, tl.loop);
    if (keyed != scene.stack) {
      scene.stack = std::move(keyed);
      changed = true;
    }
  }
  return changed;
}

void bind_scene(Scene& scene, const ProgressFn& progress) {
  if (!scene.mesh) throw Error("scene has no mesh");
  if (!scene.cage) throw Error("scene has no cage to bind to (create a box cage or load one)");
  BindInputs inputs = scene.current_bind_inputs();
  auto binding = std::make_shared<const CageBinding>(
      bind_cage(scene.mesh->V, *scene.cage, scene.method, scene.bind_options, progress));
  scene.binding = std::move(binding);
  scene.binding_inputs = std::move(inputs);
}

}  // namespace cw
