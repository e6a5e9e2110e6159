#include "assets/generator/implicit_field.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cw::assets {

double smooth_min(double a, double b, double k) {
  if (k <= 0) return std::min(a, b);
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

double Ellipsoid::distance(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = rotation.transpose() * (p - center);
  const double k0 = q.cwiseQuotient(radii).norm();
  const double k1 = q.cwiseQuotient(radii.cwiseProduct(radii)).norm();
  if (k1 < 1e-12) return -radii.minCoeff();  // the centre: deepest point
  return k0 * (k0 - 1.0) / k1;
}

double TaperedCapsule::distance(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm() - (radius_a + t * (radius_b - radius_a));
}

void ImplicitField::add(const Ellipsoid& e, double blend) {
  terms_.push_back({true, static_cast<int>(ellipsoids_.size()), blend});
  ellipsoids_.push_back(e);
}

void ImplicitField::add(const TaperedCapsule& c, double blend) {
  terms_.push_back({false, static_cast<int>(capsules_.size()), blend});
  capsules_.push_back(c);
}

double ImplicitField::value(const Eigen::Vector3d& p) const {
  double d = std::numeric_limits<double>::infinity();
  for (const Term& t : terms_) {
    const double di = t.is_ellipsoid ? ellipsoids_[t.index].distance(p) : capsules_[t.index].distance(p);
    d = std::isinf(d) ? di : smooth_min(d, di, t.blend);
  }
  return d - offset_;
}

Eigen::Vector3d ImplicitField::gradient(const Eigen::Vector3d& p, double h) const {
  Eigen::Vector3d g;
  for (int c = 0; c < 3; ++c) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e[c] = h;
    g[c] = (value(p + e) - value(p - e)) / (2 * h);
  }
  return g;
}

Eigen::Vector3d ImplicitField::project(Eigen::Vector3d p, int steps, double tol) const {
  for (int s = 0; s < steps; ++s) {
    const double f = value(p);
    if (std::abs(f) < tol) break;
    const Eigen::Vector3d g = gradient(p);
    const double g2 = g.squaredNorm();
    if (g2 < 1e-12) break;  // flat spot (a blend saddle): leave the point where it is
    p -= (f / g2) * g;
  }
  return p;
}

}  // namespace cw::assets
