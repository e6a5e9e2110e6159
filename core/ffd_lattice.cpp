#include "core/ffd_lattice.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <thread>

#include "core/error.h"
#include "core/mesh.h"

namespace cw {

namespace {

constexpr double kMaxPoints = 1e6;
constexpr double kMaxWeightEntries = 268435456.0;  // 2^28 (2 GiB of doubles)

template <class Fn>
void parallel_rows(Eigen::Index count, int threads, const Fn& fn) {
  int n = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (count < 4096) n = 1;
  if (n == 1) {
    fn(Eigen::Index(0), count);
    return;
  }
  std::vector<std::thread> pool;
  const Eigen::Index chunk = (count + n - 1) / n;
  for (int t = 0; t < n; ++t) {
    const Eigen::Index begin = t * chunk, end = std::min(count, begin + chunk);
    if (begin < end) pool.emplace_back([&fn, begin, end] { fn(begin, end); });
  }
  for (auto& th : pool) th.join();
}

// Bernstein lattices use every point for every vertex, so the per-frame sum
//   x(v) = sum_i Bu_i(v) sum_j Bv_j(v) sum_k Bw_k(v) P_ijk
// is evaluated for a block of vertices at a time with the point broadcast: plain loops over v that
// the compiler vectorises (AVX2 clone when the CPU has it).
__attribute__((always_inline)) inline void bernstein_rows(const double* B, Eigen::Index nv, const std::array<int, 3>& d,
                                                          const double* P, Eigen::Index v0, Eigen::Index v1, double* out) {
  constexpr int kBlock = 256;
  alignas(64) double Z[3][kBlock], Y[3][kBlock], X[3][kBlock];
  const double* Bw0 = B + static_cast<Eigen::Index>(d[0] + d[1]) * nv;
  for (Eigen::Index b0 = v0; b0 < v1; b0 += kBlock) {
    const int n = static_cast<int>(std::min<Eigen::Index>(kBlock, v1 - b0));
    for (int c = 0; c < 3; ++c) std::fill(X[c], X[c] + n, 0.0);
    for (int i = 0; i < d[0]; ++i) {
      for (int c = 0; c < 3; ++c) std::fill(Y[c], Y[c] + n, 0.0);
      for (int j = 0; j < d[1]; ++j) {
        for (int c = 0; c < 3; ++c) std::fill(Z[c], Z[c] + n, 0.0);
        const double* p = P + 3 * (static_cast<Eigen::Index>(i * d[1] + j) * d[2]);
        for (int k = 0; k < d[2]; ++k, p += 3) {
          const double* bw = Bw0 + k * nv + b0;
          const double px = p[0], py = p[1], pz = p[2];
          for (int v = 0; v < n; ++v) {
            Z[0][v] += bw[v] * px;
            Z[1][v] += bw[v] * py;
            Z[2][v] += bw[v] * pz;
          }
        }
        const double* bv = B + (d[0] + j) * nv + b0;
        for (int v = 0; v < n; ++v) {
          Y[0][v] += bv[v] * Z[0][v];
          Y[1][v] += bv[v] * Z[1][v];
          Y[2][v] += bv[v] * Z[2][v];
        }
      }
      const double* bu = B + i * nv + b0;
      for (int v = 0; v < n; ++v) {
        X[0][v] += bu[v] * Y[0][v];
        X[1][v] += bu[v] * Y[1][v];
        X[2][v] += bu[v] * Y[2][v];
      }
    }
    for (int c = 0; c < 3; ++c) std::copy(X[c], X[c] + n, out + c * nv + b0);
  }
}

__attribute__((target("avx2,fma"))) void bernstein_rows_avx2(const double* B, Eigen::Index nv, const std::array<int, 3>& d,
                                                            const double* P, Eigen::Index v0, Eigen::Index v1, double* out) {
  bernstein_rows(B, nv, d, P, v0, v1, out);
}

void bernstein_rows_default(const double* B, Eigen::Index nv, const std::array<int, 3>& d, const double* P,
                            Eigen::Index v0, Eigen::Index v1, double* out) {
  bernstein_rows(B, nv, d, P, v0, v1, out);
}

bool cpu_has_avx2_fma() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}

}  // namespace

LatticeInterpolation parse_lattice_interpolation(const std::string& name) {
  if (name == "trilinear") return LatticeInterpolation::Trilinear;
  if (name == "bernstein") return LatticeInterpolation::Bernstein;
  if (name == "bspline") return LatticeInterpolation::BSpline;
  throw Error("unknown lattice interpolation '" + name + "' (expected trilinear, bernstein or bspline)");
}

std::string lattice_interpolation_name(LatticeInterpolation i) {
  return i == LatticeInterpolation::Trilinear ? "trilinear" : i == LatticeInterpolation::Bernstein ? "bernstein" : "bspline";
}

void Lattice::validate() const {
  for (int a = 0; a < 3; ++a)
    if (dims[a] < 2)
      throw Error("lattice: dims must be at least 2 along every axis, got " + std::to_string(dims[0]) + " x " +
                  std::to_string(dims[1]) + " x " + std::to_string(dims[2]));
  if (static_cast<double>(dims[0]) * dims[1] * dims[2] > kMaxPoints)
    throw Error("lattice: " + std::to_string(dims[0]) + " x " + std::to_string(dims[1]) + " x " +
                std::to_string(dims[2]) + " is more than 1e6 points");
  if (!origin.allFinite() || !size.allFinite() || !rotation.allFinite())
    throw Error("lattice: origin, size or orientation is NaN or infinite");
  if (size.minCoeff() <= 0) throw Error("lattice: size must be positive along every axis");
  if ((rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      rotation.determinant() < 0)
    throw Error("lattice: orientation is not a rotation");
}

Eigen::Vector3d Lattice::local(const Eigen::Vector3d& x) const {
  return (rotation.transpose() * (x - origin)).cwiseQuotient(size);
}

Eigen::MatrixXd Lattice::rest_points() const {
  validate();
  Eigen::MatrixXd P(num_points(), 3);
  for (int i = 0; i < dims[0]; ++i)
    for (int j = 0; j < dims[1]; ++j)
      for (int k = 0; k < dims[2]; ++k) {
        const Eigen::Vector3d st(double(i) / (dims[0] - 1), double(j) / (dims[1] - 1), double(k) / (dims[2] - 1));
        P.row(index(i, j, k)) = (origin + rotation * st.cwiseProduct(size)).transpose();
      }
  return P;
}

Lattice fit_lattice(const Eigen::MatrixXd& V, std::array<int, 3> dims, LatticeInterpolation interpolation,
                    double margin) {
  if (V.rows() == 0) throw Error("lattice: cannot fit a lattice to an empty point set");
  if (!V.allFinite()) throw Error("lattice: points contain NaN or infinite coordinates");
  if (!std::isfinite(margin) || margin < 0) throw Error("lattice: margin must be a non-negative number");
  const Eigen::Vector3d lo = bbox_min(V), hi = bbox_max(V);
  const double diagonal = (hi - lo).norm();
  const double pad = margin * diagonal;
  Lattice L;
  L.dims = dims;
  L.interpolation = interpolation;
  L.origin = lo.array() - pad;
  L.size = (hi - lo).array() + 2 * pad;
  // Flat directions (a planar mesh with no margin, a single point) still need a positive size.
  const double thickness = 1e-3 * std::max({1.0, diagonal, lo.cwiseAbs().maxCoeff()});
  for (int a = 0; a < 3; ++a)
    if (L.size[a] < thickness) {
      L.origin[a] -= 0.5 * (thickness - L.size[a]);
      L.size[a] = thickness;
    }
  L.validate();
  return L;
}

int lattice_basis_span(LatticeInterpolation interpolation, int count) {
  switch (interpolation) {
    case LatticeInterpolation::Trilinear: return 2;
    case LatticeInterpolation::Bernstein: return count;
    case LatticeInterpolation::BSpline: return std::min(4, count);
  }
  return 2;
}

void lattice_basis(LatticeInterpolation interpolation, int count, double t, int& first, double* w) {
  t = std::clamp(t, 0.0, 1.0);
  if (interpolation == LatticeInterpolation::Bernstein) {
    // Degree count-1 Bernstein basis by the de Casteljau-style recurrence (stable for high degree).
    first = 0;
    w[0] = 1.0;
    for (int r = 1; r < count; ++r) {
      w[r] = t * w[r - 1];
      for (int i = r - 1; i > 0; --i) w[i] = (1 - t) * w[i] + t * w[i - 1];
      w[0] *= (1 - t);
    }
    return;
  }
  const double s = t * (count - 1);
  const int cell = std::min(static_cast<int>(s), count - 2);
  const double f = s - cell;
  if (interpolation == LatticeInterpolation::Trilinear) {
    first = cell;
    w[0] = 1 - f;
    w[1] = f;
    return;
  }
  // Uniform cubic B-spline on span `cell`: control points cell-1 .. cell+2.
  const double f2 = f * f, f3 = f2 * f;
  const double b[4] = {(1 - f) * (1 - f) * (1 - f) / 6.0, (3 * f3 - 6 * f2 + 4) / 6.0,
                       (-3 * f3 + 3 * f2 + 3 * f + 1) / 6.0, f3 / 6.0};
  const int span = std::min(4, count);
  first = std::clamp(cell - 1, 0, count - span);
  std::fill(w, w + span, 0.0);
  auto add = [&](int index, double value) { w[index - first] += value; };
  for (int c = 0; c < 4; ++c) {
    const int index = cell - 1 + c;
    if (index < 0) {  // phantom P_-1 = 2 P_0 - P_1
      add(0, 2 * b[c]);
      add(1, -b[c]);
    } else if (index >= count) {  // phantom P_count = 2 P_last - P_last-1
      add(count - 1, 2 * b[c]);
      add(count - 2, -b[c]);
    } else {
      add(index, b[c]);
    }
  }
}

LatticeBinding bind_lattice(const Eigen::MatrixXd& V, const Lattice& lattice, const LatticeBindOptions& options) {
  lattice.validate();
  if (V.rows() > 0 && V.cols() != 3) throw Error("lattice: points must have 3 coordinates");
  if (!V.allFinite()) throw Error("lattice: points contain NaN or infinite coordinates");
  LatticeBinding b;
  b.lattice = lattice;
  const Eigen::Index nv = V.rows();
  const int np = lattice.num_points();
  for (int a = 0; a < 3; ++a) b.span[a] = lattice_basis_span(lattice.interpolation, lattice.dims[a]);
  const int per_row = b.span[0] * b.span[1] * b.span[2];
  const bool dense = lattice.interpolation == LatticeInterpolation::Bernstein;
  if (options.build_weight_matrix) {
    const double entries = static_cast<double>(nv) * (dense ? np + 4 : per_row);
    if (entries > kMaxWeightEntries)
      throw Error("lattice: the weight matrix would have " + std::to_string(static_cast<long long>(entries)) +
                  " entries (limit 2^28); use fewer lattice points");
  }
  const int stride = b.span[0] + b.span[1] + b.span[2];
  b.first.assign(static_cast<size_t>(nv) * 3, -1);
  b.basis.assign(static_cast<size_t>(nv) * stride, 0.0);
  const double tol = 1e-12;
  std::vector<char> is_out(static_cast<size_t>(nv), 0);
  parallel_rows(nv, options.threads, [&](Eigen::Index begin, Eigen::Index end) {
    for (Eigen::Index v = begin; v < end; ++v) {
      const Eigen::Vector3d st = lattice.local(V.row(v).transpose());
      if ((st.array() < -tol).any() || (st.array() > 1 + tol).any()) {
        is_out[v] = 1;
        continue;
      }
      double* w = &b.basis[static_cast<size_t>(v) * stride];
      for (int a = 0; a < 3; ++a) {
        lattice_basis(lattice.interpolation, lattice.dims[a], st[a], b.first[3 * v + a], w);
        w += b.span[a];
      }
    }
  });
  for (Eigen::Index v = 0; v < nv; ++v)
    if (is_out[v]) b.outside.push_back(static_cast<int>(v));
  if (lattice.interpolation == LatticeInterpolation::Bernstein) {
    b.basis_by_function.resize(static_cast<size_t>(nv) * stride);
    parallel_rows(nv, options.threads, [&](Eigen::Index begin, Eigen::Index end) {
      for (int f = 0; f < stride; ++f)
        for (Eigen::Index v = begin; v < end; ++v)
          b.basis_by_function[static_cast<size_t>(f) * nv + v] = b.basis[static_cast<size_t>(v) * stride + f];
    });
  }
  b.outside_rest.resize(static_cast<Eigen::Index>(b.outside.size()), 3);
  for (size_t o = 0; o < b.outside.size(); ++o) b.outside_rest.row(o) = V.row(b.outside[o]);
  if (!options.build_weight_matrix) return b;

  const std::array<int, 3>& d = lattice.dims;
  if (dense) {
    // Bernstein rows are full: fill column by column as products of per-axis basis columns.
    Eigen::MatrixXd Bu(nv, d[0]), Bv(nv, d[1]), Bw(nv, d[2]);
    for (Eigen::Index v = 0; v < nv; ++v) {
      const double* w = &b.basis[static_cast<size_t>(v) * stride];
      for (int i = 0; i < d[0]; ++i) Bu(v, i) = w[i];
      for (int j = 0; j < d[1]; ++j) Bv(v, j) = w[d[0] + j];
      for (int k = 0; k < d[2]; ++k) Bw(v, k) = w[d[0] + d[1] + k];
    }
    Eigen::MatrixXd W(nv, np + 4);
    parallel_rows(nv, options.threads, [&](Eigen::Index begin, Eigen::Index end) {
      const Eigen::Index len = end - begin;
      Eigen::VectorXd uv(len);
      for (int i = 0; i < d[0]; ++i)
        for (int j = 0; j < d[1]; ++j) {
          uv = Bu.col(i).segment(begin, len).cwiseProduct(Bv.col(j).segment(begin, len));
          for (int k = 0; k < d[2]; ++k)
            W.col(lattice.index(i, j, k)).segment(begin, len) = uv.cwiseProduct(Bw.col(k).segment(begin, len));
        }
    });
    W.rightCols(4).setZero();
    for (size_t o = 0; o < b.outside.size(); ++o) {
      const int v = b.outside[o];
      W.block(v, np, 1, 3) = V.row(v);
      W(v, np + 3) = 1.0;
    }
    b.W = WeightMatrix::from_dense(std::move(W));
    return b;
  }
  // Sparse: build the compressed row storage directly (row sizes are known).
  SparseRowMatrix W(nv, np + 4);
  std::vector<int> row_size(static_cast<size_t>(nv));
  Eigen::Index nnz = 0;
  for (Eigen::Index v = 0; v < nv; ++v) nnz += row_size[v] = is_out[v] ? 4 : per_row;
  W.resizeNonZeros(nnz);
  auto* outer = W.outerIndexPtr();
  outer[0] = 0;
  for (Eigen::Index v = 0; v < nv; ++v) outer[v + 1] = outer[v] + row_size[v];
  auto* inner = W.innerIndexPtr();
  double* value = W.valuePtr();
  parallel_rows(nv, options.threads, [&](Eigen::Index begin, Eigen::Index end) {
    for (Eigen::Index v = begin; v < end; ++v) {
      auto at = outer[v];
      if (is_out[v]) {
        for (int c = 0; c < 3; ++c) {
          inner[at] = np + c;
          value[at++] = V(v, c);
        }
        inner[at] = np + 3;
        value[at] = 1.0;
        continue;
      }
      const int* f = &b.first[3 * v];
      const double* bu = &b.basis[static_cast<size_t>(v) * stride];
      const double* bv = bu + b.span[0];
      const double* bw = bv + b.span[1];
      for (int i = 0; i < b.span[0]; ++i)
        for (int j = 0; j < b.span[1]; ++j) {
          const double wij = bu[i] * bv[j];
          for (int k = 0; k < b.span[2]; ++k) {
            inner[at] = lattice.index(f[0] + i, f[1] + j, f[2] + k);
            value[at++] = wij * bw[k];
          }
        }
    }
  });
  b.W = WeightMatrix::from_sparse(std::move(W));
  return b;
}

Eigen::MatrixXd LatticeBinding::controls(const Eigen::MatrixXd& P) const {
  const int np = lattice.num_points();
  if (P.rows() != np || P.cols() != 3)
    throw Error("lattice: expected " + std::to_string(np) + " posed points (x, y, z), got " +
                std::to_string(P.rows()));
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(np + 4, 3);
  C.topRows(np) = P;
  C.block(np, 0, 3, 3).setIdentity();
  return C;
}

Eigen::MatrixXd LatticeBinding::deform(const Eigen::MatrixXd& P) const {
  Eigen::MatrixXd out;
  deform(P, out);
  return out;
}

void LatticeBinding::deform(const Eigen::MatrixXd& P, Eigen::MatrixXd& out) const {
  const int np = lattice.num_points();
  if (P.rows() != np || P.cols() != 3)
    throw Error("lattice: expected " + std::to_string(np) + " posed points (x, y, z), got " +
                std::to_string(P.rows()));
  if (!P.allFinite()) throw Error("lattice: posed points contain NaN or infinite coordinates");
  // Row-major copy so the innermost loop (k) reads contiguous points.
  const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> Pr = P;
  const Eigen::Index nv = num_vertices();
  out.resize(nv, 3);
  const int stride = span[0] + span[1] + span[2];
  const int d1 = lattice.dims[1], d2 = lattice.dims[2];
  if (!basis_by_function.empty()) {
    const bool avx2 = cpu_has_avx2_fma();
    parallel_rows(nv, 0, [&](Eigen::Index begin, Eigen::Index end) {
      (avx2 ? bernstein_rows_avx2 : bernstein_rows_default)(basis_by_function.data(), nv, lattice.dims, Pr.data(),
                                                            begin, end, out.data());
    });
    for (size_t o = 0; o < outside.size(); ++o) out.row(outside[o]) = outside_rest.row(o);
    return;
  }
  parallel_rows(nv, 0, [&](Eigen::Index begin, Eigen::Index end) {
    for (Eigen::Index v = begin; v < end; ++v) {
      const int* f = &first[3 * v];
      if (f[0] < 0) continue;
      const double* bu = &basis[static_cast<size_t>(v) * stride];
      const double* bv = bu + span[0];
      const double* bw = bv + span[1];
      double x = 0, y = 0, z = 0;
      for (int i = 0; i < span[0]; ++i) {
        double xi = 0, yi = 0, zi = 0;
        for (int j = 0; j < span[1]; ++j) {
          const double* p = Pr.data() + 3 * (static_cast<Eigen::Index>((f[0] + i) * d1 + f[1] + j) * d2 + f[2]);
          double xj = 0, yj = 0, zj = 0;
          for (int k = 0; k < span[2]; ++k, p += 3) {
            xj += bw[k] * p[0];
            yj += bw[k] * p[1];
            zj += bw[k] * p[2];
          }
          xi += bv[j] * xj;
          yi += bv[j] * yj;
          zi += bv[j] * zj;
        }
        x += bu[i] * xi;
        y += bu[i] * yi;
        z += bu[i] * zi;
      }
      out(v, 0) = x;
      out(v, 1) = y;
      out(v, 2) = z;
    }
  });
  for (size_t o = 0; o < outside.size(); ++o) out.row(outside[o]) = outside_rest.row(o);
}

}  // namespace cw
