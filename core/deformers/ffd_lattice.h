#pragma once
// Free-form deformation with a 3D lattice of l x m x n points (Sederberg & Parry 1986).
// A point x has lattice coordinates (s, t, u) in [0,1]^3: q = R^T (x - origin), s = q.x / size.x, ...
// and deforms to  x' = sum_ijk  B_i(s) B_j(t) B_k(u) P_ijk  with per-axis basis B:
//   trilinear: piecewise linear hat functions over the l-1 cells of the axis;
//   bernstein: Bernstein polynomials of degree l-1 over the whole axis (Sederberg-Parry);
//   bspline:   uniform cubic B-splines over the l-1 spans, with phantom end points P_-1 = 2P_0 - P_1,
//              P_l = 2P_{l-1} - P_{l-2} folded into the weights (so the lattice interpolates its
//              boundary and the rest lattice is the identity).
// All three reproduce affine maps of the points, so the rest lattice maps every point to itself.
// Lattice point index: (i * m + j) * n + k. The lattice either fits the bounds of the points with a
// small margin (fit_lattice) or is placed freely (origin, rotation, size).
// Points outside the lattice stay put: their W rows hold (x, y, z, 1) on four extra columns after the
// lattice points, and controls() appends the matching identity rows, so deformed = W * controls(P)
// is one pure linear map (same as the GPU path).
// Errors (cw::Error): dims below 2, more than 1e6 points, a weight matrix over ~2^28 entries,
// non-positive size, NaN/Inf, wrong posed point count.
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "core/weights/weight_matrix.h"

namespace cw {

enum class LatticeInterpolation { Trilinear, Bernstein, BSpline };
LatticeInterpolation parse_lattice_interpolation(const std::string& name);  // trilinear|bernstein|bspline
std::string lattice_interpolation_name(LatticeInterpolation interpolation);

struct Lattice {
  std::array<int, 3> dims{2, 2, 2};
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // columns: lattice axes in world space
  Eigen::Vector3d size = Eigen::Vector3d::Ones();
  LatticeInterpolation interpolation = LatticeInterpolation::Trilinear;

  int num_points() const { return dims[0] * dims[1] * dims[2]; }
  int index(int i, int j, int k) const { return (i * dims[1] + j) * dims[2] + k; }
  // Lattice coordinates (s, t, u) of a world point (inside when all in [0,1]).
  Eigen::Vector3d local(const Eigen::Vector3d& x) const;
  Eigen::MatrixXd rest_points() const;  // num_points x 3
  void validate() const;
};

// Axis-aligned lattice around the bounds of V, each side grown by margin * (bounding-box diagonal)
// (flat directions still get a positive size).
Lattice fit_lattice(const Eigen::MatrixXd& V, std::array<int, 3> dims, LatticeInterpolation interpolation,
                    double margin = 0.01);

// Per-axis basis values at parameter t in [0,1] for an axis with `count` points: writes `span`
// values for indices first .. first+span-1.
int lattice_basis_span(LatticeInterpolation interpolation, int count);
void lattice_basis(LatticeInterpolation interpolation, int count, double t, int& first, double* values);

struct LatticeBindOptions {
  bool build_weight_matrix = true;  // false: only the factored form (deform() still works)
  int threads = 0;                  // 0 = all hardware threads
};

struct LatticeBinding {
  Lattice lattice;
  std::array<int, 3> span{};        // basis functions per axis that can be non-zero at a point
  std::vector<int> first;           // #V x 3: first basis index per axis (-1 = outside)
  // Trilinear / B-spline: #V x (span0 + span1 + span2) values, vertex-major (empty for Bernstein).
  std::vector<double> basis;
  // Bernstein only (empty otherwise): #V x (l + m + n), column f = basis function f (u functions,
  // then v, then w) over all vertices, zero for outside points. Basis-major so that the W fill and the
  // per-frame sum run over many vertices at once (SIMD).
  Eigen::MatrixXd basis_by_function;
  Eigen::MatrixXd outside_rest;     // rest positions of outside points, in `outside` order
  std::vector<int> outside;         // indices of points outside the lattice
  WeightMatrix W;                   // #V x (num_points + 4); dense for Bernstein, sparse otherwise

  int num_vertices() const { return static_cast<int>(first.size() / 3); }
  // [P; I3; 0] for deformed = W * controls(P).
  Eigen::MatrixXd controls(const Eigen::MatrixXd& posed_points) const;
  // Same result as W * controls(P), evaluated from the tensor-product factors (fast per frame).
  Eigen::MatrixXd deform(const Eigen::MatrixXd& posed_points) const;
  void deform(const Eigen::MatrixXd& posed_points, Eigen::MatrixXd& out) const;
};

LatticeBinding bind_lattice(const Eigen::MatrixXd& V, const Lattice& lattice, const LatticeBindOptions& options = {});

}  // namespace cw
