// Placeholder until the space-deformers work replaces this file.
#include "core/deformer_stack.h"
#include "core/error.h"
namespace cw {
DeformerStack DeformerStack::load(const std::string& path) { throw Error(path, "deformer stacks are not built yet"); }
Eigen::MatrixXd DeformerStack::apply(const Mesh& mesh) const { return mesh.V; }
}  // namespace cw
