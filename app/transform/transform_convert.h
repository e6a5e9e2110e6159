#pragma once
// Converters (Blender's transform_convert_*): how the transform system sees one kind of point the
// editor edits. Each gives the points' current and rest positions, their neighbours for ring
// distances, a preview write that bypasses the history (during a modal transform), and the one edit
// command that commits a transform (one undo step).
#include <Eigen/Core>
#include <memory>
#include <string>

#include "app/edit_commands.h"
#include "core/deformers/pick_and_pull.h"
#include "core/scene/scene.h"

namespace cw::app {

class PointConverter {
 public:
  virtual ~PointConverter() = default;
  virtual std::string noun() const = 0;  // "handle", "lattice point", "polyline point"
  virtual Eigen::MatrixXd positions(const Scene& scene) const = 0;
  virtual Eigen::MatrixXd rest_positions(const Scene& scene) const = 0;  // mirror partners are found at rest
  virtual VertexAdjacency neighbours(const Scene& scene) const = 0;      // edges of the control net
  // An orthonormal frame for the local axes around the selected points (identity by default).
  virtual Eigen::Matrix3d local_frame(const Scene&, const std::vector<int>&) const { return Eigen::Matrix3d::Identity(); }
  virtual void preview(Scene& scene, const Eigen::MatrixXd& positions) const = 0;
  // The command from the scene's current positions to `positions` (throws cw::Error when invalid).
  virtual std::unique_ptr<EditCommand> command(const Scene& scene, const Eigen::MatrixXd& positions,
                                               const std::string& name) const = 0;
};

std::unique_ptr<PointConverter> cage_handle_converter();
std::unique_ptr<PointConverter> lattice_point_converter(int entry);   // a "lattice" stack entry's points
std::unique_ptr<PointConverter> polyline_point_converter(int entry);  // a "polyline" entry's posed points

}  // namespace cw::app
