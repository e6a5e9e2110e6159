#pragma once
// Blended implicit primitives: an approximate signed distance field f(p) (< 0 inside, > 0 outside)
// built as the smooth union of ellipsoids and tapered capsules.
//   smooth_min: polynomial soft-min of two distances with blend radius k (Quilez, "smooth minimum"),
//     min(a,b) - h^2 k / 4 with h = max(k - |a-b|, 0) / k; k = 0 gives the hard union.
//   ellipsoid: first-order distance estimate k0 (k0 - 1) / k1, k0 = |q / r|, k1 = |q / r^2|
//     in the ellipsoid's local frame (exact on the surface, a good estimate nearby).
//   tapered capsule: distance to segment a-b minus a radius interpolated along the segment.
// Used by the asset generator to model the creature and, offset by a margin, its cage.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace cw::assets {

double smooth_min(double a, double b, double k);

struct Ellipsoid {
  Eigen::Vector3d center;
  Eigen::Vector3d radii;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // columns: local axes in world space
  double distance(const Eigen::Vector3d& p) const;
};

struct TaperedCapsule {
  Eigen::Vector3d a, b;
  double radius_a, radius_b;
  double distance(const Eigen::Vector3d& p) const;
};

// The field is the left-to-right smooth union of its primitives; each primitive carries the blend
// radius used to merge it into everything added before it.
class ImplicitField {
 public:
  void add(const Ellipsoid& e, double blend);
  void add(const TaperedCapsule& c, double blend);
  // Uniform offset: value(p) = field(p) - offset (offset > 0 inflates the surface).
  void set_offset(double offset) { offset_ = offset; }
  double offset() const { return offset_; }

  double value(const Eigen::Vector3d& p) const;
  // Central-difference gradient with step h.
  Eigen::Vector3d gradient(const Eigen::Vector3d& p, double h = 1e-4) const;
  // Newton steps p -= f grad / |grad|^2 towards the zero set; stops early when |f| < tol.
  Eigen::Vector3d project(Eigen::Vector3d p, int steps = 3, double tol = 1e-7) const;

 private:
  struct Term {
    bool is_ellipsoid;
    int index;
    double blend;
  };
  std::vector<Ellipsoid> ellipsoids_;
  std::vector<TaperedCapsule> capsules_;
  std::vector<Term> terms_;
  double offset_ = 0.0;
};

}  // namespace cw::assets
