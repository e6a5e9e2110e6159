// The "animation" section of a scene file: parsing (every error names the scene file and the JSON
// location) and per-frame evaluation. See scene_animation.h and README's 'Animation'.
#include "core/scene/scene_animation.h"

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "core/base/error.h"
#include "core/io/json_depth.h"
#include "core/io/mesh_io.h"

namespace cw {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

// Reads the animation JSON with every error naming the scene file and the JSON path.
struct Reader {
  std::string file;
  fs::path dir;

  [[noreturn]] void fail(const std::string& where, const std::string& problem) const {
    throw Error(file, where + ": " + problem);
  }
  double number(const json& j, const std::string& where) const {
    if (!j.is_number()) fail(where, "expected a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(where, "must be finite");
    return v;
  }
  int integer(const json& j, const std::string& where, int lo, int hi) const {
    const double v = number(j, where);
    if (v != std::floor(v) || v < lo || v > hi)
      fail(where, "expected a whole number from " + std::to_string(lo) + " to " + std::to_string(hi));
    return static_cast<int>(v);
  }
  Eigen::Vector3d vec3(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 3) fail(where, "expected [x, y, z]");
    return {number(j[0], where + "[0]"), number(j[1], where + "[1]"), number(j[2], where + "[2]")};
  }
  Eigen::MatrixXd points(const json& j, const std::string& where) const {
    if (!j.is_array() || j.empty()) fail(where, "expected a list of [x, y, z] points");
    Eigen::MatrixXd P(static_cast<Eigen::Index>(j.size()), 3);
    for (size_t i = 0; i < j.size(); ++i)
      P.row(static_cast<Eigen::Index>(i)) = vec3(j[i], where + "[" + std::to_string(i) + "]").transpose();
    return P;
  }
  std::string resolve(const json& j, const std::string& where) const {
    if (!j.is_string()) fail(where, "expected a file name");
    fs::path p(j.get<std::string>());
    return (p.is_absolute() ? p : dir / p).lexically_normal().string();
  }
  // Runs f, re-throwing a cw::Error from deeper code with the scene file and JSON location in front.
  template <typename F>
  auto guarded(const std::string& where, F f) const -> decltype(f()) {
    try {
      return f();
    } catch (const Error& e) {
      fail(where, e.what());
    }
  }
  const json& member(const json& obj, const char* key, const std::string& where) const {
    if (!obj.contains(key)) fail(where, std::string("missing \"") + key + "\"");
    return obj[key];
  }
  void only(const json& obj, std::initializer_list<const char*> known, const std::string& where) const {
    if (!obj.is_object()) fail(where, "expected an object");
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      bool ok = false;
      for (const char* k : known) ok = ok || it.key() == k;
      if (!ok) fail(where, "unknown field \"" + it.key() + "\"");
    }
  }

  // A track: {"interpolation": "linear", "keys": [{"time": t, <value_key>: v, "interpolation": ...}]}
  // or just the key list. `value` converts one key's value.
  KeyframeTrack track(const json& j, const std::string& where, const char* value_key,
                      const std::function<Eigen::MatrixXd(const json&, const std::string&)>& value) const {
    KeyframeTrack t(where, file);
    Interpolation default_interp = Interpolation::Linear;
    const json* keys = &j;
    if (j.is_object()) {
      only(j, {"interpolation", "keys"}, where);
      if (j.contains("interpolation")) default_interp = interpolation(j["interpolation"], where + ".interpolation");
      keys = &member(j, "keys", where);
    }
    if (!keys->is_array() || keys->empty()) fail(where, "expected a non-empty list of keys");
    for (size_t k = 0; k < keys->size(); ++k) {
      const std::string kw = where + " key " + std::to_string(k + 1);
      const json& key = (*keys)[k];
      only(key, {"time", value_key, "interpolation"}, kw);
      const double time = number(member(key, "time", kw), kw + ".time");
      const Interpolation in =
          key.contains("interpolation") ? interpolation(key["interpolation"], kw + ".interpolation") : default_interp;
      t.add_key(time, value(member(key, value_key, kw), kw + "." + value_key), in);
    }
    t.validate();
    return t;
  }
  Interpolation interpolation(const json& j, const std::string& where) const {
    if (!j.is_string()) fail(where, "expected \"step\", \"linear\" or \"smooth\"");
    return parse_interpolation(j.get<std::string>(), file + ": " + where);
  }
  // A scalar parameter: a number (constant) or a track of numbers.
  KeyframeTrack scalar(const json& j, const std::string& where) const {
    if (j.is_number()) {
      KeyframeTrack t(where, file);
      t.add_scalar_key(0, number(j, where));
      return t;
    }
    return track(j, where, "value", [&](const json& v, const std::string& w) {
      return Eigen::MatrixXd::Constant(1, 1, number(v, w));
    });
  }
  KeyframeTrack vector_track(const json& j, const std::string& where) const {
    return track(j, where, "value", [&](const json& v, const std::string& w) {
      return Eigen::MatrixXd(vec3(v, w).transpose());
    });
  }
  RigidPath path(const json& j, const std::string& where) const {
    only(j, {"translation", "rotation"}, where);
    RigidPath p;
    if (j.contains("translation")) {
      p.translation = vector_track(j["translation"], where + ".translation");
    } else {
      p.translation = KeyframeTrack(where + ".translation", file);
      p.translation.add_key(0, Eigen::MatrixXd::Zero(1, 3));
    }
    if (j.contains("rotation")) p.rotation = vector_track(j["rotation"], where + ".rotation");
    return p;
  }
};

json read_json(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open scene file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  json doc;
  try {
    doc = json::parse(buffer.str());
  } catch (const json::exception& e) {  // syntax errors, and numbers out of double range (1e999)
    throw Error(path, std::string("invalid JSON: ") + e.what());
  }
  check_json_depth(doc, path);
  return doc;
}

// animation.cage_pose: keys of #cage vertices x 3, each "rest", "scene", a pose file or inline points.
KeyframeTrack read_cage_pose(const Reader& r, const json& track, const Scene& scene) {
  const std::string where = "animation.cage_pose";
  if (!scene.cage) r.fail(where, "needs a \"cage\"");
  const Mesh& cage = *scene.cage;
  return r.track(track, where, "pose", [&](const json& v, const std::string& w) {
    if (v.is_string() && v.get<std::string>() == "rest") return Eigen::MatrixXd(cage.V);
    if (v.is_string() && v.get<std::string>() == "scene") return Eigen::MatrixXd(scene.posed_cage);
    if (v.is_string()) return load_pose(r.resolve(v, w), cage);
    Eigen::MatrixXd P = r.points(v, w);
    if (P.rows() != cage.V.rows())
      r.fail(w, std::to_string(P.rows()) + " points for a cage of " + std::to_string(cage.V.rows()) + " vertices");
    return P;
  });
}

// animation.fps / loop / export / influences: the playback and export settings.
void read_playback(const Reader& r, const json& a, SceneAnimation& anim) {
  const std::string A = "animation";
  if (a.contains("fps")) {
    anim.timeline.set_fps(r.number(a["fps"], A + ".fps"));
  }
  if (a.contains("loop")) {
    if (!a["loop"].is_boolean()) r.fail(A + ".loop", "expected true or false");
    anim.timeline.set_loop(a["loop"].get<bool>());
  }
  if (a.contains("export")) {
    if (!a["export"].is_string()) r.fail(A + ".export", "expected \"morph\" or \"skin\"");
    anim.export_mode = a["export"].get<std::string>();
    if (anim.export_mode != "morph" && anim.export_mode != "skin")
      r.fail(A + ".export", "expected \"morph\" or \"skin\", got \"" + anim.export_mode + "\"");
  }
  if (a.contains("influences")) {
    const json& k = a["influences"];
    if (!k.is_number() || (k.get<double>() != 4 && k.get<double>() != 8))
      r.fail(A + ".influences", "expected 4 or 8 (joints per vertex of a cage skin), got " + k.dump());
    anim.influences = k.get<int>();
  }
}

// animation.lattice: a lattice fitted around the mesh and bound once, posed by a track of its points.
void read_lattice(const Reader& r, const json& l, const Mesh& mesh, SceneAnimation& anim) {
  const std::string L = "animation.lattice";
  r.only(l, {"dims", "interpolation", "margin", "pose"}, L);
  std::array<int, 3> dims{3, 3, 3};
  if (l.contains("dims")) {
    const json& d = l["dims"];
    if (!d.is_array() || d.size() != 3) r.fail(L + ".dims", "expected [l, m, n]");
    for (size_t c = 0; c < 3; ++c) dims[c] = r.integer(d[c], L + ".dims", 2, 100);
  }
  LatticeInterpolation interp = LatticeInterpolation::Bernstein;
  if (l.contains("interpolation")) {
    if (!l["interpolation"].is_string()) r.fail(L + ".interpolation", "expected a name");
    interp = r.guarded(L + ".interpolation",
                       [&] { return parse_lattice_interpolation(l["interpolation"].get<std::string>()); });
  }
  const double margin = l.contains("margin") ? r.number(l["margin"], L + ".margin") : 0.02;
  const Lattice lattice = r.guarded(L, [&] { return fit_lattice(mesh.V, dims, interp, margin); });
  anim.lattice = r.guarded(L, [&] { return bind_lattice(mesh.V, lattice); });
  const Eigen::MatrixXd rest = lattice.rest_points();
  anim.lattice_pose = r.track(r.member(l, "pose", L), L + ".pose", "points", [&](const json& v, const std::string& w) {
    if (v.is_string() && v.get<std::string>() == "rest") return rest;
    Eigen::MatrixXd P = r.points(v, w);
    if (P.rows() != rest.rows())
      r.fail(w, std::to_string(P.rows()) + " points for a lattice of " + std::to_string(rest.rows()));
    return P;
  });
}

// animation.deformers[i] (at JSON location D): a twist, taper or bend whose parameters may be tracks.
AnimatedGlobalDeformer read_deformer(const Reader& r, const json& d, const std::string& D) {
  r.only(d, {"type", "axis", "origin", "rotation", "k", "z_min", "z_max", "s0", "s1", "profile", "y0", "rate",
             "smooth_tail"},
         D);
  AnimatedGlobalDeformer g;
  const json& type = r.member(d, "type", D);
  if (!type.is_string()) r.fail(D + ".type", "expected twist, taper or bend");
  g.type = type.get<std::string>();
  if (g.type != "twist" && g.type != "taper" && g.type != "bend")
    r.fail(D + ".type", "unknown deformer \"" + g.type + "\" (expected twist, taper or bend)");
  if (d.contains("axis")) {
    if (!d["axis"].is_string()) r.fail(D + ".axis", "expected \"x\", \"y\" or \"z\"");
    g.frame.axis = r.guarded(D + ".axis", [&] { return parse_axis(d["axis"].get<std::string>()); });
  }
  if (d.contains("origin")) g.frame.origin = r.vec3(d["origin"], D + ".origin");
  if (d.contains("rotation")) g.frame.rotation = rotation_from_euler_degrees(r.vec3(d["rotation"], D + ".rotation"));
  if (d.contains("profile")) {
    if (!d["profile"].is_string()) r.fail(D + ".profile", "expected slide, linear or quadratic");
    g.profile = r.guarded(D + ".profile", [&] { return parse_taper_profile(d["profile"].get<std::string>()); });
  }
  if (d.contains("smooth_tail")) {
    if (!d["smooth_tail"].is_boolean()) r.fail(D + ".smooth_tail", "expected true or false");
    g.smooth_tail = d["smooth_tail"].get<bool>();
  }
  for (const char* p : {"k", "z_min", "z_max", "s0", "s1", "y0", "rate"})
    if (d.contains(p)) g.params.emplace(p, r.scalar(d[p], D + "." + p));
  r.guarded(D, [&] { g.frame.validate(g.type); });
  return g;
}

// animation.tool: a lattice tool with fixed displacements, moved along a rigid path.
void read_tool(const Reader& r, const json& t, SceneAnimation& anim) {
  const std::string T = "animation.tool";
  r.only(t, {"size", "degrees", "displacements", "path"}, T);
  const Eigen::Vector3d size = r.vec3(r.member(t, "size", T), T + ".size");
  int degrees[3] = {2, 2, 2};
  if (t.contains("degrees")) {
    const json& d = t["degrees"];
    if (!d.is_array() || d.size() != 3) r.fail(T + ".degrees", "expected [l, m, n]");
    for (size_t c = 0; c < 3; ++c) degrees[c] = r.integer(d[c], T + ".degrees", 1, 16);
  }
  anim.tool = r.guarded(T, [&] { return LatticeTool(size, degrees[0], degrees[1], degrees[2]); });
  const json& list = r.member(t, "displacements", T);
  if (!list.is_array()) r.fail(T + ".displacements", "expected a list of {\"index\": [i,j,k], \"offset\": [x,y,z]}");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string W = T + ".displacements[" + std::to_string(i) + "]";
    r.only(list[i], {"index", "offset"}, W);
    const json& index = r.member(list[i], "index", W);
    if (!index.is_array() || index.size() != 3) r.fail(W + ".index", "expected [i, j, k]");
    int ijk[3];
    for (size_t c = 0; c < 3; ++c) ijk[c] = r.integer(index[c], W + ".index", 0, 16);
    const Eigen::Vector3d offset = r.vec3(r.member(list[i], "offset", W), W + ".offset");
    r.guarded(W, [&] { anim.tool->set_displacement(ijk[0], ijk[1], ijk[2], offset); });
  }
  anim.tool_path = r.path(r.member(t, "path", T), T + ".path");
}

// animation.skeleton: a bone chain with automatic weights, posed by a track of joint rotations.
SkeletonAnimation read_skeleton(const Reader& r, const json& s, const Mesh& mesh) {
  const std::string S = "animation.skeleton";
  r.only(s, {"chain", "weights", "pose"}, S);
  SkeletonAnimation sk;
  // Default chain: along the mesh's longest bounding-box axis, through the box centre.
  const AxisSegment line = longest_axis_segment(mesh.V);
  Eigen::Vector3d start = line.start, end = line.end;
  int bones = 4;
  if (s.contains("chain")) {
    const json& c = s["chain"];
    r.only(c, {"start", "end", "bones"}, S + ".chain");
    if (c.contains("start")) start = r.vec3(c["start"], S + ".chain.start");
    if (c.contains("end")) end = r.vec3(c["end"], S + ".chain.end");
    if (c.contains("bones")) bones = r.integer(c["bones"], S + ".chain.bones", 1, 255);
  }
  sk.skeleton = r.guarded(S + ".chain", [&] { return make_bone_chain(start, end, bones, "bone"); });
  BoneWeightOptions wopt;
  if (s.contains("weights")) {
    const json& w = s["weights"];
    r.only(w, {"power", "smoothing"}, S + ".weights");
    if (w.contains("power")) wopt.power = r.number(w["power"], S + ".weights.power");
    if (w.contains("smoothing")) wopt.smoothing_iterations = r.integer(w["smoothing"], S + ".weights.smoothing", 0, 1000);
  }
  sk.weights = r.guarded(S + ".weights", [&] { return bone_weights(mesh.V, mesh.F, sk.skeleton, wopt); });
  sk.pose = r.track(r.member(s, "pose", S), S + ".pose", "rotations", [&](const json& v, const std::string& w) {
    if (!v.is_array() || v.size() != static_cast<size_t>(bones))
      r.fail(w, "expected one [axis x, axis y, axis z, degrees] per joint (" + std::to_string(bones) + ")");
    Eigen::MatrixXd P(bones, 4);
    for (int b = 0; b < bones; ++b) {
      const json& q = v[static_cast<size_t>(b)];
      const std::string qw = w + "[" + std::to_string(b) + "]";
      if (!q.is_array() || q.size() != 4) r.fail(qw, "expected [axis x, axis y, axis z, degrees]");
      for (int c = 0; c < 4; ++c) P(b, c) = r.number(q[static_cast<size_t>(c)], qw);
    }
    return P;
  });
  return sk;
}

// Registers every track with the timeline (including the scene stack's keyed parameters); the tracks define
// the time range unless animation.start / end are given.
void fit_time_range(const Reader& r, const json& a, const Scene& scene, SceneAnimation& anim) {
  const std::string A = "animation";
  auto add = [&](const KeyframeTrack& t) { anim.timeline.add_track(t); };
  if (anim.cage_pose) add(*anim.cage_pose);
  if (anim.lattice_pose) add(*anim.lattice_pose);
  if (anim.object_path) {
    add(anim.object_path->translation);
    if (!anim.object_path->rotation.empty()) add(anim.object_path->rotation);
  }
  for (const auto& g : anim.deformers)
    for (const auto& [name, track] : g.params) add(track);
  if (anim.tool) {
    add(anim.tool_path.translation);
    if (!anim.tool_path.rotation.empty()) add(anim.tool_path.rotation);
  }
  if (anim.skeleton) add(anim.skeleton->pose);
  if (scene.stack && scene.stack->size() > 0) {
    anim.stack = scene.stack;
    anim.stack_keys = scene.timeline.params;
    for (const auto& [name, track] : anim.stack_keys)
      if (!track.empty()) add(track);
  }
  if (anim.timeline.tracks().empty()) r.fail(A, "has nothing to animate");
  anim.timeline.fit_range_to_tracks();
  const double start = a.contains("start") ? r.number(a["start"], A + ".start") : anim.timeline.start();
  const double end = a.contains("end") ? r.number(a["end"], A + ".end") : anim.timeline.end();
  anim.timeline.set_range(start, end);
}

SceneAnimation parse_with(const json& doc, const Scene& scene, const Reader& r) {
  if (!doc.is_object() || !doc.contains("animation")) throw Error(r.file, "no \"animation\" section");
  const json& a = doc["animation"];
  const std::string A = "animation";
  r.only(a, {"fps", "start", "end", "loop", "export", "influences", "cage_pose", "lattice", "object_path", "deformers",
             "tool", "skeleton"},
         A);
  SceneAnimation anim;
  anim.source = r.file;
  anim.timeline = Timeline(r.file);
  read_playback(r, a, anim);
  const Mesh& mesh = *scene.mesh;
  if (a.contains("cage_pose")) anim.cage_pose = read_cage_pose(r, a["cage_pose"], scene);
  if (a.contains("lattice")) read_lattice(r, a["lattice"], mesh, anim);
  if (a.contains("object_path")) anim.object_path = r.path(a["object_path"], A + ".object_path");
  if (a.contains("deformers")) {
    const json& list = a["deformers"];
    if (!list.is_array()) r.fail(A + ".deformers", "expected a list");
    for (size_t i = 0; i < list.size(); ++i)
      anim.deformers.push_back(read_deformer(r, list[i], A + ".deformers[" + std::to_string(i) + "]"));
  }
  if (a.contains("tool")) read_tool(r, a["tool"], anim);
  if (a.contains("skeleton")) anim.skeleton = read_skeleton(r, a["skeleton"], mesh);
  fit_time_range(r, a, scene, anim);
  return anim;
}

}  // namespace

double AnimatedGlobalDeformer::at(const std::string& name, double t, bool loop, double fallback) const {
  auto it = params.find(name);
  return it == params.end() ? fallback : it->second.evaluate_scalar(t, loop);
}

Eigen::MatrixXd AnimatedGlobalDeformer::apply(const Eigen::MatrixXd& P, double t, bool loop) const {
  if (type == "twist") {
    TwistParams p;
    p.frame = frame;
    p.k = at("k", t, loop, 0.0);
    return twist(P, p);
  }
  if (type == "taper") {
    TaperParams p;
    p.frame = frame;
    p.profile = profile;
    p.z_min = at("z_min", t, loop, kUnset);
    p.z_max = at("z_max", t, loop, kUnset);
    p.s0 = at("s0", t, loop, 1.0);
    p.s1 = at("s1", t, loop, 0.0);
    return taper(P, p);
  }
  BendParams p;
  p.frame = frame;
  p.z_min = at("z_min", t, loop, 0.0);
  p.z_max = at("z_max", t, loop, 1.0);
  p.y0 = at("y0", t, loop, 0.0);
  p.rate = at("rate", t, loop, 1.0);
  p.smooth_tail = smooth_tail;
  return bend(P, p);
}

std::vector<Eigen::Quaterniond> axis_angle_rotations(const Eigen::MatrixXd& P) {
  std::vector<Eigen::Quaterniond> q;
  for (Eigen::Index b = 0; b < P.rows(); ++b) {
    const Eigen::Vector3d axis = P.row(b).head<3>().transpose();
    const double angle = P(b, 3) * M_PI / 180.0;
    q.push_back(axis.norm() > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()))
                                : Eigen::Quaterniond::Identity());
  }
  return q;
}

std::vector<Eigen::Quaterniond> SkeletonAnimation::at(double t, bool loop) const {
  return axis_angle_rotations(pose.evaluate(t, loop));
}

bool SceneAnimation::skeleton_only() const {
  return skeleton && !cage_pose && !lattice && !object_path && deformers.empty() && !tool && !stack;
}

bool SceneAnimation::cage_pose_only() const {
  return cage_pose && !skeleton && !lattice && !object_path && deformers.empty() && !tool && !stack;
}

void SceneAnimation::bind(Scene& scene) {
  // One source of control points moves the mesh (case a); the rest compose after it.
  if ((skeleton ? 1 : 0) + (cage_pose ? 1 : 0) + (lattice ? 1 : 0) > 1)
    throw Error(source, "animation: use only one of skeleton, cage_pose and lattice");
  mesh_ = scene.mesh;
  rest_cage_ = scene.has_cage() ? scene.cage->V : Eigen::MatrixXd();
  // Bind once; controls per frame.
  lbs_W_.reset();
  if (skeleton) lbs_W_ = lbs_weight_matrix(mesh_->V, skeleton->weights);
  if (cage_pose) {
    if (!scene.binding_usable()) bind_scene(scene);
    binding_ = scene.binding;
  }
  bound_ = true;
}

Eigen::MatrixXd SceneAnimation::positions_at(double t) const {
  if (!bound_) throw Error(source, "animation evaluated before bind()");
  const bool loop = timeline.loop();
  Eigen::MatrixXd P = mesh_->V;
  if (lbs_W_) P = lbs_W_->apply(lbs_controls(skeleton->skeleton.skinning_transforms(skeleton->at(t, loop))));
  if (cage_pose) P = binding_->deform(cage_pose->evaluate(t, loop));
  if (lattice) P = lattice->deform(lattice_pose->evaluate(t, loop));
  if (object_path) P = transform_points(P, object_path->at(t, loop));
  for (const auto& g : deformers) P = g.apply(P, t, loop);
  if (tool) P = tool->apply(P, tool_path.at(t, loop));
  if (stack) P = stack_at(stack, stack_keys, t, loop)->apply(P, mesh_->F);
  return P;
}

Eigen::MatrixXd SceneAnimation::cage_at(double t) const {
  if (cage_pose) return cage_pose->evaluate(t, timeline.loop());
  return rest_cage_;
}

KeyframeTrack parse_cage_pose_track(const json& track, const Scene& scene, const std::string& scene_path) {
  const Reader reader{scene_path, fs::absolute(fs::path(scene_path)).parent_path()};
  return read_cage_pose(reader, track, scene);
}

SceneAnimation parse_scene_animation(const nlohmann::json& doc, const Scene& scene, const std::string& scene_path) {
  const Reader reader{scene_path, fs::absolute(fs::path(scene_path)).parent_path()};
  return parse_with(doc, scene, reader);
}

SceneAnimation load_scene_animation(const std::string& scene_path, const Scene& scene) {
  return parse_scene_animation(read_json(scene_path), scene, scene_path);
}

}  // namespace cw
