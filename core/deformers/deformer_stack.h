#pragma once
// A stack of deformers loaded from STACK.json (schema in README's 'Deformer stack files'), applied in order:
// twist, taper, bend (Barr's global deformations), lattice FFDs, cage deformers (any coordinate
// method of bind_cage), pick-and-pull, polyline deformation. Each entry can be disabled; entries can
// be reordered. Composite FFDs: sequential = the order of the stack; hierarchical = a lattice or cage
// entry's "children" (lattices or cages) whose control points are first carried by the parent, after
// which the children (in order) deform the mesh; a parent with children does not deform the mesh
// itself, so moving the parent carries the children and, through them, the mesh.
// Each deformer binds to the positions it receives (the output of the entries before it).
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>

#include "core/deformers/ffd_lattice.h"
#include "core/geometry/mesh.h"

namespace cw {

class DeformerStack {
 public:
  // Parses a stack file; throws cw::Error("<path>: ...") on malformed JSON, unknown deformer type,
  // or invalid parameters, e.g. "stack.json: deformer 3 ('twsit'): unknown type".
  // Relative cage/pose paths resolve against the stack file's folder.
  static DeformerStack load(const std::string& path);
  // Same from JSON text; `path` names the file in messages and anchors relative paths.
  static DeformerStack parse(const std::string& json_text, const std::string& path);

  // Deformed positions (#V x 3) of `mesh` after every enabled deformer, in order. Errors name the
  // stack file and the deformer.
  Eigen::MatrixXd apply(const Mesh& mesh) const;
  Eigen::MatrixXd apply(const Eigen::MatrixXd& V, const Polygons& F) const;

  // The stack as "CPU part, then one linear map" when its last enabled entry is a lattice without
  // children: `input` = the positions that lattice receives (the entries before it applied to V),
  // `binding` its binding with W, `controls` = binding->controls(points). apply(V, F) equals
  // binding->W * controls, so a renderer can keep W on the GPU and upload only the controls while the
  // lattice points move (bindings are memoised like apply's). nullopt for any other last entry.
  struct LinearTail {
    Eigen::MatrixXd input;
    std::shared_ptr<const LatticeBinding> binding;
    Eigen::MatrixXd controls;
  };
  std::optional<LinearTail> linear_tail(const Eigen::MatrixXd& V, const Polygons& F) const;

  // Editing (copy-on-write: copies of a stack never see each other's edits).
  int size() const;
  std::string type(int index) const;  // "twist", "lattice", ...
  bool enabled(int index) const;
  int last_enabled() const;  // index of the last enabled entry, -1 when none
  void set_enabled(int index, bool enabled);
  void move(int from, int to);  // reorder: the entry at `from` ends up at `to`
  void remove(int index);

  // The stack as JSON text (paths absolute) and written atomically, with cage/pose paths relative to
  // the new file's folder.
  std::string to_json_text() const;
  void save(const std::string& path) const;

  const std::string& path() const;

  struct Impl;
  std::shared_ptr<Impl> impl;
};

}  // namespace cw
