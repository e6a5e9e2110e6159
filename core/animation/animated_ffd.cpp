#include "core/animation/animated_ffd.h"

#include <cmath>

#include "core/base/error.h"

namespace cw {

Eigen::Matrix3d rotation_from_euler_degrees(const Eigen::Vector3d& degrees) {
  const Eigen::Vector3d r = degrees * (M_PI / 180.0);
  return (Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

static void check_vector_track(const KeyframeTrack& track) {
  track.validate();
  if (track.rows() != 1 || track.cols() != 3)
    throw Error(track.source(), "track '" + track.name() + "' must hold [x, y, z] values");
}

void RigidPath::validate() const {
  check_vector_track(translation);
  if (!rotation.empty()) check_vector_track(rotation);
}

Eigen::Affine3d RigidPath::at(double t, bool loop) const {
  validate();
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  T.translate(Eigen::Vector3d(translation.evaluate(t, loop).row(0).transpose()));
  if (!rotation.empty()) T.rotate(rotation_from_euler_degrees(rotation.evaluate(t, loop).row(0).transpose()));
  return T;
}

// ---- lattice tool ----

LatticeTool::LatticeTool(const Eigen::Vector3d& size, int l, int m, int n) {
  if (!size.allFinite() || (size.array() <= 0).any()) throw Error("lattice tool size must be positive");
  if (l < 1 || m < 1 || n < 1 || l > 16 || m > 16 || n > 16)
    throw Error("lattice tool degrees must be between 1 and 16, got " + std::to_string(l) + "x" +
                std::to_string(m) + "x" + std::to_string(n));
  size_ = size;
  degrees_ = Eigen::Vector3i(l, m, n);
  displacement_ = Eigen::MatrixXd::Zero(num_points(), 3);
}

bool LatticeTool::is_boundary(int i, int j, int k) const {
  return i == 0 || j == 0 || k == 0 || i == degrees_(0) || j == degrees_(1) || k == degrees_(2);
}

Eigen::MatrixXd LatticeTool::rest_points() const {
  Eigen::MatrixXd P(num_points(), 3);
  for (int k = 0; k <= degrees_(2); ++k)
    for (int j = 0; j <= degrees_(1); ++j)
      for (int i = 0; i <= degrees_(0); ++i) {
        const Eigen::Vector3d s(double(i) / degrees_(0), double(j) / degrees_(1), double(k) / degrees_(2));
        P.row(index(i, j, k)) = (s.cwiseProduct(size_) - 0.5 * size_).transpose();
      }
  return P;
}

void LatticeTool::set_displacement(int i, int j, int k, const Eigen::Vector3d& d) {
  if (i < 0 || j < 0 || k < 0 || i > degrees_(0) || j > degrees_(1) || k > degrees_(2))
    throw Error("lattice tool point (" + std::to_string(i) + "," + std::to_string(j) + "," + std::to_string(k) +
                ") is out of range");
  if (!d.allFinite()) throw Error("lattice tool displacement is NaN or infinite");
  if (is_boundary(i, j, k) && d.squaredNorm() > 0)
    throw Error("lattice tool point (" + std::to_string(i) + "," + std::to_string(j) + "," + std::to_string(k) +
                ") is on the boundary and must not move (the tool's effect has to vanish at its border)");
  displacement_.row(index(i, j, k)) = d.transpose();
}

void LatticeTool::set_deformed_points(const Eigen::MatrixXd& deformed, const std::string& context) {
  if (deformed.rows() != num_points() || deformed.cols() != 3)
    throw Error(context, "lattice tool has " + std::to_string(num_points()) + " points but " +
                             std::to_string(deformed.rows()) + " deformed points were given");
  const Eigen::MatrixXd rest = rest_points();
  const double tolerance = 1e-9 * size_.norm();
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(num_points(), 3);
  for (int k = 0; k <= degrees_(2); ++k)
    for (int j = 0; j <= degrees_(1); ++j)
      for (int i = 0; i <= degrees_(0); ++i) {
        const int p = index(i, j, k);
        if (!deformed.row(p).allFinite()) throw Error(context, "lattice point " + std::to_string(p) + " is NaN");
        const Eigen::RowVector3d delta = deformed.row(p) - rest.row(p);
        if (is_boundary(i, j, k)) {
          if (delta.norm() > tolerance)
            throw Error(context, "lattice point " + std::to_string(p) +
                                     " is on the tool's boundary and must stay at its rest position");
        } else {
          d.row(p) = delta;
        }
      }
  displacement_ = d;
}

Eigen::Vector3d LatticeTool::normalised(const Eigen::Vector3d& local) const {
  return (local + 0.5 * size_).cwiseQuotient(size_);
}

bool LatticeTool::contains(const Eigen::Vector3d& local) const {
  const Eigen::Vector3d s = normalised(local);
  return (s.array() >= 0).all() && (s.array() <= 1).all();
}

// Bernstein basis B_i^n(s), i = 0..n.
static void bernstein(int n, double s, double* out) {
  // De Casteljau-style build-up: stable, no binomials.
  out[0] = 1;
  for (int d = 1; d <= n; ++d) {
    out[d] = s * out[d - 1];
    for (int i = d - 1; i >= 1; --i) out[i] = (1 - s) * out[i] + s * out[i - 1];
    out[0] *= (1 - s);
  }
}

Eigen::Vector3d LatticeTool::displacement_at(const Eigen::Vector3d& local) const {
  const Eigen::Vector3d s = normalised(local);
  if (!((s.array() > 0).all() && (s.array() < 1).all())) return Eigen::Vector3d::Zero();
  double bu[17], bv[17], bw[17];
  bernstein(degrees_(0), s(0), bu);
  bernstein(degrees_(1), s(1), bv);
  bernstein(degrees_(2), s(2), bw);
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  // Boundary displacements are zero, so only interior points contribute.
  for (int k = 1; k < degrees_(2); ++k)
    for (int j = 1; j < degrees_(1); ++j)
      for (int i = 1; i < degrees_(0); ++i)
        d += (bu[i] * bv[j] * bw[k]) * displacement_.row(index(i, j, k)).transpose();
  return d;
}

Eigen::MatrixXd LatticeTool::apply(const Eigen::MatrixXd& V, const Eigen::Affine3d& pose) const {
  const Eigen::Affine3d to_local = pose.inverse(Eigen::Isometry);
  Eigen::MatrixXd out = V;
  for (Eigen::Index r = 0; r < V.rows(); ++r) {
    const Eigen::Vector3d local = to_local * Eigen::Vector3d(V.row(r).transpose());
    const Eigen::Vector3d s = normalised(local);
    if (!((s.array() > 0).all() && (s.array() < 1).all())) continue;  // untouched exactly
    out.row(r) += (pose.linear() * displacement_at(local)).transpose();
  }
  return out;
}

// ---- the three cases ----

Eigen::MatrixXd ControlPointAnimation::at(double t, bool loop) const {
  const Eigen::MatrixXd posed = pose.evaluate(t, loop);
  const Eigen::MatrixXd C = to_controls ? to_controls(posed) : posed;
  if (C.rows() != W.cols())
    throw Error(pose.source(), "track '" + pose.name() + "' has " + std::to_string(C.rows()) +
                                   " control points but the binding has " + std::to_string(W.cols()));
  return W.apply(C);
}

Eigen::MatrixXd transform_points(const Eigen::MatrixXd& V, const Eigen::Affine3d& T) {
  Eigen::MatrixXd out = V * T.linear().transpose();
  out.rowwise() += T.translation().transpose();
  return out;
}

Eigen::MatrixXd ObjectThroughSpaceAnimation::at(double t, bool loop) const {
  const Eigen::MatrixXd moved = transform_points(V, path.at(t, loop));
  return space ? space(moved) : moved;
}

std::vector<Eigen::MatrixXd> sample_frames(const std::function<Eigen::MatrixXd(double)>& at,
                                           const std::vector<double>& times) {
  std::vector<Eigen::MatrixXd> frames;
  frames.reserve(times.size());
  for (double t : times) frames.push_back(at(t));
  return frames;
}

}  // namespace cw
