#include "core/geometry/offset_surface.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/base/error.h"
#include "core/base/thread_count.h"
#include "core/geometry/marching_tetrahedra.h"

namespace cw {
namespace {

constexpr float kFar = 1e20f;

// Lower envelope of parabolas along one line (Felzenszwalb & Huttenlocher 2012, algorithm 1).
void distance_transform_line(const float* f, int n, float* out, std::vector<int>& v, std::vector<double>& z) {
  v.resize(size_t(n));
  z.resize(size_t(n) + 1);
  int k = 0;
  v[0] = 0;
  z[0] = -std::numeric_limits<double>::infinity();
  z[1] = std::numeric_limits<double>::infinity();
  for (int q = 1; q < n; ++q) {
    double s;
    while (true) {
      const int p = v[size_t(k)];
      s = ((double(f[q]) + double(q) * q) - (double(f[p]) + double(p) * p)) / (2.0 * (q - p));
      if (s > z[size_t(k)] || k == 0) break;
      --k;
    }
    if (s <= z[size_t(k)]) {  // k == 0 and the new parabola is lower everywhere
      v[0] = q;
      z[1] = std::numeric_limits<double>::infinity();
      continue;
    }
    ++k;
    v[size_t(k)] = q;
    z[size_t(k)] = s;
    z[size_t(k) + 1] = std::numeric_limits<double>::infinity();
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[size_t(k) + 1] < q) ++k;
    const double d = double(q - v[size_t(k)]);
    out[q] = float(std::min(double(kFar), d * d + double(f[v[size_t(k)]])));
  }
}

}  // namespace

void squared_distance_transform(std::vector<float>& f, int nx, int ny, int nz) {
  const int64_t sx = 1, sy = nx, sz = int64_t(nx) * ny;
  auto pass = [&](int n, int64_t stride, int64_t lines, auto&& line_start) {
    parallel_ranges(lines, 0, 64, [&](int64_t begin, int64_t end, int) {
      std::vector<float> in(static_cast<size_t>(n)), out(static_cast<size_t>(n));
      std::vector<int> v;
      std::vector<double> z;
      for (int64_t l = begin; l < end; ++l) {
        const int64_t base = line_start(l);
        for (int q = 0; q < n; ++q) in[size_t(q)] = f[size_t(base + q * stride)];
        distance_transform_line(in.data(), n, out.data(), v, z);
        for (int q = 0; q < n; ++q) f[size_t(base + q * stride)] = out[size_t(q)];
      }
    });
  };
  pass(nx, sx, int64_t(ny) * nz, [&](int64_t l) { return (l / ny) * sz + (l % ny) * sy; });
  pass(ny, sy, int64_t(nx) * nz, [&](int64_t l) { return (l / nx) * sz + (l % nx); });
  pass(nz, sz, int64_t(nx) * ny, [&](int64_t l) { return l; });
}

OffsetSurface offset_surface(const Eigen::MatrixXd& samples, const OffsetSurfaceOptions& o, long long max_nodes) {
  if (samples.rows() == 0) throw Error("offset surface: no sample points");
  if (!(o.spacing > 0) || !(o.offset > 0) || !(o.closing >= 0) || !std::isfinite(o.offset + o.closing + o.spacing))
    throw Error("offset surface: offset and spacing must be positive and finite");
  const double h = o.spacing;
  const double reach = o.offset + o.closing;
  const int pad = int(std::ceil(reach / h)) + 3;  // border nodes are certainly outside
  Eigen::Vector3d lo = samples.colwise().minCoeff().transpose(), hi = samples.colwise().maxCoeff().transpose();
  Eigen::Vector3i n;
  Eigen::Vector3d origin;
  for (int c = 0; c < 3; ++c) {
    if (c == o.mirror_axis) {
      // symmetric node rows about the plane: node m lies on it
      const double half = std::max(o.mirror_center - lo[c], hi[c] - o.mirror_center);
      const int m = int(std::ceil(half / h)) + pad;
      n[c] = 2 * m + 1;
      origin[c] = o.mirror_center - m * h;
    } else {
      n[c] = int(std::ceil((hi[c] - lo[c]) / h)) + 1 + 2 * pad;
      origin[c] = lo[c] - pad * h;
    }
  }
  const long long nodes = (long long)n.x() * n.y() * n.z();
  if (nodes > max_nodes)
    throw Error("offset surface: a grid of " + std::to_string(n.x()) + " x " + std::to_string(n.y()) + " x " +
                std::to_string(n.z()) + " nodes is too large; use a larger offset");
  const int nx = n.x(), ny = n.y(), nz = n.z();
  auto id = [&](int64_t i, int64_t j, int64_t k) { return (k * ny + j) * nx + i; };

  // 1. distance from the samples (through their nearest nodes)
  std::vector<float> d2(size_t(nodes), kFar);
  for (Eigen::Index s = 0; s < samples.rows(); ++s) {
    int64_t g[3];
    for (int c = 0; c < 3; ++c) g[c] = std::clamp<int64_t>(std::llround((samples(s, c) - origin[c]) / h), 0, n[c] - 1);
    d2[size_t(id(g[0], g[1], g[2]))] = 0.f;
  }
  squared_distance_transform(d2, nx, ny, nz);

  // 2. outside: far nodes connected to the border
  const double far2 = (reach / h) * (reach / h);
  std::vector<uint8_t> outside(size_t(nodes), 0);
  std::vector<int64_t> queue;
  auto visit = [&](int64_t g) {
    if (!outside[size_t(g)] && d2[size_t(g)] > far2) {
      outside[size_t(g)] = 1;
      queue.push_back(g);
    }
  };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1) visit(id(i, j, k));
  for (size_t head = 0; head < queue.size(); ++head) {
    const int64_t g = queue[head];
    const int i = int(g % nx), j = int((g / nx) % ny), k = int(g / (int64_t(nx) * ny));
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int a = i + di, b = j + dj, c = k + dk;
          if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz) continue;
          visit(id(a, b, c));
        }
  }

  // 3. the field whose zero set is the surface (negative inside)
  std::vector<double> psi(static_cast<size_t>(nodes));
  if (o.closing > 0) {
    std::vector<float> e2(static_cast<size_t>(nodes));
    for (size_t g = 0; g < e2.size(); ++g) e2[g] = outside[g] ? 0.f : kFar;
    squared_distance_transform(e2, nx, ny, nz);
    for (size_t g = 0; g < psi.size(); ++g) psi[g] = o.closing - h * std::sqrt(double(e2[g]));
  } else {
    for (size_t g = 0; g < psi.size(); ++g)
      psi[g] = outside[g] ? h * std::sqrt(double(d2[g])) - o.offset : std::min(h * std::sqrt(double(d2[g])) - o.offset, -h);
  }

  // Values near zero would put iso-vertices next to grid nodes and leave slivers; moving them inside
  // (the surface moves outward by at most 0.1 h) keeps every triangle well shaped.
  for (double& v : psi)
    if (std::abs(v) < 0.1 * h) v = -0.1 * h;

  OffsetSurface out;
  if (o.mirror_axis < 0) {
    marching_tetrahedra(std::move(psi), origin, h, n, out.V, out.F);
    return out;
  }

  // Symmetric: extract the half at and above the plane's node row m, mirror it and weld along the plane.
  const int a = o.mirror_axis, m = (n[a] - 1) / 2;
  Eigen::Vector3i nh = n;
  nh[a] = n[a] - m;
  std::vector<double> half(size_t((long long)nh.x() * nh.y() * nh.z()));
  size_t at = 0;
  for (int k = 0; k < nh.z(); ++k)
    for (int j = 0; j < nh.y(); ++j)
      for (int i = 0; i < nh.x(); ++i) {
        int64_t g[3] = {i, j, k};
        g[a] += m;
        half[at++] = psi[size_t(id(g[0], g[1], g[2]))];
      }
  Eigen::Vector3d half_origin = origin;
  half_origin[a] = o.mirror_center;
  Eigen::MatrixXd HV;
  Eigen::MatrixXi HF;
  marching_tetrahedra(std::move(half), half_origin, h, nh, HV, HF);
  const Eigen::Index nv = HV.rows();
  std::vector<int> copy_index(static_cast<size_t>(nv));
  int next = int(nv);
  const double on_plane = 1e-9 * h;
  for (Eigen::Index v = 0; v < nv; ++v) {
    if (std::abs(HV(v, a) - o.mirror_center) <= on_plane) {
      HV(v, a) = o.mirror_center;  // exactly on the plane: its own mirror
      copy_index[size_t(v)] = int(v);
    } else {
      copy_index[size_t(v)] = next++;
    }
  }
  out.V.resize(next, 3);
  out.V.topRows(nv) = HV;
  out.mirror_partner.resize(size_t(next));
  for (Eigen::Index v = 0; v < nv; ++v) {
    const int c = copy_index[size_t(v)];
    out.mirror_partner[size_t(v)] = c;
    if (c != int(v)) {
      out.V.row(c) = HV.row(v);
      out.V(c, a) = 2.0 * o.mirror_center - HV(v, a);
      out.mirror_partner[size_t(c)] = int(v);
    }
  }
  out.F.resize(2 * HF.rows(), 3);
  for (Eigen::Index t = 0; t < HF.rows(); ++t) {
    out.F.row(t) = HF.row(t);
    // mirrored faces keep facing outward with their order reversed
    out.F.row(HF.rows() + t) << copy_index[size_t(HF(t, 0))], copy_index[size_t(HF(t, 2))], copy_index[size_t(HF(t, 1))];
  }
  return out;
}

}  // namespace cw
