#pragma once
// Global deformations (Barr 1984, "Global and local deformations of solid primitives"), with the
// lecture's formulas. Each works in a local frame: p_local = A^T R^T (p - origin), where R is the
// deformer's orientation and A a cyclic axis permutation that makes the chosen deformation axis the
// local z; the formula is applied there and the result transformed back.
//   taper: x' = s(z) x, y' = s(z) y, z' = z with profile
//          slide:     s(z) = (z_max - z) / (z_max - z_min)   (unclamped, exactly as on the slide)
//          linear:    s = s0 + (s1 - s0) t,  t = clamp((z - z_min) / (z_max - z_min), 0, 1)
//          quadratic: s = s0 + (s1 - s0) t^2
//          z_min / z_max default (NaN) to the points' extent along the local z.
//   twist: x' = x cos(kz) - y sin(kz), y' = x sin(kz) + y cos(kz), z' = z.
//   bend:  bend region z_min..z_max, centre of bend (y0, z_min), theta = rate * (clamp(z) - z_min),
//          R = y0 - y, C = cos theta, S = sin theta;
//          y' = y (z < z_min), y0 - R C (inside), y0 - R C + (z - z_max) S (z > z_max),
//          z' = z (z < z_min), z_min - R S (inside), z_min - R S + (z - z_max) C (z > z_max).
//          The slide's beyond-region terms do not continue the in-region tangent (the part beyond
//          z_max leaves at a kink); smooth_tail = true uses the tangent of the rotated axis instead:
//          y' = y0 - R C - (z - z_max) S, z' = z_min - R S + (z - z_max) C (C1 at z_max).
// Inputs: V (#V x 3); outputs: deformed #V x 3. Invalid parameters (NaN/Inf, z_min >= z_max, a
// non-rotation orientation) throw cw::Error.
#include <Eigen/Core>
#include <limits>
#include <string>

namespace cw {

enum class Axis { X = 0, Y = 1, Z = 2 };
// "x", "y", "z" (case-insensitive); cw::Error otherwise.
Axis parse_axis(const std::string& name);
std::string axis_name(Axis axis);

struct DeformerFrame {
  Axis axis = Axis::Z;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // columns: the frame's x, y, z in world

  // World -> local (deformation axis is local z) and back.
  Eigen::Vector3d to_local(const Eigen::Vector3d& p) const;
  Eigen::Vector3d to_world(const Eigen::Vector3d& q) const;
  void validate(const std::string& who) const;
};

enum class TaperProfile { Slide, Linear, Quadratic };
TaperProfile parse_taper_profile(const std::string& name);  // "slide", "linear", "quadratic"

constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();

struct TaperParams {
  DeformerFrame frame;
  TaperProfile profile = TaperProfile::Slide;
  double z_min = kUnset, z_max = kUnset;  // NaN = extent of the points along the local axis
  double s0 = 1.0, s1 = 0.0;              // linear / quadratic: scale at z_min and at z_max
};

struct TwistParams {
  DeformerFrame frame;
  double k = 0.0;  // twist factor: radians per unit length along the axis
};

struct BendParams {
  DeformerFrame frame;
  double z_min = 0.0, z_max = 1.0;  // bend region along the local axis
  double y0 = 0.0;                   // centre of bend is (y0, z_min) in the local y-z plane
  double rate = 1.0;                 // theta = rate * (z - z_min) inside the region (slide: 1)
  bool smooth_tail = false;          // see header comment
};

// The scalar profiles / maps in local coordinates (exposed for tests and display).
double taper_scale(const TaperParams& params, double z_min, double z_max, double z);
Eigen::Vector3d twist_local(double k, const Eigen::Vector3d& q);
Eigen::Vector3d bend_local(const BendParams& params, const Eigen::Vector3d& q);

Eigen::MatrixXd taper(const Eigen::MatrixXd& V, const TaperParams& params);
Eigen::MatrixXd twist(const Eigen::MatrixXd& V, const TwistParams& params);
Eigen::MatrixXd bend(const Eigen::MatrixXd& V, const BendParams& params);

}  // namespace cw
