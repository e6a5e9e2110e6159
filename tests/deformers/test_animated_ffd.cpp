// Animated FFDs, the lecture's three cases: (a) control points animated (W bound once, C(t) keyed),
// (b) a deformed lattice tool moved through space past a fixed object, (c) the object moved through a
// fixed deformed space.
#include <gtest/gtest.h>

#include "tests/test_meshes.h"

#include <cmath>

#include "core/animation/animated_ffd.h"
#include "core/base/error.h"
#include "core/deformers/ffd_lattice.h"
#include "core/deformers/global_deformations.h"
#include "core/geometry/mesh.h"

using namespace cw;
using cw_test::make_bar;


// A 3x3x3 Bernstein tool (degree 2) whose only interior point is lifted by `lift` along +x.
static LatticeTool bump_tool(double lift) {
  LatticeTool tool(Eigen::Vector3d(1.0, 1.0, 1.0), 2, 2, 2);
  tool.set_displacement(1, 1, 1, Eigen::Vector3d(lift, 0, 0));
  return tool;
}

static RigidPath straight_path(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double t0, double t1) {
  RigidPath p;
  p.translation.add_key(t0, from.transpose());
  p.translation.add_key(t1, to.transpose());
  return p;
}

TEST(LatticeTool, DisplacementFieldIsBernsteinAndVanishesOnTheBoundary) {
  const LatticeTool tool = bump_tool(0.8);
  // Centre: s = t = u = 1/2, B_1^2(1/2) = 2 * 1/2 * 1/2 = 1/2, so d = (1/2)^3 * lift.
  EXPECT_NEAR(tool.displacement_at(Eigen::Vector3d::Zero()).x(), 0.125 * 0.8, 1e-15);
  // At (s,t,u) = (1/4, 1/2, 3/4): B_1^2(s) = 2 s (1 - s).
  const Eigen::Vector3d q(-0.25, 0.0, 0.25);
  const double b = [](double s) { return 2 * s * (1 - s); }(0.25);
  EXPECT_NEAR(tool.displacement_at(q).x(), b * 0.5 * b * 0.8, 1e-15);
  EXPECT_EQ(tool.displacement_at(q).y(), 0.0);
  // On a face and outside: exactly zero.
  EXPECT_EQ(tool.displacement_at(Eigen::Vector3d(0.5, 0.1, -0.2)).norm(), 0.0);
  EXPECT_EQ(tool.displacement_at(Eigen::Vector3d(0.1, -0.5, 0.2)).norm(), 0.0);
  EXPECT_EQ(tool.displacement_at(Eigen::Vector3d(3.0, 0.0, 0.0)).norm(), 0.0);
  // Near the face the field goes to zero continuously.
  EXPECT_LT(tool.displacement_at(Eigen::Vector3d(0.5 - 1e-6, 0.0, 0.0)).norm(), 1e-5);
}

TEST(LatticeTool, RejectsBoundaryMotionAndBadInput) {
  LatticeTool tool(Eigen::Vector3d(1, 2, 3), 3, 3, 3);
  EXPECT_EQ(tool.num_points(), 64);
  EXPECT_THROW(tool.set_displacement(0, 1, 1, Eigen::Vector3d(0.1, 0, 0)), Error);
  EXPECT_THROW(tool.set_displacement(1, 1, 4, Eigen::Vector3d(0.1, 0, 0)), Error);
  EXPECT_THROW(tool.set_displacement(1, 1, 1, Eigen::Vector3d(NAN, 0, 0)), Error);
  tool.set_displacement(1, 2, 1, Eigen::Vector3d(0.1, 0, 0));
  Eigen::MatrixXd P = tool.rest_points();
  P(tool.index(1, 1, 1), 2) += 0.3;
  tool.set_deformed_points(P, "tool.json");
  EXPECT_DOUBLE_EQ(tool.displacements()(tool.index(1, 1, 1), 2), 0.3);
  EXPECT_EQ(tool.displacements()(tool.index(1, 2, 1), 0), 0.0);  // replaced by the new deformed points
  P(tool.index(3, 1, 1), 0) += 0.1;
  try {
    tool.set_deformed_points(P, "tool.json");
    FAIL() << "boundary motion accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("tool.json: lattice point"), std::string::npos);
  }
  EXPECT_THROW(tool.set_deformed_points(Eigen::MatrixXd::Zero(5, 3)), Error);
  EXPECT_THROW(LatticeTool(Eigen::Vector3d(1, 0, 1), 2, 2, 2), Error);
  EXPECT_THROW(LatticeTool(Eigen::Vector3d(1, 1, 1), 0, 2, 2), Error);
}

TEST(ToolPass, ToolFarFromTheObjectLeavesItIdentical) {
  const Mesh bar = make_bar(20, 8, 0.2, 2.0);
  ToolPassAnimation anim{bar.V, bump_tool(0.5), straight_path({5, 0, 1}, {5, 0, -1}, 0, 1)};
  for (double t : {0.0, 0.3, 1.0}) EXPECT_TRUE(anim.at(t) == bar.V);
}

TEST(ToolPass, VerticesOutsideTheToolAreExactlyUntouched) {
  const Mesh bar = make_bar(40, 8, 0.2, 4.0);
  const LatticeTool tool = bump_tool(0.5);
  RigidPath path = straight_path({0, 0, 1.0}, {0, 0, 3.0}, 0, 1);
  path.rotation.add_key(0, Eigen::RowVector3d(0, 0, 0));
  path.rotation.add_key(1, Eigen::RowVector3d(0, 0, 90));
  const ToolPassAnimation anim{bar.V, tool, path};
  for (double t : {0.0, 0.4, 1.0}) {
    const Eigen::MatrixXd D = anim.at(t);
    const Eigen::Affine3d pose = path.at(t);
    int inside = 0, moved = 0;
    for (Eigen::Index i = 0; i < D.rows(); ++i) {
      const Eigen::Vector3d local = pose.inverse() * Eigen::Vector3d(bar.V.row(i).transpose());
      if (tool.contains(local)) {
        ++inside;
        moved += (D.row(i) - bar.V.row(i)).norm() > 1e-6;
        // Inside: v' = v + R d(local).
        const Eigen::Vector3d expected = bar.V.row(i).transpose() + pose.linear() * tool.displacement_at(local);
        EXPECT_LT((D.row(i).transpose() - expected).norm(), 1e-14);
      } else {
        EXPECT_TRUE(D.row(i) == bar.V.row(i)) << "vertex " << i << " outside the tool moved at t=" << t;
      }
    }
    EXPECT_GT(inside, 20);
    EXPECT_GT(moved, 20);
  }
}

TEST(ToolPass, ObjectDeformsContinuouslyAsTheToolPasses) {
  const Mesh bar = make_bar(40, 8, 0.2, 2.0);
  // The tool sweeps along the whole bar, entering and leaving it.
  const ToolPassAnimation anim{bar.V, bump_tool(0.6), straight_path({0, 0, -1.0}, {0, 0, 3.0}, 0, 1)};
  const double diag = bbox_diagonal(bar.V);
  const double dt = 1e-3;
  double max_step = 0, max_deformation = 0;
  Eigen::MatrixXd previous = anim.at(0);
  EXPECT_TRUE(previous == bar.V);  // starts outside the object
  for (int s = 1; s <= 1000; ++s) {
    const Eigen::MatrixXd D = anim.at(s * dt);
    max_step = std::max(max_step, (D - previous).rowwise().norm().maxCoeff());
    max_deformation = std::max(max_deformation, (D - bar.V).rowwise().norm().maxCoeff());
    previous = D;
  }
  EXPECT_TRUE(previous == bar.V);  // ends outside the object
  EXPECT_GT(max_deformation, 0.025 * diag);  // the bump peaks at lift / 8 = 0.075
  // Tool speed 4 units per unit time, field gradient bounded: a step of 1e-3 moves vertices by O(1e-3).
  EXPECT_LT(max_step, 5e-3 * diag);
  EXPECT_LT(max_step, 0.05 * max_deformation);
}

TEST(ControlPointAnimation, LatticeControlPointsFollowTheirPoseTrack) {
  const Mesh bar = make_bar(10, 6, 0.2, 2.0);
  const Lattice lattice = fit_lattice(bar.V, {3, 3, 4}, LatticeInterpolation::Bernstein, 0.05);
  const LatticeBinding binding = bind_lattice(bar.V, lattice);
  const Eigen::MatrixXd rest = lattice.rest_points();
  Eigen::MatrixXd posed = rest;
  posed.col(0) += 0.3 * posed.col(2);  // shear
  ControlPointAnimation anim;
  anim.W = binding.W;
  anim.pose.add_key(0, rest);
  anim.pose.add_key(1, posed);
  anim.to_controls = [&](const Eigen::MatrixXd& P) { return binding.controls(P); };
  // W * C may run in single precision (WeightMatrix's dense path): compare relative to the size.
  const double tol = 1e-6 * bbox_diagonal(bar.V);
  EXPECT_LT((anim.at(0) - bar.V).cwiseAbs().maxCoeff(), tol);
  const Eigen::MatrixXd end = anim.at(1);
  EXPECT_LT((end - binding.deform(posed)).cwiseAbs().maxCoeff(), tol);
  // Linear key interpolation and linear W: the midpoint frame is the mean of the end frames.
  EXPECT_LT((anim.at(0.5) - 0.5 * (bar.V + end)).cwiseAbs().maxCoeff(), tol);
  // A shear is affine, so the lattice reproduces it exactly.
  Eigen::MatrixXd sheared = bar.V;
  sheared.col(0) += 0.3 * sheared.col(2);
  EXPECT_LT((end - sheared).cwiseAbs().maxCoeff(), tol);
  EXPECT_GT((end - bar.V).cwiseAbs().maxCoeff(), 0.1);
}

TEST(ControlPointAnimation, WrongPointCountIsAnError) {
  ControlPointAnimation anim;
  anim.W = WeightMatrix::from_dense(Eigen::MatrixXd::Ones(4, 3) / 3.0);
  anim.pose.add_key(0, Eigen::MatrixXd::Zero(5, 3));
  EXPECT_THROW(anim.at(0), Error);
}

TEST(ObjectThroughSpace, ObjectMovedThroughAFixedTwist) {
  const Mesh bar = make_bar(10, 6, 0.2, 1.0);
  TwistParams twist_params;
  twist_params.k = 1.5;
  ObjectThroughSpaceAnimation anim;
  anim.V = bar.V;
  anim.path = straight_path({0, 0, 0}, {0, 0, 2}, 0, 2);
  anim.space = [&](const Eigen::MatrixXd& P) { return twist(P, twist_params); };
  for (double t : {0.0, 0.5, 2.0}) {
    const Eigen::MatrixXd D = anim.at(t);
    for (Eigen::Index i = 0; i < D.rows(); ++i) {
      // The slide's twist at the moved position z = z0 + t.
      const double x = bar.V(i, 0), y = bar.V(i, 1), z = bar.V(i, 2) + t;
      EXPECT_NEAR(D(i, 0), x * std::cos(1.5 * z) - y * std::sin(1.5 * z), 1e-12);
      EXPECT_NEAR(D(i, 1), x * std::sin(1.5 * z) + y * std::cos(1.5 * z), 1e-12);
      EXPECT_NEAR(D(i, 2), z, 1e-12);
    }
  }
}

TEST(ObjectThroughSpace, ObjectMovedThroughAFixedLatticeTool) {
  const Mesh bar = make_bar(30, 8, 0.2, 1.0);
  const LatticeTool tool = bump_tool(0.5);
  const Eigen::Affine3d tool_pose(Eigen::Translation3d(0, 0, 5));
  ObjectThroughSpaceAnimation anim;
  anim.V = bar.V;
  anim.path = straight_path({0, 0, 0}, {0, 0, 10}, 0, 1);
  anim.path.rotation.add_key(0, Eigen::RowVector3d(0, 0, 0));
  anim.path.rotation.add_key(1, Eigen::RowVector3d(0, 0, 180));
  anim.space = [&](const Eigen::MatrixXd& P) { return tool.apply(P, tool_pose); };
  // Far from the tool: just the rigid motion.
  const Eigen::Affine3d T0 = anim.path.at(0.1);
  EXPECT_LT((anim.at(0.1) - transform_points(bar.V, T0)).cwiseAbs().maxCoeff(), 1e-14);
  // Passing through: deformed, and the difference to the rigid motion is the tool's field.
  const Eigen::MatrixXd mid = anim.at(0.45);
  const Eigen::MatrixXd rigid = transform_points(bar.V, anim.path.at(0.45));
  EXPECT_GT((mid - rigid).rowwise().norm().maxCoeff(), 0.01);
  for (Eigen::Index i = 0; i < mid.rows(); ++i) {
    const Eigen::Vector3d d = tool.displacement_at(tool_pose.inverse() * Eigen::Vector3d(rigid.row(i).transpose()));
    EXPECT_LT((mid.row(i) - rigid.row(i) - d.transpose()).norm(), 1e-14);
  }
}

TEST(RigidPath, EulerRotationAndValidation) {
  const Eigen::Matrix3d Rz = rotation_from_euler_degrees(Eigen::Vector3d(0, 0, 90));
  EXPECT_LT((Rz * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
  const Eigen::Matrix3d Rx = rotation_from_euler_degrees(Eigen::Vector3d(90, 0, 0));
  EXPECT_LT((Rx * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  // Rz * Ry * Rx order.
  const Eigen::Vector3d e(30, 40, 50);
  const Eigen::Matrix3d R = rotation_from_euler_degrees(e);
  const Eigen::Matrix3d expected = rotation_from_euler_degrees({0, 0, 50}) * rotation_from_euler_degrees({0, 40, 0}) *
                                   rotation_from_euler_degrees({30, 0, 0});
  EXPECT_LT((R - expected).norm(), 1e-14);

  RigidPath p = straight_path({0, 0, 0}, {2, 0, 0}, 0, 1);
  EXPECT_LT((p.at(0.25).translation() - Eigen::Vector3d(0.5, 0, 0)).norm(), 1e-15);
  RigidPath bad;
  EXPECT_THROW(bad.at(0), Error);  // no translation keys
  bad.translation.add_key(0, Eigen::MatrixXd::Zero(1, 2));
  EXPECT_THROW(bad.at(0), Error);  // not [x, y, z]
}

TEST(SampleFrames, EvaluatesEachTime) {
  const Mesh bar = make_bar(4, 4, 0.2, 1.0);
  ObjectThroughSpaceAnimation anim;
  anim.V = bar.V;
  anim.path = straight_path({0, 0, 0}, {1, 0, 0}, 0, 1);
  const std::vector<Eigen::MatrixXd> frames =
      sample_frames([&](double t) { return anim.at(t); }, {0.0, 0.5, 1.0});
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_NEAR(frames[1](0, 0) - bar.V(0, 0), 0.5, 1e-15);
  EXPECT_NEAR(frames[2](3, 0) - bar.V(3, 0), 1.0, 1e-15);
}
