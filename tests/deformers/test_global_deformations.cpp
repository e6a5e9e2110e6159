// Barr's global deformations against the lecture's formulas, evaluated independently here.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/base/error.h"
#include "core/deformers/global_deformations.h"

using namespace cw;

namespace {

Eigen::MatrixXd sample_points() {
  Eigen::MatrixXd P(8, 3);
  P << 0.3, -0.2, -1.0,  //
      1.0, 0.5, 0.0,     //
      -0.7, 0.25, 0.4,   //
      0.1, 0.9, 1.3,     //
      2.0, -1.5, 2.0,    //
      0.0, 0.0, 0.75,    //
      -1.2, 0.3, 2.6,    //
      0.5, 0.5, 3.5;
  return P;
}

// The slide's bend, written out case by case (z < z_min, inside, z > z_max).
Eigen::Vector3d slide_bend(double x, double y, double z, double zmin, double zmax, double y0, double rate) {
  double theta;
  if (z < zmin) theta = 0;
  else if (z > zmax) theta = rate * (zmax - zmin);
  else theta = rate * (z - zmin);
  const double C = std::cos(theta), S = std::sin(theta), R = y0 - y;
  if (z < zmin) return {x, y, z};
  if (z <= zmax) return {x, y0 - R * C, zmin - R * S};
  return {x, y0 - R * C + (z - zmax) * S, zmin - R * S + (z - zmax) * C};
}

}  // namespace

TEST(GlobalDeformations, TwistMatchesSlideFormula) {
  const Eigen::MatrixXd P = sample_points();
  TwistParams p;
  p.k = 1.2;
  const Eigen::MatrixXd Q = twist(P, p);
  for (int i = 0; i < P.rows(); ++i) {
    const double x = P(i, 0), y = P(i, 1), z = P(i, 2);
    EXPECT_NEAR(Q(i, 0), x * std::cos(1.2 * z) - y * std::sin(1.2 * z), 1e-12);
    EXPECT_NEAR(Q(i, 1), x * std::sin(1.2 * z) + y * std::cos(1.2 * z), 1e-12);
    EXPECT_NEAR(Q(i, 2), z, 1e-12);
  }
}

TEST(GlobalDeformations, TaperSlideProfileUsesPointExtent) {
  const Eigen::MatrixXd P = sample_points();
  TaperParams p;  // slide profile, z range from the points: -1 .. 3.5
  const Eigen::MatrixXd Q = taper(P, p);
  const double zmin = -1.0, zmax = 3.5;
  for (int i = 0; i < P.rows(); ++i) {
    const double s = (zmax - P(i, 2)) / (zmax - zmin);
    EXPECT_NEAR(Q(i, 0), s * P(i, 0), 1e-12);
    EXPECT_NEAR(Q(i, 1), s * P(i, 1), 1e-12);
    EXPECT_NEAR(Q(i, 2), P(i, 2), 1e-12);
  }
  // The top point collapses onto the axis, the bottom one is unchanged.
  EXPECT_NEAR(Q(7, 0), 0.0, 1e-12);
  EXPECT_NEAR(Q(0, 0), 0.3, 1e-12);
}

TEST(GlobalDeformations, TaperLinearAndQuadraticProfiles) {
  const Eigen::MatrixXd P = sample_points();
  TaperParams p;
  p.z_min = 0.0;
  p.z_max = 2.0;
  p.s0 = 1.0;
  p.s1 = 0.5;
  for (TaperProfile profile : {TaperProfile::Linear, TaperProfile::Quadratic}) {
    p.profile = profile;
    const Eigen::MatrixXd Q = taper(P, p);
    for (int i = 0; i < P.rows(); ++i) {
      double t = std::min(1.0, std::max(0.0, P(i, 2) / 2.0));
      if (profile == TaperProfile::Quadratic) t = t * t;
      const double s = 1.0 + (0.5 - 1.0) * t;
      EXPECT_NEAR(Q(i, 0), s * P(i, 0), 1e-12);
      EXPECT_NEAR(Q(i, 1), s * P(i, 1), 1e-12);
    }
  }
}

TEST(GlobalDeformations, BendMatchesSlideOnAllThreeRegions) {
  const Eigen::MatrixXd P = sample_points();  // z from -1 to 3.5: below, inside and beyond 0..2
  for (double rate : {1.0, 0.6}) {
    BendParams p;
    p.z_min = 0.0;
    p.z_max = 2.0;
    p.y0 = 1.5;
    p.rate = rate;
    const Eigen::MatrixXd Q = bend(P, p);
    int below = 0, inside = 0, beyond = 0;
    for (int i = 0; i < P.rows(); ++i) {
      const Eigen::Vector3d e = slide_bend(P(i, 0), P(i, 1), P(i, 2), 0.0, 2.0, 1.5, rate);
      EXPECT_NEAR((Q.row(i).transpose() - e).norm(), 0.0, 1e-12) << "point " << i;
      below += P(i, 2) < 0;
      inside += P(i, 2) >= 0 && P(i, 2) <= 2;
      beyond += P(i, 2) > 2;
    }
    EXPECT_GT(below, 0);
    EXPECT_GT(inside, 0);
    EXPECT_GT(beyond, 0);
  }
  // A hand-checked value: y = 0.5 (R = 1) at z = pi/2 with rate 1 and y0 = 1.5 lands at (y0, -R).
  BendParams p;
  p.z_min = 0;
  p.z_max = 2;
  p.y0 = 1.5;
  const Eigen::Vector3d q = bend_local(p, Eigen::Vector3d(0, 0.5, M_PI / 2));
  EXPECT_NEAR(q.y(), 1.5, 1e-12);
  EXPECT_NEAR(q.z(), -1.0, 1e-12);
}

TEST(GlobalDeformations, BendIsContinuousAndSmoothTailIsC1) {
  BendParams p;
  p.z_min = 0;
  p.z_max = 1;
  p.y0 = -2.0;  // centre below the points
  p.rate = 0.8;
  for (bool smooth : {false, true}) {
    p.smooth_tail = smooth;
    for (double zb : {p.z_min, p.z_max}) {
      const Eigen::Vector3d a = bend_local(p, {0.2, 0.3, zb - 1e-9}), b = bend_local(p, {0.2, 0.3, zb + 1e-9});
      EXPECT_LT((a - b).norm(), 1e-8);
    }
  }
  // With the smooth tail, the tail direction equals the in-region tangent at z_max.
  p.smooth_tail = true;
  const double h = 1e-6;
  const Eigen::Vector3d in_tangent = (bend_local(p, {0, 0.3, 1.0}) - bend_local(p, {0, 0.3, 1.0 - h})) / h;
  const Eigen::Vector3d tail = (bend_local(p, {0, 0.3, 1.0 + h}) - bend_local(p, {0, 0.3, 1.0})) / h;
  EXPECT_NEAR((in_tangent.normalized() - tail.normalized()).norm(), 0.0, 1e-4);
  // The tail is a rigid copy: distances between tail points are kept.
  const Eigen::Vector3d t1 = bend_local(p, {0, 0.3, 1.5}), t2 = bend_local(p, {0, 0.1, 2.5});
  EXPECT_NEAR((t1 - t2).norm(), (Eigen::Vector3d(0, 0.3, 1.5) - Eigen::Vector3d(0, 0.1, 2.5)).norm(), 1e-12);
}

TEST(GlobalDeformations, AxisAndFrameSelectTheLocalFrame) {
  const Eigen::MatrixXd P = sample_points();
  // Twist about x: the cyclic permutation makes (y, z, x) the local (x, y, z).
  TwistParams p;
  p.k = 0.7;
  p.frame.axis = Axis::X;
  const Eigen::MatrixXd Q = twist(P, p);
  for (int i = 0; i < P.rows(); ++i) {
    const double x = P(i, 0), y = P(i, 1), z = P(i, 2);
    EXPECT_NEAR(Q(i, 0), x, 1e-12);
    EXPECT_NEAR(Q(i, 1), y * std::cos(0.7 * x) - z * std::sin(0.7 * x), 1e-12);
    EXPECT_NEAR(Q(i, 2), y * std::sin(0.7 * x) + z * std::cos(0.7 * x), 1e-12);
  }
  // Origin and rotation: deforming in a moved frame equals moving, deforming, moving back.
  TwistParams moved = p;
  moved.frame.axis = Axis::Z;
  moved.frame.origin = Eigen::Vector3d(1, 2, 3);
  moved.frame.rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  TwistParams plain;
  plain.k = p.k;
  const Eigen::Matrix3d R = moved.frame.rotation;
  Eigen::MatrixXd local = (P.rowwise() - moved.frame.origin.transpose()) * R;  // rows: R^T (p - o)
  const Eigen::MatrixXd expected = (twist(local, plain) * R.transpose()).rowwise() + moved.frame.origin.transpose();
  EXPECT_LT((twist(P, moved) - expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(GlobalDeformations, BadParametersThrow) {
  const Eigen::MatrixXd P = sample_points();
  TwistParams t;
  t.k = std::nan("");
  EXPECT_THROW(twist(P, t), Error);
  t.k = INFINITY;
  EXPECT_THROW(twist(P, t), Error);
  BendParams b;
  b.z_min = 1;
  b.z_max = 1;
  EXPECT_THROW(bend(P, b), Error);
  b.z_max = 2;
  b.y0 = std::nan("");
  EXPECT_THROW(bend(P, b), Error);
  TaperParams tp;
  tp.z_min = 3;
  tp.z_max = 2;
  EXPECT_THROW(taper(P, tp), Error);
  TaperParams flat;  // all points at one z: the slide profile is undefined
  Eigen::MatrixXd F = P;
  F.col(2).setConstant(1.0);
  EXPECT_THROW(taper(F, flat), Error);
  TwistParams skew;
  skew.k = 1;
  skew.frame.rotation(0, 1) = 0.5;  // not a rotation
  EXPECT_THROW(twist(P, skew), Error);
  EXPECT_THROW(parse_axis("w"), Error);
  try {
    bend(P, BendParams{DeformerFrame{}, 2.0, 1.0});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("z_min"), std::string::npos);
  }
}
