// Cage handles: the posed cage's vertices; neighbours along the cage's polygon edges; the local frame
// has Z along the area-weighted normal of the faces around the selection.
#include <Eigen/Geometry>

#include "app/transform/transform_convert.h"

namespace cw::app {

namespace {

class CageHandleConverter : public PointConverter {
 public:
  std::string noun() const override { return "handle"; }
  Eigen::MatrixXd positions(const Scene& scene) const override { return scene.posed_cage; }
  Eigen::MatrixXd rest_positions(const Scene& scene) const override {
    return scene.cage ? scene.cage->V : Eigen::MatrixXd(0, 3);
  }
  VertexAdjacency neighbours(const Scene& scene) const override {
    return vertex_adjacency(int(scene.posed_cage.rows()), scene.cage ? scene.cage->F : Polygons{});
  }

  Eigen::Matrix3d local_frame(const Scene& scene, const std::vector<int>& selection) const override {
    if (!scene.cage) return Eigen::Matrix3d::Identity();
    std::vector<char> picked(size_t(scene.posed_cage.rows()), 0);
    for (int i : selection) picked[size_t(i)] = 1;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    const Eigen::MatrixXd& P = scene.posed_cage;
    for (const auto& f : scene.cage->F) {
      bool touches = false;
      for (int v : f) touches = touches || picked[size_t(v)];
      if (!touches) continue;
      for (size_t c = 1; c + 1 < f.size(); ++c) {  // twice the area vector of a fan triangulation
        const Eigen::Vector3d a = (P.row(f[c]) - P.row(f[0])).transpose();
        const Eigen::Vector3d b = (P.row(f[c + 1]) - P.row(f[0])).transpose();
        normal += a.cross(b);
      }
    }
    if (normal.norm() < 1e-12) return Eigen::Matrix3d::Identity();
    const Eigen::Vector3d z = normal.normalized();
    const Eigen::Vector3d seed = std::abs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    const Eigen::Vector3d x = (seed - seed.dot(z) * z).normalized();
    Eigen::Matrix3d frame;
    frame << x, z.cross(x), z;
    return frame;
  }

  void preview(Scene& scene, const Eigen::MatrixXd& positions) const override { scene.posed_cage = positions; }

  std::unique_ptr<EditCommand> command(const Scene& scene, const Eigen::MatrixXd& positions,
                                       const std::string& name) const override {
    std::vector<int> moved;
    for (Eigen::Index i = 0; i < positions.rows(); ++i)
      if (positions.row(i) != scene.posed_cage.row(i)) moved.push_back(int(i));
    Eigen::MatrixXd after(Eigen::Index(moved.size()), 3);
    for (size_t k = 0; k < moved.size(); ++k) after.row(Eigen::Index(k)) = positions.row(moved[k]);
    return make_set_cage_positions(scene, moved, after, name);
  }
};

}  // namespace

std::unique_ptr<PointConverter> cage_handle_converter() { return std::make_unique<CageHandleConverter>(); }

}  // namespace cw::app
