#pragma once
// The editor's document: everything the UI shows and edits, independent of any window or GL.
// A mesh, an optional rest cage with its posed positions, the coordinate method and bind options,
// the current binding (W, computed from mesh + rest cage), camera parameters, an optional deformer
// stack and the selected cage vertices. ImGui panels read and edit this; they hold no state of their own.
//
// Scene file (JSON, paths relative to the scene file):
//   {"mesh": "creature.obj", "cage": "creature_cage.obj",
//    "pose": "creature_cage_posed.obj"  |  "posed_cage": [[x,y,z], ...],
//    "coords": "mvc", "bind": {"grid": 64},
//    "camera": {"target": [x,y,z], "yaw": deg, "pitch": deg, "distance": d, "fov": deg},
//    "stack": "deformers.json"  |  "stack": {"deformers": [...]} (inline, README's 'Deformer stack files')}
// Only "mesh" is required. A generated cage (no file) is stored inline as
//   "cage": {"vertices": [[x,y,z], ...], "faces": [[i,j,k,l], ...]}  (0-based indices).
#include <Eigen/Core>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/coordinates/cage_binding.h"
#include "core/deformers/deformer_stack.h"
#include "core/animation/keyframe_track.h"
#include "core/geometry/mesh.h"

namespace cw {

struct CameraParams {
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double yaw = 30.0;      // degrees, rotation about +y (0 = looking down -z)
  double pitch = 20.0;    // degrees, elevation above the xz plane
  double distance = 3.0;  // from target, world units
  double fov = 45.0;      // vertical field of view, degrees
};

// The editor's timeline: keys on the cage pose and on deformer-stack parameters. Saved in the scene's
// "animation" section as "cage_pose" (README's 'Animation'; inline poses) plus "fps"/"loop", and
// parameter keys as "stack_keys": {"ENTRY.FIELD": [{"time": t, "value": v}, ...]} (ENTRY 0-based in
// "stack"). Other fields of a loaded "animation" section (lattice, skeleton, ...) are kept as they were.
struct SceneTimeline {
  double time = 0.0;  // current time, seconds (not saved)
  double fps = 24.0;
  bool loop = false;
  KeyframeTrack pose{"animation.cage_pose"};
  std::map<std::string, KeyframeTrack> params;  // "ENTRY.FIELD" -> 1x1 keys, or #points x 3 for points
  std::string other_animation;                  // the loaded "animation" JSON text ("" = none)
  bool has_keys() const;
  double end_time() const;  // latest key of any track (0 without keys)
};

// A copy of `track` with a key of `value` at time t (replacing a key at the same time, 1e-9 s).
KeyframeTrack with_key(const KeyframeTrack& track, double t, const Eigen::MatrixXd& value,
                       Interpolation interpolation = Interpolation::Linear);
// A copy without the key at time t (unchanged when there is none).
KeyframeTrack without_key(const KeyframeTrack& track, double t);

// The inputs a binding was computed from; the binding is usable while mesh and cage are the same.
struct BindInputs {
  std::shared_ptr<const Mesh> mesh;
  std::shared_ptr<const Mesh> cage;
  CoordMethod method = CoordMethod::MeanValue;
  BindOptions options;
  bool same_as(const BindInputs& other) const;
};

struct Scene {
  std::string path;                  // scene file last loaded/saved ("" = not saved)
  std::shared_ptr<const Mesh> mesh;  // the mesh to deform; never null in a loaded scene
  std::string mesh_file;             // absolute path the mesh came from
  std::shared_ptr<const Mesh> cage;  // rest cage; null = none yet
  std::string cage_file;             // absolute path, "" for a generated (box) cage
  Eigen::MatrixXd posed_cage;        // #cage vertices x 3 (equals cage->V at rest)
  CoordMethod method = CoordMethod::MeanValue;
  BindOptions bind_options;
  CameraParams camera;
  bool camera_from_file = false;     // false: the editor frames the mesh on open
  std::string stack_file;            // absolute path of the stack file ("" = none, or edited: saved inline)
  std::shared_ptr<const DeformerStack> stack;
  std::vector<int> selection;        // selected cage vertices (ascending, unique)
  SceneTimeline timeline;

  std::shared_ptr<const CageBinding> binding;  // latest successful binding (may be for an older method)
  BindInputs binding_inputs;                   // what `binding` was computed from

  bool has_cage() const { return cage != nullptr; }
  int cage_vertex_count() const { return cage ? static_cast<int>(cage->V.rows()) : 0; }
  BindInputs current_bind_inputs() const;
  // True when `binding` belongs to the current mesh and cage (so W * C is meaningful).
  bool binding_usable() const;
  // Deformed mesh positions: W * C(posed cage) from the binding, or the rest positions without one.
  Eigen::MatrixXd deformed_vertices() const;
  // Drops selected indices that are out of range, sorts and deduplicates.
  void sanitize_selection();
};

// Loads a scene file; throws cw::Error("<scene path>: ...") for malformed JSON, a missing or unreadable
// mesh/cage/pose file, a pose whose vertex count differs from the cage, or an unknown method.
// Does not bind (see bind_scene).
Scene load_scene(const std::string& path);

// A scene made from a mesh file and an optional cage file (the `cagewarp MESH --cage CAGE` form).
Scene scene_from_files(const std::string& mesh_path, const std::string& cage_path = "");

// Loads a pose file (any mesh format) and checks its vertex count against `cage`.
Eigen::MatrixXd load_pose(const std::string& path, const Mesh& cage);

// The JSON that save_scene writes, with paths relative to the folder of `scene_path`.
std::string scene_to_json(const Scene& scene, const std::string& scene_path);

// Writes the scene atomically (old file untouched on failure); the posed cage goes inline.
void save_scene(const Scene& scene, const std::string& path);

// Sets the posed cage and the keyed stack parameters to their values at scene.timeline.time (tracks of
// a wrong shape for the current cage, or naming a missing stack entry, are skipped). Returns true when
// something changed. Throws cw::Error when a keyed value makes the stack invalid.
bool apply_timeline(Scene& scene);
// `stack` with the keyed fields of `params` ("ENTRY.FIELD" tracks, as SceneTimeline::params) set to
// their values at time t; the same pointer when nothing changes.
std::shared_ptr<const DeformerStack> stack_at(const std::shared_ptr<const DeformerStack>& stack,
                                              const std::map<std::string, KeyframeTrack>& params, double t, bool loop);

// Synchronous bind of the scene's mesh to its cage with its method (the editor binds on a worker
// thread; scripts and tests use this). Sets binding and binding_inputs; throws cw::Error on failure
// and leaves the previous binding in place.
void bind_scene(Scene& scene, const ProgressFn& progress = {});

}  // namespace cw
