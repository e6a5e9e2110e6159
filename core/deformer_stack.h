#pragma once
// A sequential stack of deformers loaded from STACK.json (schema in README.md), applied in order.
// (Owned by the space-deformers work; this header is the interface the CLI and editor use.)
#include <Eigen/Core>
#include <memory>
#include <string>

#include "core/mesh.h"

namespace cw {

class DeformerStack {
 public:
  // Parses a stack file; throws cw::Error("<path>: ...") on malformed JSON, unknown deformer type,
  // or invalid parameters.
  static DeformerStack load(const std::string& path);
  // Deformed positions (#V x 3) of `mesh` after every enabled deformer, in order.
  Eigen::MatrixXd apply(const Mesh& mesh) const;

  struct Impl;
  std::shared_ptr<Impl> impl;
};

}  // namespace cw
