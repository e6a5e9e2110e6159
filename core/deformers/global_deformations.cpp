#include "core/deformers/global_deformations.h"

#include <Eigen/LU>
#include <algorithm>
#include <cctype>
#include <cmath>

#include "core/base/error.h"

namespace cw {

Axis parse_axis(const std::string& name) {
  std::string n = name;
  std::transform(n.begin(), n.end(), n.begin(), [](unsigned char c) { return std::tolower(c); });
  if (n == "x") return Axis::X;
  if (n == "y") return Axis::Y;
  if (n == "z") return Axis::Z;
  throw Error("unknown axis '" + name + "' (expected x, y or z)");
}

std::string axis_name(Axis axis) { return axis == Axis::X ? "x" : axis == Axis::Y ? "y" : "z"; }

TaperProfile parse_taper_profile(const std::string& name) {
  if (name == "slide") return TaperProfile::Slide;
  if (name == "linear") return TaperProfile::Linear;
  if (name == "quadratic") return TaperProfile::Quadratic;
  throw Error("unknown taper profile '" + name + "' (expected slide, linear or quadratic)");
}

// Cyclic permutation keeps the local frame right-handed: axis a becomes local z.
Eigen::Vector3d DeformerFrame::to_local(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d v = rotation.transpose() * (p - origin);
  const int a = static_cast<int>(axis);
  return {v[(a + 1) % 3], v[(a + 2) % 3], v[a]};
}

Eigen::Vector3d DeformerFrame::to_world(const Eigen::Vector3d& q) const {
  const int a = static_cast<int>(axis);
  Eigen::Vector3d v;
  v[(a + 1) % 3] = q[0];
  v[(a + 2) % 3] = q[1];
  v[a] = q[2];
  return rotation * v + origin;
}

static void check_finite(double x, const std::string& who, const char* name) {
  if (!std::isfinite(x)) throw Error(who + ": parameter '" + name + "' is NaN or infinite");
}

void DeformerFrame::validate(const std::string& who) const {
  for (int i = 0; i < 3; ++i) check_finite(origin[i], who, "origin");
  for (int i = 0; i < 9; ++i) check_finite(rotation.data()[i], who, "orientation");
  if ((rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      rotation.determinant() < 0)
    throw Error(who + ": orientation is not a rotation");
}

static void local_extent(const Eigen::MatrixXd& V, const DeformerFrame& frame, double& lo, double& hi) {
  lo = std::numeric_limits<double>::infinity();
  hi = -lo;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const double z = frame.to_local(V.row(i).transpose())[2];
    lo = std::min(lo, z);
    hi = std::max(hi, z);
  }
}

template <class LocalMap>
static Eigen::MatrixXd map_points(const Eigen::MatrixXd& V, const DeformerFrame& frame, const LocalMap& f) {
  if (V.cols() != 3 && V.rows() > 0) throw Error("global deformation: points must have 3 coordinates");
  Eigen::MatrixXd out(V.rows(), 3);
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    out.row(i) = frame.to_world(f(frame.to_local(V.row(i).transpose()))).transpose();
  return out;
}

double taper_scale(const TaperParams& p, double z_min, double z_max, double z) {
  if (p.profile == TaperProfile::Slide) return (z_max - z) / (z_max - z_min);
  const double t = std::clamp((z - z_min) / (z_max - z_min), 0.0, 1.0);
  const double u = p.profile == TaperProfile::Linear ? t : t * t;
  return p.s0 + (p.s1 - p.s0) * u;
}

Eigen::Vector3d twist_local(double k, const Eigen::Vector3d& q) {
  const double c = std::cos(k * q.z()), s = std::sin(k * q.z());
  return {q.x() * c - q.y() * s, q.x() * s + q.y() * c, q.z()};
}

Eigen::Vector3d bend_local(const BendParams& p, const Eigen::Vector3d& q) {
  const double y = q.y(), z = q.z();
  if (z < p.z_min) return q;
  const double theta = p.rate * (std::min(z, p.z_max) - p.z_min);
  const double C = std::cos(theta), S = std::sin(theta), R = p.y0 - y;
  double yb = p.y0 - R * C, zb = p.z_min - R * S;
  if (z > p.z_max) {
    yb += (p.smooth_tail ? -1.0 : 1.0) * (z - p.z_max) * S;
    zb += (z - p.z_max) * C;
  }
  return {q.x(), yb, zb};
}

Eigen::MatrixXd taper(const Eigen::MatrixXd& V, const TaperParams& p) {
  const std::string who = "taper";
  p.frame.validate(who);
  check_finite(p.s0, who, "s0");
  check_finite(p.s1, who, "s1");
  double lo = p.z_min, hi = p.z_max;
  if (std::isnan(lo) || std::isnan(hi)) {
    double elo, ehi;
    local_extent(V, p.frame, elo, ehi);
    if (std::isnan(lo)) lo = elo;
    if (std::isnan(hi)) hi = ehi;
  }
  check_finite(lo, who, "z_min");
  check_finite(hi, who, "z_max");
  if (!(lo < hi)) throw Error(who + ": z_min must be less than z_max (the points have no extent along the axis?)");
  return map_points(V, p.frame, [&](const Eigen::Vector3d& q) {
    const double s = taper_scale(p, lo, hi, q.z());
    return Eigen::Vector3d(s * q.x(), s * q.y(), q.z());
  });
}

Eigen::MatrixXd twist(const Eigen::MatrixXd& V, const TwistParams& p) {
  p.frame.validate("twist");
  check_finite(p.k, "twist", "k");
  return map_points(V, p.frame, [&](const Eigen::Vector3d& q) { return twist_local(p.k, q); });
}

Eigen::MatrixXd bend(const Eigen::MatrixXd& V, const BendParams& p) {
  const std::string who = "bend";
  p.frame.validate(who);
  check_finite(p.z_min, who, "z_min");
  check_finite(p.z_max, who, "z_max");
  check_finite(p.y0, who, "y0");
  check_finite(p.rate, who, "rate");
  if (!(p.z_min < p.z_max)) throw Error(who + ": z_min must be less than z_max");
  return map_points(V, p.frame, [&](const Eigen::Vector3d& q) { return bend_local(p, q); });
}

}  // namespace cw
