// Lattice points and polyline points of a deformer stack entry: the entry's posed points (index
// (i*m + j)*n + k for a lattice, in order for a polyline), neighbours along the lattice's grid lines
// or the polyline's segments, rest = the fitted lattice or the polyline's "rest"; a preview or a
// commit replaces the entry's "points" / "posed" field (app/editor_deformers.h).
#include <array>

#include "app/editor_deformers.h"
#include "app/transform/transform_convert.h"
#include "core/base/error.h"
#include "core/deformers/soft_selection.h"

namespace cw::app {

namespace {

class StackPointConverter : public PointConverter {
 public:
  StackPointConverter(int entry, std::string type) : entry_(entry), type_(std::move(type)) {}

  std::string noun() const override { return type_ + " point"; }
  Eigen::MatrixXd positions(const Scene& scene) const override {
    std::array<int, 3> dims{};
    return control_points_of_entry(entry(scene), type_, &dims);
  }
  Eigen::MatrixXd rest_positions(const Scene& scene) const override {
    const nlohmann::json e = entry(scene);
    if (type_ == "lattice") return lattice_of_entry(e, "lattice").rest_points();
    return points_of_json(e.at("rest"), "polyline rest");
  }
  VertexAdjacency neighbours(const Scene& scene) const override {
    std::array<int, 3> d{};
    control_points_of_entry(entry(scene), type_, &d);
    return lattice_adjacency(d[0], d[1], d[2]);  // a polyline is a 1 x 1 x n chain
  }
  void preview(Scene& scene, const Eigen::MatrixXd& positions) const override {
    scene.stack = set_param(scene, entry_, field(), points_json(positions));
  }
  std::unique_ptr<EditCommand> command(const Scene& scene, const Eigen::MatrixXd& positions,
                                       const std::string& name) const override {
    return make_set_stack(scene, set_param(scene, entry_, field(), points_json(positions)),
                          name + " " + noun() + "s");
  }

 private:
  const char* field() const { return type_ == "lattice" ? "points" : "posed"; }
  nlohmann::json entry(const Scene& scene) const {
    if (!scene.stack || entry_ < 0 || entry_ >= scene.stack->size() || scene.stack->type(entry_) != type_)
      throw Error("deformer " + std::to_string(entry_) + " is not a " + type_);
    return stack_document(scene)["deformers"][size_t(entry_)];
  }
  int entry_;
  std::string type_;
};

}  // namespace

std::unique_ptr<PointConverter> lattice_point_converter(int entry) {
  return std::make_unique<StackPointConverter>(entry, "lattice");
}
std::unique_ptr<PointConverter> polyline_point_converter(int entry) {
  return std::make_unique<StackPointConverter>(entry, "polyline");
}

}  // namespace cw::app
