#pragma once
// Editing the scene's deformer stack for the editor's panels and scripts. The stack's JSON
// (README's 'Deformer stack files') is the one truth: every edit reads the current stack as JSON, changes one
// entry and parses the result into a new DeformerStack (copy-on-write), which a SetStack command then
// installs, so undo/redo is the History's. Every function validates the new stack against the scene's
// mesh (DeformerStack::apply; a moved lattice or polyline point needs only the parse's checks) and
// throws cw::Error with the problem before anything changes.
//   add_deformer:  twist | taper | bend | lattice | polyline | pick with defaults fitted to the current deformed
//                  mesh, then `params` (a JSON object) overriding fields.
//   set_param:     one field of entry `index`.
//   Lattices are created frozen in space ("fit": "box" with the fitted origin/size and explicit
//   "points"), so dragging a point moves the mesh through the lattice and nothing else.
#include <Eigen/Core>
#include <array>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "core/deformers/ffd_lattice.h"
#include "core/io/json_points.h"
#include "core/scene/scene.h"

namespace cw::app {

// The scene's stack as JSON ({"version": 1, "deformers": []} when there is none).
nlohmann::json stack_document(const Scene& scene);
// Parses `document` into a stack and checks it deforms the scene's mesh.
std::shared_ptr<const DeformerStack> stack_from_document(const Scene& scene, const nlohmann::json& document);

// Positions the stack receives: the cage-deformed mesh (W*C), or the rest mesh without a binding.
Eigen::MatrixXd stack_input_positions(const Scene& scene);

std::shared_ptr<const DeformerStack> add_deformer(const Scene& scene, const std::string& type,
                                                  const nlohmann::json& params = nlohmann::json::object());
std::shared_ptr<const DeformerStack> set_param(const Scene& scene, int index, const std::string& key,
                                               const nlohmann::json& value);
std::shared_ptr<const DeformerStack> set_enabled(const Scene& scene, int index, bool enabled);
std::shared_ptr<const DeformerStack> move_deformer(const Scene& scene, int from, int to);
std::shared_ptr<const DeformerStack> remove_deformer(const Scene& scene, int index);

// A script/panel value: "1.5" -> number, "true"/"false" -> bool, "x,y,z" -> [x, y, z], else a string.
nlohmann::json parse_param_value(const std::string& text);

// The rows of a [[x, y, z], ...] list (core/io/json_points.h writes them); throws cw::Error("<what> is not a list of [x, y, z] points").
Eigen::MatrixXd points_of_json(const nlohmann::json& list, const std::string& what);

// Lattice entry `index` ("lattice" with "fit": "box"): the Lattice it describes and its posed points.
Lattice lattice_of_entry(const nlohmann::json& entry, const std::string& where);
Eigen::MatrixXd lattice_points_of_entry(const nlohmann::json& entry, const Lattice& lattice);
// The draggable points of a lattice entry (its posed points, *dims = lattice dims) or of a polyline
// entry (its "posed" points, *dims = {1, 1, count}: a chain). Throws for other entries.
Eigen::MatrixXd control_points_of_entry(const nlohmann::json& entry, const std::string& where, std::array<int, 3>* dims);
// Entry `index` with lattice (or polyline) point `point` moved by `delta`.
std::shared_ptr<const DeformerStack> move_lattice_point(const Scene& scene, int index, int point,
                                                        const Eigen::Vector3d& delta);

}  // namespace cw::app
