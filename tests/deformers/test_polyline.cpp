// Polyline deformation: rotation-minimising frames, identity at rest, rigid motions, bending without
// tearing at joints.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/base/error.h"
#include "core/deformers/polyline_deformer.h"

using namespace cw;

namespace {

// A tube of points around the z axis, z in [0, 3].
Eigen::MatrixXd tube(int rings, int around, double radius) {
  Eigen::MatrixXd V(rings * around, 3);
  for (int r = 0; r < rings; ++r)
    for (int a = 0; a < around; ++a) {
      const double phi = 2 * M_PI * a / around;
      V.row(r * around + a) << radius * std::cos(phi), radius * std::sin(phi), 3.0 * r / (rings - 1);
    }
  return V;
}

Eigen::MatrixXd straight_polyline() {
  Eigen::MatrixXd P(4, 3);
  P << 0, 0, 0, 0, 0, 1, 0, 0, 2, 0, 0, 3;
  return P;
}

}  // namespace

TEST(Polyline, FramesAreOrthonormalAndRotationMinimising) {
  Eigen::MatrixXd P(5, 3);
  P << 0, 0, 0, 1, 0, 0, 2, 1, 0, 2, 2, 1, 1, 3, 2;
  const auto frames = polyline_frames(P, Eigen::Vector3d(0, 0, 1));
  ASSERT_EQ(frames.size(), 4u);
  for (size_t j = 0; j < frames.size(); ++j) {
    EXPECT_LT((frames[j].transpose() * frames[j] - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(frames[j].determinant(), 1.0, 1e-12);
    const Eigen::Vector3d t = (P.row(j + 1) - P.row(j)).transpose().normalized();
    EXPECT_LT((frames[j].col(0) - t).norm(), 1e-12);
  }
  // A planar polyline keeps the plane normal as the frame normal: no twist is introduced.
  Eigen::MatrixXd Q(4, 3);
  Q << 0, 0, 0, 1, 0, 0, 2, 1, 0, 2, 3, 0;
  for (const auto& F : polyline_frames(Q, Eigen::Vector3d(0, 0, 1))) EXPECT_LT((F.col(1) - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);
}

TEST(Polyline, RestIsIdentityAndRigidMotionIsRigid) {
  const Eigen::MatrixXd V = tube(13, 8, 0.3);
  const Eigen::MatrixXd P = straight_polyline();
  const PolylineBinding b = bind_polyline(V, P);
  EXPECT_LT((b.deform(P) - V).cwiseAbs().maxCoeff(), 1e-12);
  // The points fix a polyline only up to a roll about itself, and rotation-minimising frames add no
  // roll: a rotation about an axis perpendicular to the first segment is reproduced exactly.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, 2, 0).normalized()).toRotationMatrix();
  const Eigen::RowVector3d t(1, -2, 0.5);
  const Eigen::MatrixXd moved = (P * R.transpose()).rowwise() + t;
  const Eigen::MatrixXd expected = (V * R.transpose()).rowwise() + t;
  EXPECT_LT((b.deform(moved) - expected).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(Polyline, BendingFollowsSegmentsAndDoesNotTear) {
  const Eigen::MatrixXd V = tube(61, 12, 0.3);
  const Eigen::MatrixXd P = straight_polyline();
  const PolylineBinding b = bind_polyline(V, P);
  // Bend the last two segments by 90 degrees about the x axis at the joint z = 1.
  Eigen::MatrixXd posed(4, 3);
  posed << 0, 0, 0, 0, 0, 1, 0, 1, 1, 0, 2, 1;
  const Eigen::MatrixXd D = b.deform(posed);
  // A point next to the middle of the first segment is untouched; one near the middle of the last
  // segment is carried rigidly with it (z -> y, x kept, local offset rotated).
  for (int v = 0; v < V.rows(); ++v) {
    const double z = V(v, 2);
    if (std::abs(z - 0.25) < 1e-9) {
      EXPECT_LT((D.row(v) - V.row(v)).norm(), 1e-9);
    }
    if (std::abs(z - 2.75) < 1e-9) {
      const Eigen::RowVector3d expected(V(v, 0), z - 1.0, 1.0 - V(v, 1));
      EXPECT_LT((D.row(v) - expected).norm(), 1e-9) << "vertex " << v;
    }
  }
  // No tearing: along each generator line of the tube, neighbouring rest points (0.05 apart) stay
  // close after bending (the bend squeezes or stretches, but no gap opens at the joints).
  double worst = 0;
  for (int a = 0; a < 12; ++a)
    for (int r = 0; r + 1 < 61; ++r) worst = std::max(worst, (D.row((r + 1) * 12 + a) - D.row(r * 12 + a)).norm());
  EXPECT_LT(worst, 0.15);
  // Stretching a segment stretches the bound points along it.
  Eigen::MatrixXd stretched = P;
  stretched.row(3) << 0, 0, 4;
  const Eigen::MatrixXd S = b.deform(stretched);
  for (int v = 0; v < V.rows(); ++v)
    if (std::abs(V(v, 2) - 2.75) < 1e-9) {
      EXPECT_NEAR(S(v, 2), 2.0 + 0.75 * 2.0, 1e-9);
    }
}

TEST(Polyline, BadPolylinesThrow) {
  const Eigen::MatrixXd V = tube(3, 4, 0.3);
  EXPECT_THROW(bind_polyline(V, Eigen::MatrixXd::Zero(1, 3)), Error);
  Eigen::MatrixXd dup(3, 3);
  dup << 0, 0, 0, 0, 0, 0, 0, 0, 1;
  EXPECT_THROW(bind_polyline(V, dup), Error);
  const PolylineBinding b = bind_polyline(V, straight_polyline());
  EXPECT_THROW(b.deform(Eigen::MatrixXd::Zero(3, 3)), Error);
  Eigen::MatrixXd nan = straight_polyline();
  nan(2, 1) = std::nan("");
  EXPECT_THROW(b.deform(nan), Error);
  PolylineBindOptions o;
  o.blend = -1;
  EXPECT_THROW(bind_polyline(V, straight_polyline(), o), Error);
}
