#include "core/deformers/ffd_lattice.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <thread>

#include "core/base/error.h"
#include "core/weights/huge_pages.h"
#include "core/geometry/mesh.h"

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
// (3 (lmn + lm + l) multiply-adds per vertex instead of 3 lmn plus a #V x lmn matrix read) runs on
// L vertices at a time: the partial sums of one vertex vector stay in registers and each lattice
// point is broadcast against them. B is column-major #V x (l + m + n), leading dimension ld.
template <int L>
struct DoubleLanes {
  typedef double D __attribute__((vector_size(8 * L)));
};

template <int L>
__attribute__((always_inline)) inline void bernstein_sum(const double* B, Eigen::Index ld, const std::array<int, 3>& d,
                                                         const double* P, Eigen::Index v0, Eigen::Index v1, double* out) {
  typedef typename DoubleLanes<L>::D D;
  const double* Bu = B;
  const double* Bv = B + static_cast<Eigen::Index>(d[0]) * ld;
  const double* Bw = B + static_cast<Eigen::Index>(d[0] + d[1]) * ld;
  Eigen::Index v = v0;
  for (; v + L <= v1; v += L) {
    D X0 = {}, X1 = {}, X2 = {};
    const double* p = P;
    for (int i = 0; i < d[0]; ++i) {
      D Y0 = {}, Y1 = {}, Y2 = {};
      for (int j = 0; j < d[1]; ++j) {
        D Z0 = {}, Z1 = {}, Z2 = {};
        for (int k = 0; k < d[2]; ++k, p += 3) {
          D w;
          std::memcpy(&w, Bw + k * ld + v, sizeof(D));
          Z0 += w * p[0];
          Z1 += w * p[1];
          Z2 += w * p[2];
        }
        D bv;
        std::memcpy(&bv, Bv + j * ld + v, sizeof(D));
        Y0 += bv * Z0;
        Y1 += bv * Z1;
        Y2 += bv * Z2;
      }
      D bu;
      std::memcpy(&bu, Bu + i * ld + v, sizeof(D));
      X0 += bu * Y0;
      X1 += bu * Y1;
      X2 += bu * Y2;
    }
    std::memcpy(out + v, &X0, sizeof(D));
    std::memcpy(out + ld + v, &X1, sizeof(D));
    std::memcpy(out + 2 * ld + v, &X2, sizeof(D));
  }
  for (; v < v1; ++v) {  // tail, same summation order
    double x[3] = {0, 0, 0};
    const double* p = P;
    for (int i = 0; i < d[0]; ++i) {
      double y[3] = {0, 0, 0};
      for (int j = 0; j < d[1]; ++j) {
        double z[3] = {0, 0, 0};
        for (int k = 0; k < d[2]; ++k, p += 3)
          for (int c = 0; c < 3; ++c) z[c] += Bw[k * ld + v] * p[c];
        for (int c = 0; c < 3; ++c) y[c] += Bv[j * ld + v] * z[c];
      }
      for (int c = 0; c < 3; ++c) x[c] += Bu[i * ld + v] * y[c];
    }
    for (int c = 0; c < 3; ++c) out[c * ld + v] = x[c];
  }
}

__attribute__((target("avx512f"))) void bernstein_sum_avx512(const double* B, Eigen::Index ld, const std::array<int, 3>& d,
                                                             const double* P, Eigen::Index v0, Eigen::Index v1,
                                                             double* out) {
  bernstein_sum<8>(B, ld, d, P, v0, v1, out);
}
__attribute__((target("avx2,fma"))) void bernstein_sum_avx2(const double* B, Eigen::Index ld, const std::array<int, 3>& d,
                                                            const double* P, Eigen::Index v0, Eigen::Index v1,
                                                            double* out) {
  bernstein_sum<4>(B, ld, d, P, v0, v1, out);
}
void bernstein_sum_sse(const double* B, Eigen::Index ld, const std::array<int, 3>& d, const double* P, Eigen::Index v0,
                       Eigen::Index v1, double* out) {
  bernstein_sum<2>(B, ld, d, P, v0, v1, out);
}

using BernsteinSum = void (*)(const double*, Eigen::Index, const std::array<int, 3>&, const double*, Eigen::Index,
                              Eigen::Index, double*);
BernsteinSum bernstein_sum_kernel() {
  static const bool avx512 = __builtin_cpu_supports("avx512f");
  if (!simd_avx2_enabled()) return bernstein_sum_sse;  // also honours set_simd_baseline_only
  return avx512 ? bernstein_sum_avx512 : bernstein_sum_avx2;
}

// W columns [0, lmn) for rows [begin, end): W(v, (i m + j) n + k) = (Bu_i Bv_j)(v) Bw_k(v), written in
// vertex blocks that keep the row products in L1 while every column segment is streamed once.
// The last four columns get (x, y, z, 1) for outside points and 0 inside.
void fill_bernstein_columns(const double* B, Eigen::Index nv, const std::array<int, 3>& d, const Eigen::MatrixXd& V,
                            const std::vector<char>& is_out, Eigen::Index begin, Eigen::Index end, double* W) {
  constexpr Eigen::Index kBlock = 512;
  alignas(64) double uv[kBlock];
  for (Eigen::Index b0 = begin; b0 < end; b0 += kBlock) {
    const Eigen::Index n = std::min(kBlock, end - b0);
    double* col = W + b0;
    for (int i = 0; i < d[0]; ++i) {
      const double* bu = B + i * nv + b0;
      for (int j = 0; j < d[1]; ++j) {
        const double* bv = B + (d[0] + j) * nv + b0;
        for (Eigen::Index v = 0; v < n; ++v) uv[v] = bu[v] * bv[v];
        for (int k = 0; k < d[2]; ++k, col += nv) {
          const double* bw = B + (d[0] + d[1] + k) * nv + b0;
          for (Eigen::Index v = 0; v < n; ++v) col[v] = uv[v] * bw[v];
        }
      }
    }
    for (int c = 0; c < 4; ++c, col += nv)
      for (Eigen::Index v = 0; v < n; ++v) col[v] = is_out[b0 + v] ? (c < 3 ? V(b0 + v, c) : 1.0) : 0.0;
  }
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
  // Bernstein: basis-major (an uninitialised Eigen matrix, so the threads below do the first touch).
  if (dense) {
    b.basis_by_function.resize(nv, stride);
    advise_huge_pages(b.basis_by_function.data(),
                      static_cast<std::size_t>(b.basis_by_function.size()) * sizeof(double));
  } else {
    b.basis.assign(static_cast<size_t>(nv) * stride, 0.0);
  }
  const double tol = 1e-12;
  std::vector<char> is_out(static_cast<size_t>(nv), 0);
  parallel_rows(nv, options.threads, [&](Eigen::Index begin, Eigen::Index end) {
    double w[3 * 64];  // Bernstein: l + m + n values per point (a heap buffer for longer axes)
    std::vector<double> wide;
    double* values = w;
    if (stride > 3 * 64) {
      wide.resize(static_cast<size_t>(stride));
      values = wide.data();
    }
    for (Eigen::Index v = begin; v < end; ++v) {
      const Eigen::Vector3d st = lattice.local(V.row(v).transpose());
      const bool out = (st.array() < -tol).any() || (st.array() > 1 + tol).any();
      if (out) is_out[v] = 1;
      if (dense) {
        if (out) {
          for (int f = 0; f < stride; ++f) b.basis_by_function(v, f) = 0.0;
          continue;
        }
        double* wa = values;
        for (int a = 0; a < 3; ++a) {
          lattice_basis(lattice.interpolation, lattice.dims[a], st[a], b.first[3 * v + a], wa);
          wa += b.span[a];
        }
        for (int f = 0; f < stride; ++f) b.basis_by_function(v, f) = values[f];
        continue;
      }
      if (out) continue;
      double* wa = &b.basis[static_cast<size_t>(v) * stride];
      for (int a = 0; a < 3; ++a) {
        lattice_basis(lattice.interpolation, lattice.dims[a], st[a], b.first[3 * v + a], wa);
        wa += b.span[a];
      }
    }
  });
  for (Eigen::Index v = 0; v < nv; ++v)
    if (is_out[v]) b.outside.push_back(static_cast<int>(v));
  b.outside_rest.resize(static_cast<Eigen::Index>(b.outside.size()), 3);
  for (size_t o = 0; o < b.outside.size(); ++o) b.outside_rest.row(o) = V.row(b.outside[o]);
  if (!options.build_weight_matrix) return b;

  const std::array<int, 3>& d = lattice.dims;
  if (dense) {
    // Bernstein rows are full: each W column is a product of three per-axis basis columns. W is
    // written in row blocks together with its float copy (one pass over ~150 MB for 100k vertices).
    const double* B = b.basis_by_function.data();
    b.W = WeightMatrix::from_dense_rows(
        nv, np + 4,
        [B, nv, &d, &V, &is_out](Eigen::Index begin, Eigen::Index end, double* W) {
          fill_bernstein_columns(B, nv, d, V, is_out, begin, end, W);
        },
        options.threads);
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
  if (basis_by_function.size() > 0) {
    const BernsteinSum kernel = bernstein_sum_kernel();
    parallel_rows(nv, 0, [&](Eigen::Index begin, Eigen::Index end) {
      kernel(basis_by_function.data(), nv, lattice.dims, Pr.data(), begin, end, out.data());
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
