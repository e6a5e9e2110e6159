#include "core/deformers/polyline_deformer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/base/error.h"

namespace cw {

static void validate_polyline(const Eigen::MatrixXd& P, const char* which) {
  const std::string who = std::string("polyline (") + which + ")";
  if (P.rows() < 2 || P.cols() != 3) throw Error(who + ": needs at least 2 points with 3 coordinates");
  if (!P.allFinite()) throw Error(who + ": points contain NaN or infinite coordinates");
  const double scale = std::max(1.0, P.cwiseAbs().maxCoeff());
  for (Eigen::Index j = 0; j + 1 < P.rows(); ++j)
    if ((P.row(j + 1) - P.row(j)).norm() <= 1e-12 * scale)
      throw Error(who + ": segment " + std::to_string(j + 1) + " has zero length");
}

double point_segment_distance(const Eigen::Vector3d& x, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                              double* parameter) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((x - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  if (parameter) *parameter = t;
  return (x - (a + t * ab)).norm();
}

static Eigen::Vector3d perpendicular_to(const Eigen::Vector3d& t, const Eigen::Vector3d& hint) {
  Eigen::Vector3d r = hint - hint.dot(t) * t;
  if (r.norm() < 1e-8) {  // hint parallel to t: use the axis least aligned with t
    Eigen::Index axis;
    t.cwiseAbs().minCoeff(&axis);
    r = Eigen::Vector3d::Unit(axis) - t[axis] * t;
  }
  return r.normalized();
}

std::vector<Eigen::Matrix3d> polyline_frames(const Eigen::MatrixXd& P, const Eigen::Vector3d& first_normal) {
  const Eigen::Index segments = P.rows() - 1;
  std::vector<Eigen::Matrix3d> frames(static_cast<size_t>(std::max<Eigen::Index>(segments, 0)));
  if (segments <= 0) return frames;
  auto tangent = [&](Eigen::Index j) { return Eigen::Vector3d((P.row(j + 1) - P.row(j)).transpose().normalized()); };
  auto midpoint = [&](Eigen::Index j) { return Eigen::Vector3d(0.5 * (P.row(j + 1) + P.row(j)).transpose()); };
  Eigen::Vector3d t = tangent(0), r = perpendicular_to(t, first_normal);
  for (Eigen::Index j = 0; j < segments; ++j) {
    if (j > 0) {
      // Double reflection: reflect across the bisector plane of the two samples, then across the
      // plane that maps the reflected tangent onto the next tangent.
      const Eigen::Vector3d t_next = tangent(j);
      const Eigen::Vector3d v1 = midpoint(j) - midpoint(j - 1);
      const double c1 = v1.squaredNorm();
      Eigen::Vector3d rL = r, tL = t;
      if (c1 > 1e-30) {
        rL = r - (2.0 / c1) * v1.dot(r) * v1;
        tL = t - (2.0 / c1) * v1.dot(t) * v1;
      }
      const Eigen::Vector3d v2 = t_next - tL;
      const double c2 = v2.squaredNorm();
      r = c2 > 1e-30 ? Eigen::Vector3d(rL - (2.0 / c2) * v2.dot(rL) * v2) : rL;
      t = t_next;
      r = perpendicular_to(t, r);  // remove rounding drift
    }
    frames[j].col(0) = t;
    frames[j].col(1) = r;
    frames[j].col(2) = t.cross(r);
  }
  return frames;
}

PolylineBinding bind_polyline(const Eigen::MatrixXd& V, const Eigen::MatrixXd& rest, const PolylineBindOptions& options) {
  validate_polyline(rest, "rest");
  if (!std::isfinite(options.blend) || options.blend < 0) throw Error("polyline: blend must be a non-negative number");
  if (V.rows() > 0 && V.cols() != 3) throw Error("polyline: mesh points must have 3 coordinates");
  if (!V.allFinite()) throw Error("polyline: mesh points contain NaN or infinite coordinates");
  PolylineBinding b;
  b.rest = rest;
  const Eigen::Vector3d t0 = (rest.row(1) - rest.row(0)).transpose().normalized();
  b.rest_first_normal = perpendicular_to(t0, Eigen::Vector3d::UnitY());
  b.rest_frames = polyline_frames(rest, b.rest_first_normal);
  const int segments = static_cast<int>(rest.rows()) - 1;
  double mean_length = 0;
  for (int j = 0; j < segments; ++j) mean_length += (rest.row(j + 1) - rest.row(j)).norm();
  mean_length /= segments;

  const Eigen::Index nv = V.rows();
  b.offsets.assign(static_cast<size_t>(nv) + 1, 0);
  b.closest.resize(static_cast<size_t>(nv));
  std::vector<double> d(static_cast<size_t>(segments));
  for (Eigen::Index v = 0; v < nv; ++v) {
    const Eigen::Vector3d x = V.row(v).transpose();
    int best = 0;
    for (int j = 0; j < segments; ++j) {
      d[j] = point_segment_distance(x, rest.row(j).transpose(), rest.row(j + 1).transpose());
      if (d[j] < d[best]) best = j;
    }
    b.closest[v] = best;
    const double h = options.blend * (mean_length + d[best]);
    const size_t start = b.weight.size();
    double total = 0;
    for (int j = 0; j < segments; ++j) {
      double w;
      if (j == best) {
        w = 1.0;
      } else {
        if (!(h > 0) || d[j] - d[best] >= h) continue;
        const double u = (d[j] - d[best]) / h;
        w = (1 - u * u) * (1 - u * u);
        if (w <= 0) continue;
      }
      b.segment.push_back(j);
      b.weight.push_back(w);
      b.local.push_back(b.rest_frames[j].transpose() * (x - rest.row(j).transpose()));
      total += w;
    }
    for (size_t e = start; e < b.weight.size(); ++e) b.weight[e] /= total;
    b.offsets[v + 1] = static_cast<int>(b.weight.size());
  }
  return b;
}

Eigen::MatrixXd PolylineBinding::deform(const Eigen::MatrixXd& posed) const {
  validate_polyline(posed, "posed");
  if (posed.rows() != rest.rows())
    throw Error("polyline: posed polyline has " + std::to_string(posed.rows()) + " points, rest has " +
                std::to_string(rest.rows()));
  const int segments = static_cast<int>(rest.rows()) - 1;
  const Eigen::Vector3d t0 = (rest.row(1) - rest.row(0)).transpose().normalized();
  const Eigen::Vector3d t0_posed = (posed.row(1) - posed.row(0)).transpose().normalized();
  const Eigen::Vector3d first_normal = Eigen::Quaterniond::FromTwoVectors(t0, t0_posed) * rest_first_normal;
  const std::vector<Eigen::Matrix3d> frames = polyline_frames(posed, first_normal);
  std::vector<double> stretch(static_cast<size_t>(segments));
  for (int j = 0; j < segments; ++j)
    stretch[j] = (posed.row(j + 1) - posed.row(j)).norm() / (rest.row(j + 1) - rest.row(j)).norm();
  const int nv = num_vertices();
  Eigen::MatrixXd out(nv, 3);
  for (int v = 0; v < nv; ++v) {
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int e = offsets[v]; e < offsets[v + 1]; ++e) {
      const int j = segment[e];
      Eigen::Vector3d q = local[e];
      q.x() *= stretch[j];
      x += weight[e] * (posed.row(j).transpose() + frames[j] * q);
    }
    out.row(v) = x.transpose();
  }
  return out;
}

}  // namespace cw
