// The transform system without a window (app/transform/): the modes against their formulas, axis
// constraints and typed values, soft weights and mirror in transform_points, and the converters'
// commands (one undo step that restores the points bit for bit).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "app/edit_commands.h"
#include "app/editor_deformers.h"
#include "app/transform/transform.h"
#include "app/transform/transform_convert.h"
#include "core/base/error.h"
#include "core/base/resources.h"
#include "core/geometry/mirror_partners.h"
#include "core/scene/scene.h"

using namespace cw::app;

namespace {

// Rodrigues' formula written out: v rotated by theta about the unit axis k.
Eigen::Vector3d rodrigues(const Eigen::Vector3d& v, const Eigen::Vector3d& k, double theta) {
  return std::cos(theta) * v + std::sin(theta) * k.cross(v) + (1 - std::cos(theta)) * k.dot(v) * k;
}

cw::Scene bar_scene() { return cw::load_scene(cw::resource_path("assets/bar_scene.json")); }

}  // namespace

TEST(TransformModes, RotateAndResizeAboutThePivot) {
  const Eigen::Vector3d pivot(0.3, -1.0, 2.0), p(1.0, 2.0, -0.5);
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 2) / 3.0;
  const AffineMap r = rotate_map(pivot, Eigen::Vector3d(1, 2, 2), 37.0);
  EXPECT_LT((r(p) - (pivot + rodrigues(p - pivot, axis, 37.0 * M_PI / 180))).norm(), 1e-12);
  const AffineMap s = resize_map(pivot, Eigen::Vector3d(2.0, 0.5, 3.0), Eigen::Matrix3d::Identity());
  EXPECT_LT((s(p) - (pivot + Eigen::Vector3d(2.0, 0.5, 3.0).cwiseProduct(p - pivot))).norm(), 1e-12);
  Eigen::Matrix3d frame = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const AffineMap local = resize_map(pivot, Eigen::Vector3d(3.0, 1.0, 1.0), frame);
  const Eigen::Vector3d d = p - pivot, x = frame.col(0);
  EXPECT_LT((local(p) - (pivot + d + 2.0 * x.dot(d) * x)).norm(), 1e-12) << "scales along the local x only";
  EXPECT_LT((translate_by(pivot, Eigen::Vector3d(1, 2, 3))(p) - (p + Eigen::Vector3d(1, 2, 3))).norm(), 1e-15);
}

TEST(TransformModes, ConstraintCyclesWorldLocalNoneAndNumbersAreTyped) {
  AxisConstraint c;
  c.press(0);
  EXPECT_EQ(c.axis, 0);
  EXPECT_FALSE(c.local);
  c.press(0);
  EXPECT_TRUE(c.local);
  c.press(0);
  EXPECT_EQ(c.axis, -1);
  c.press(2);
  c.press(1);
  EXPECT_EQ(c.axis, 1);
  EXPECT_FALSE(c.local);
  NumericInput in;
  EXPECT_FALSE(in.active());
  for (char ch : std::string("12.5.3")) in.type(ch);  // a second '.' is ignored
  EXPECT_DOUBLE_EQ(in.value(), 12.53);
  in.type('-');
  EXPECT_DOUBLE_EQ(in.value(), -12.53);
  in.backspace();
  EXPECT_DOUBLE_EQ(in.value(), -12.5);
}

TEST(TransformModes, MouseDrivesEachModeAndATypedValueWins) {
  const Eigen::MatrixXd start = Eigen::MatrixXd::Identity(3, 3);
  const Eigen::Vector3d pivot = start.colwise().mean().transpose();
  TransformMouse m;
  m.pivot_screen = {100, 100};
  m.start = {150, 100};
  m.current = {100, 150};  // a quarter turn clockwise on screen (y down), at the same distance
  m.start_point = Eigen::Vector3d(0, 0, 0);
  m.current_point = Eigen::Vector3d(0.2, 0.5, -0.1);
  m.view_axis = Eigen::Vector3d(0, 0, -1);
  EXPECT_NEAR(rotate_angle_from_mouse(m), 90.0, 1e-12);
  EXPECT_NEAR(resize_factor_from_mouse(m), 1.0, 1e-12);

  TransformSession grab(TransformKind::Translate, start, Eigen::Vector3d::Ones(), pivot, Eigen::Matrix3d::Identity(), {});
  grab.set_mouse(m);
  EXPECT_LT((grab.map().translation - Eigen::Vector3d(0.2, 0.5, -0.1)).norm(), 1e-15);
  grab.press_axis(1);
  EXPECT_LT((grab.map().translation - Eigen::Vector3d(0, 0.5, 0)).norm(), 1e-15) << "Y: the motion along y only";
  grab.numeric().type('2');
  EXPECT_LT((grab.map().translation - Eigen::Vector3d(0, 2, 0)).norm(), 1e-15);

  TransformSession turn(TransformKind::Rotate, start, Eigen::Vector3d::Ones(), pivot, Eigen::Matrix3d::Identity(), {});
  turn.set_mouse(m);
  const Eigen::MatrixXd P = turn.positions();
  const Eigen::Vector3d k(0, 0, -1);
  for (int i = 0; i < 3; ++i)
    EXPECT_LT((P.row(i).transpose() - (pivot + rodrigues(start.row(i).transpose() - pivot, k, M_PI / 2))).norm(), 1e-12);
  turn.press_axis(2);  // +Z points towards the viewer here: the turn flips so the points follow the mouse
  const Eigen::AngleAxisd aa(turn.map().linear);
  EXPECT_NEAR(aa.angle(), M_PI / 2, 1e-12);
  EXPECT_LT((aa.axis() - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);

  m.current = {200, 100};
  TransformSession grow(TransformKind::Resize, start, Eigen::Vector3d::Ones(), pivot, Eigen::Matrix3d::Identity(), {});
  grow.set_mouse(m);
  EXPECT_NEAR(grow.map().linear(1, 1), 2.0, 1e-12);
  grow.press_axis(0);
  EXPECT_NEAR(grow.map().linear(0, 0), 2.0, 1e-12);
  EXPECT_NEAR(grow.map().linear(1, 1), 1.0, 1e-12);
}

TEST(TransformPoints, SoftWeightsScaleTheMotionAndMirrorPartnersFollow) {
  const cw::Scene scene = bar_scene();
  const Eigen::MatrixXd& V = scene.posed_cage;
  Eigen::VectorXd w = Eigen::VectorXd::Zero(V.rows());
  int a = -1, on_plane = -1;  // a handle with x > 0, and one on the plane x = 0
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    if (a < 0 && V(i, 0) > 0.1) a = int(i);
    if (on_plane < 0 && std::abs(V(i, 0)) < 1e-12) on_plane = int(i);
  }
  ASSERT_GE(a, 0);
  ASSERT_GE(on_plane, 0);
  w[a] = 1.0;
  w[on_plane] = 0.25;
  const AffineMap map = translate_by(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.1, 0.2, 0.3));
  const Eigen::MatrixXd plain = transform_points(V, w, map, {});
  EXPECT_LT((plain.row(a) - V.row(a) - Eigen::RowVector3d(0.1, 0.2, 0.3)).norm(), 1e-15);
  EXPECT_LT((plain.row(on_plane) - V.row(on_plane) - 0.25 * Eigen::RowVector3d(0.1, 0.2, 0.3)).norm(), 1e-15);
  int unmoved = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i) unmoved += plain.row(i) == V.row(i);
  EXPECT_EQ(unmoved, V.rows() - 2);

  MirrorPairs mirror;
  mirror.axis = 0;
  mirror.partner = cw::mirror_partners(scene.cage->V, 0);
  const Eigen::MatrixXd mirrored = transform_points(V, w, map, mirror);
  const int b = mirror.partner[size_t(a)];
  ASSERT_NE(b, a);
  EXPECT_LT((mirrored.row(b) - V.row(b) - Eigen::RowVector3d(-0.1, 0.2, 0.3)).norm(), 1e-15);
  EXPECT_EQ(mirrored(on_plane, 0), V(on_plane, 0)) << "a handle on the plane stays on it";
  EXPECT_NEAR(mirrored(on_plane, 1) - V(on_plane, 1), 0.25 * 0.2, 1e-15);

  w[b] = -1.0;  // locked: stays, even as the mirror partner of a moving point
  const Eigen::MatrixXd locked = transform_points(V, w, map, mirror);
  EXPECT_TRUE(locked.row(b) == V.row(b));
  EXPECT_TRUE(locked.row(a) == mirrored.row(a));
}

TEST(TransformConverters, CageCommandIsOneUndoStepRestoringBitForBit) {
  cw::Scene scene = bar_scene();
  const Eigen::MatrixXd before = scene.posed_cage;
  const auto cage = cage_handle_converter();
  Eigen::VectorXd w = Eigen::VectorXd::Zero(before.rows());
  w[3] = w[4] = 1.0;
  const Eigen::MatrixXd after = transform_points(before, w, rotate_map(Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d::UnitZ(), 33.3), {});
  History history;
  history.execute(cage->command(scene, after, "rotate"), scene);
  EXPECT_EQ(history.undo_name(), "Rotate 2 handles");
  EXPECT_TRUE(scene.posed_cage == after);
  history.undo(scene);
  EXPECT_TRUE(scene.posed_cage == before) << "bit for bit";
  history.redo(scene);
  EXPECT_TRUE(scene.posed_cage == after);
  EXPECT_EQ(cage->rest_positions(scene), scene.cage->V);
  // The bar's end faces are +-z: the local frame of a handle there has z along the face normals' sum.
  const Eigen::Matrix3d frame = cage->local_frame(scene, {0});
  EXPECT_NEAR(std::abs(frame.determinant()), 1.0, 1e-12);
  EXPECT_LT((frame.transpose() * frame - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(TransformConverters, LatticePointsPreviewAndCommit) {
  cw::Scene scene = bar_scene();
  scene.stack = add_deformer(scene, "lattice", {{"dims", {2, 2, 3}}});
  const auto lattice = lattice_point_converter(0);
  const Eigen::MatrixXd P = lattice->positions(scene);
  ASSERT_EQ(P.rows(), 12);
  EXPECT_LT((P - lattice->rest_positions(scene)).norm(), 1e-12);
  EXPECT_EQ(lattice->neighbours(scene).num_vertices(), 12);
  Eigen::MatrixXd moved = P;
  moved.row(5) += Eigen::RowVector3d(0.0, 0.1, 0.0);
  const auto stack = scene.stack;
  History history;
  history.execute(lattice->command(scene, moved, "move"), scene);
  EXPECT_LT((lattice->positions(scene) - moved).norm(), 1e-12);
  history.undo(scene);
  EXPECT_EQ(scene.stack, stack);
  EXPECT_THROW(polyline_point_converter(0)->positions(scene), cw::Error) << "entry 0 is a lattice";
}
