#include "core/coordinates/harmonic_coordinates.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>
#include <vector>

#include "core/coordinates/barycentric_coordinates.h"
#include "core/base/error.h"
#include "core/coordinates/mean_value_coordinates.h"
#include "core/coordinates/mean_value_coordinates_2d.h"
#include "core/base/thread_count.h"
#include "core/base/resources.h"
#include "core/geometry/winding_number.h"

namespace cw {

namespace {

// The cage boundary as simplices: 2D = segments (2 indices), 3D = triangles (3 indices).
// X is #C x 3 (z = 0 in 2D).
struct CageBoundary {
  int dim = 3;
  Eigen::MatrixXd X;
  Eigen::MatrixXi E;
  std::vector<int> loop;  // 2D only: polygon order, for the winding number
};

// Closest point of element e to q: fills the vertex weights (2 or 3) and returns the squared distance.
double closest_on_element(const CageBoundary& cage, Eigen::Index e, const Eigen::Vector3d& q, double* weights) {
  if (cage.dim == 3) {
    const Eigen::Vector3d a = cage.X.row(cage.E(e, 0)), b = cage.X.row(cage.E(e, 1)), c = cage.X.row(cage.E(e, 2));
    const Eigen::Vector3d bc = closest_point_triangle_barycentric(q, a, b, c);
    for (int k = 0; k < 3; ++k) weights[k] = bc(k);
    return (bc(0) * a + bc(1) * b + bc(2) * c - q).squaredNorm();
  }
  const Eigen::Vector2d a(cage.X(cage.E(e, 0), 0), cage.X(cage.E(e, 0), 1));
  const Eigen::Vector2d b(cage.X(cage.E(e, 1), 0), cage.X(cage.E(e, 1), 1));
  const Eigen::Vector2d q2(q.x(), q.y());
  const double t = closest_point_on_segment(q2, a, b);
  weights[0] = 1 - t;
  weights[1] = t;
  weights[2] = 0;
  return (a + t * (b - a) - q2).squaredNorm();
}

// One multigrid level: a box of nodes, the interior (unknown) nodes split by red-black colour.
struct Level {
  int n[3] = {1, 1, 1};
  Eigen::Index stride[3] = {1, 1, 1};
  Eigen::Index count = 0;
  std::vector<uint8_t> active;          // 1 = unknown (interior) node
  std::vector<Eigen::Index> colour[2];  // interior nodes of each colour
  std::vector<Eigen::Index> offsets;    // neighbour offsets along the active axes
  double diagonal = 0;                  // 2 * number of active axes
  Eigen::Index index(int x, int y, int z) const { return x + stride[1] * y + stride[2] * z; }
};

struct Workspace {
  std::vector<std::vector<double>> u, b, r;  // per level
  std::vector<double> x, res, z, p, Ap;      // finest-level PCG vectors
};

class Multigrid {
 public:
  std::vector<Level> levels;
  int coarsest_sweeps = 40;

  void init_workspace(Workspace& ws) const {
    ws.u.resize(levels.size());
    ws.b.resize(levels.size());
    ws.r.resize(levels.size());
    for (size_t l = 0; l < levels.size(); ++l) {
      ws.u[l].assign(static_cast<size_t>(levels[l].count), 0.0);
      ws.b[l].assign(static_cast<size_t>(levels[l].count), 0.0);
      ws.r[l].assign(static_cast<size_t>(levels[l].count), 0.0);
    }
    const size_t n = static_cast<size_t>(levels[0].count);
    ws.x.assign(n, 0.0);
    ws.res.assign(n, 0.0);
    ws.z.assign(n, 0.0);
    ws.p.assign(n, 0.0);
    ws.Ap.assign(n, 0.0);
  }

  // y = A x on the interior nodes of level l (A = diagonal * I - neighbours; non-interior values are 0).
  void apply(size_t l, const std::vector<double>& x, std::vector<double>& y) const {
    const Level& L = levels[l];
    for (int c = 0; c < 2; ++c)
      for (Eigen::Index i : L.colour[c]) {
        double s = L.diagonal * x[static_cast<size_t>(i)];
        for (Eigen::Index o : L.offsets) s -= x[static_cast<size_t>(i + o)] + x[static_cast<size_t>(i - o)];
        y[static_cast<size_t>(i)] = s;
      }
  }

  void smooth_colour(const Level& L, int c, std::vector<double>& u, const std::vector<double>& b) const {
    const double inv = 1.0 / L.diagonal;
    for (Eigen::Index i : L.colour[c]) {
      double s = b[static_cast<size_t>(i)];
      for (Eigen::Index o : L.offsets) s += u[static_cast<size_t>(i + o)] + u[static_cast<size_t>(i - o)];
      u[static_cast<size_t>(i)] = s * inv;
    }
  }

  // One symmetric V-cycle on level l for A u = b starting from u = 0 (so it is a fixed linear operator:
  // usable as a CG preconditioner). Pre-smoothing red, black; post-smoothing black, red.
  void vcycle(size_t l, Workspace& ws) const {
    const Level& L = levels[l];
    std::vector<double>& u = ws.u[l];
    const std::vector<double>& b = ws.b[l];
    for (int c = 0; c < 2; ++c)
      for (Eigen::Index i : L.colour[c]) u[static_cast<size_t>(i)] = 0;
    if (l + 1 == levels.size()) {
      for (int s = 0; s < coarsest_sweeps; ++s) {
        smooth_colour(L, 0, u, b);
        smooth_colour(L, 1, u, b);
        smooth_colour(L, 1, u, b);
        smooth_colour(L, 0, u, b);
      }
      return;
    }
    const int sweeps = 2;
    for (int s = 0; s < sweeps; ++s) {
      smooth_colour(L, 0, u, b);
      smooth_colour(L, 1, u, b);
    }
    std::vector<double>& r = ws.r[l];
    apply(l, u, r);
    for (int c = 0; c < 2; ++c)
      for (Eigen::Index i : L.colour[c]) r[static_cast<size_t>(i)] = b[static_cast<size_t>(i)] - r[static_cast<size_t>(i)];
    // Full-weighting restriction (= prolongation transpose / 2^d), times 4 for the (2h)^2 / h^2 scaling.
    const Level& C = levels[l + 1];
    std::vector<double>& bc = ws.b[l + 1];
    const double scale = 4.0 / static_cast<double>(1 << L.offsets.size());
    for (int c = 0; c < 2; ++c)
      for (Eigen::Index I : C.colour[c]) {
        Eigen::Index rem = I;
        const int cz = static_cast<int>(rem / C.stride[2]);
        rem -= cz * C.stride[2];
        const int cy = static_cast<int>(rem / C.stride[1]);
        const int cx = static_cast<int>(rem - cy * C.stride[1]);
        const Eigen::Index f = L.index(2 * cx, 2 * cy, 2 * cz);
        double sum = 0;
        const int zr = L.n[2] > 1 ? 1 : 0, yr = L.n[1] > 1 ? 1 : 0;
        for (int dz = -zr; dz <= zr; ++dz)
          for (int dy = -yr; dy <= yr; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const double w = (dx ? 0.5 : 1.0) * (dy ? 0.5 : 1.0) * (dz ? 0.5 : 1.0);
              const Eigen::Index fi = f + dx + dy * L.stride[1] + dz * L.stride[2];
              if (L.active[static_cast<size_t>(fi)]) sum += w * r[static_cast<size_t>(fi)];
            }
        bc[static_cast<size_t>(I)] = scale * sum;
      }
    vcycle(l + 1, ws);
    // Prolongation: (bi/tri)linear interpolation of the coarse correction onto interior fine nodes.
    const std::vector<double>& uc = ws.u[l + 1];
    for (int c = 0; c < 2; ++c)
      for (Eigen::Index i : L.colour[c]) {
        Eigen::Index rem = i;
        const int z = static_cast<int>(rem / L.stride[2]);
        rem -= z * L.stride[2];
        const int y = static_cast<int>(rem / L.stride[1]);
        const int x = static_cast<int>(rem - y * L.stride[1]);
        double sum = 0;
        const int x0 = x / 2, x1 = (x + 1) / 2, y0 = y / 2, y1 = (y + 1) / 2, z0 = z / 2, z1 = (z + 1) / 2;
        const double wx = x0 == x1 ? 1.0 : 0.5, wy = y0 == y1 ? 1.0 : 0.5, wz = z0 == z1 ? 1.0 : 0.5;
        for (int zz = z0; zz <= z1; ++zz)
          for (int yy = y0; yy <= y1; ++yy)
            for (int xx = x0; xx <= x1; ++xx) sum += uc[static_cast<size_t>(C.index(xx, yy, zz))];
        u[static_cast<size_t>(i)] += wx * wy * wz * sum;
      }
    for (int s = 0; s < sweeps; ++s) {
      smooth_colour(L, 1, u, b);
      smooth_colour(L, 0, u, b);
    }
  }

  double dot(const std::vector<double>& a, const std::vector<double>& b) const {
    double s = 0;
    for (int c = 0; c < 2; ++c)
      for (Eigen::Index i : levels[0].colour[c]) s += a[static_cast<size_t>(i)] * b[static_cast<size_t>(i)];
    return s;
  }

  // Solves A x = rhs on the finest level (rhs in ws.res on entry; solution in ws.x). Returns iterations.
  int pcg(Workspace& ws, double tolerance, int max_iterations) const {
    const Level& L = levels[0];
    auto& x = ws.x;
    auto& r = ws.res;
    auto& z = ws.z;
    auto& p = ws.p;
    auto& Ap = ws.Ap;
    std::fill(x.begin(), x.end(), 0.0);
    std::fill(p.begin(), p.end(), 0.0);
    const double bnorm = std::sqrt(dot(r, r));
    if (bnorm == 0) return 0;
    auto precondition = [&]() {
      for (int c = 0; c < 2; ++c)
        for (Eigen::Index i : L.colour[c]) ws.b[0][static_cast<size_t>(i)] = r[static_cast<size_t>(i)];
      vcycle(0, ws);
      for (int c = 0; c < 2; ++c)
        for (Eigen::Index i : L.colour[c]) z[static_cast<size_t>(i)] = ws.u[0][static_cast<size_t>(i)];
    };
    precondition();
    for (int c = 0; c < 2; ++c)
      for (Eigen::Index i : L.colour[c]) p[static_cast<size_t>(i)] = z[static_cast<size_t>(i)];
    double rz = dot(r, z);
    int it = 0;
    for (; it < max_iterations; ++it) {
      apply(0, p, Ap);
      const double pAp = dot(p, Ap);
      if (!(pAp > 0)) break;
      const double alpha = rz / pAp;
      double rr = 0;
      for (int c = 0; c < 2; ++c)
        for (Eigen::Index i : L.colour[c]) {
          const size_t k = static_cast<size_t>(i);
          x[k] += alpha * p[k];
          r[k] -= alpha * Ap[k];
          rr += r[k] * r[k];
        }
      if (std::sqrt(rr) <= tolerance * bnorm) {
        ++it;
        break;
      }
      precondition();
      const double rz_new = dot(r, z);
      const double beta = rz_new / rz;
      rz = rz_new;
      for (int c = 0; c < 2; ++c)
        for (Eigen::Index i : L.colour[c]) {
          const size_t k = static_cast<size_t>(i);
          p[k] = z[k] + beta * p[k];
        }
    }
    return it;
  }
};

void build_level_lists(Level& L) {
  L.stride[0] = 1;
  L.stride[1] = L.n[0];
  L.stride[2] = static_cast<Eigen::Index>(L.n[0]) * L.n[1];
  L.count = L.stride[2] * L.n[2];
  L.offsets.clear();
  for (int a = 0; a < 3; ++a)
    if (L.n[a] > 1) L.offsets.push_back(L.stride[a]);
  L.diagonal = 2.0 * static_cast<double>(L.offsets.size());
  L.colour[0].clear();
  L.colour[1].clear();
  for (int z = 0; z < L.n[2]; ++z)
    for (int y = 0; y < L.n[1]; ++y)
      for (int x = 0; x < L.n[0]; ++x) {
        const Eigen::Index i = L.index(x, y, z);
        if (L.active[static_cast<size_t>(i)]) L.colour[(x + y + z) & 1].push_back(i);
      }
}

// ---- cache ----
constexpr char kCacheMagic[8] = {'C', 'W', 'H', 'C', '0', '0', '0', '1'};

struct Fnv1a {
  uint64_t h = 1469598103934665603ull;
  void bytes(const void* data, size_t n) {
    const unsigned char* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) {
      h ^= p[i];
      h *= 1099511628211ull;
    }
  }
  template <class T>
  void value(const T& v) {
    bytes(&v, sizeof(T));
  }
};

uint64_t cache_key(const Eigen::MatrixXd& P, const CageBoundary& cage, int grid) {
  Fnv1a f;
  f.bytes("harmonic-coordinates-v1", 23);
  f.value(cage.dim);
  f.value(grid);
  const int pc = cage.dim == 2 ? 2 : 3;
  f.value(static_cast<int64_t>(P.rows()));
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    for (int c = 0; c < pc; ++c) f.value(P(i, c));
  f.value(static_cast<int64_t>(cage.X.rows()));
  for (Eigen::Index i = 0; i < cage.X.rows(); ++i)
    for (int c = 0; c < pc; ++c) f.value(cage.X(i, c));
  f.value(static_cast<int64_t>(cage.E.rows()));
  for (Eigen::Index i = 0; i < cage.E.rows(); ++i)
    for (Eigen::Index c = 0; c < cage.E.cols(); ++c) f.value(cage.E(i, c));
  return f.h;
}

std::string cache_file(const std::string& dir, uint64_t key) {
  char name[32];
  std::snprintf(name, sizeof(name), "hc_%016llx.bin", static_cast<unsigned long long>(key));
  return (std::filesystem::path(dir) / name).string();
}

bool load_cache(const std::string& path, uint64_t key, Eigen::Index rows, Eigen::Index cols, Eigen::MatrixXd& W,
                int& outside) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  const size_t header = 8 + 8 + 8 + 8 + 8;
  const size_t expected = header + static_cast<size_t>(rows) * static_cast<size_t>(cols) * sizeof(double);
  in.seekg(0, std::ios::end);
  if (static_cast<size_t>(in.tellg()) != expected) return false;
  in.seekg(0);
  char magic[8];
  uint64_t k = 0;
  int64_t r = 0, c = 0, o = 0;
  in.read(magic, 8);
  in.read(reinterpret_cast<char*>(&k), 8);
  in.read(reinterpret_cast<char*>(&r), 8);
  in.read(reinterpret_cast<char*>(&c), 8);
  in.read(reinterpret_cast<char*>(&o), 8);
  if (!in || std::memcmp(magic, kCacheMagic, 8) != 0 || k != key || r != rows || c != cols || o < 0 || o > rows)
    return false;
  Eigen::MatrixXd M(rows, cols);
  in.read(reinterpret_cast<char*>(M.data()), static_cast<std::streamsize>(M.size() * sizeof(double)));
  if (!in || !M.allFinite()) return false;
  W = std::move(M);
  outside = static_cast<int>(o);
  return true;
}

void store_cache(const std::string& dir, const std::string& path, uint64_t key, const Eigen::MatrixXd& W,
                 int outside) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir, ec)) throw Error(dir, "cannot create the harmonic coordinates cache folder");
  std::string bytes;
  bytes.append(kCacheMagic, 8);
  auto put = [&](const void* p, size_t n) { bytes.append(static_cast<const char*>(p), n); };
  const int64_t r = W.rows(), c = W.cols(), o = outside;
  put(&key, 8);
  put(&r, 8);
  put(&c, 8);
  put(&o, 8);
  put(W.data(), static_cast<size_t>(W.size()) * sizeof(double));
  write_file_atomic(path, bytes);
}

std::size_t memory_budget() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  const double phys = pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 8.0 * (1ull << 30);
  return static_cast<std::size_t>(0.6 * phys);
}

// Mean value coordinates of points Q (#Q x 3) w.r.t. the cage (3D: Ju et al. 2005; 2D: Floater 2003).
Eigen::MatrixXd cage_mean_value_coordinates(const CageBoundary& cage, const Eigen::MatrixXd& Q, int threads) {
  if (Q.rows() == 0) return Eigen::MatrixXd(0, cage.X.rows());
  if (cage.dim == 3) return mean_value_coordinates(cage.X, cage.E, Q, threads);
  const Eigen::Index n = static_cast<Eigen::Index>(cage.loop.size());
  Eigen::MatrixXd poly(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) poly.row(i) = cage.X.row(cage.loop[static_cast<size_t>(i)]).head(2);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(Q.rows(), cage.X.rows());
  for (Eigen::Index r = 0; r < Q.rows(); ++r) {
    const Eigen::VectorXd l = mean_value_coordinates_2d(Eigen::Vector2d(Q(r, 0), Q(r, 1)), poly);
    for (Eigen::Index i = 0; i < n; ++i) M(r, cage.loop[static_cast<size_t>(i)]) += l(i);
  }
  return M;
}

// ==== Harmonic coordinates (Joshi et al. 2007), step by step; harmonic_coordinates() below runs them ====

// Grid node labels (the paper's cell classification, on nodes).
enum NodeLabel : uint8_t { kUnknown = 0, kBoundary = 1, kExterior = 2, kInterior = 3 };

// (x, y, z) of node i of level L.
std::array<int, 3> node_coords(const Level& L, Eigen::Index i) {
  Eigen::Index rem = i;
  const int z = static_cast<int>(rem / L.stride[2]);
  rem -= z * L.stride[2];
  const int y = static_cast<int>(rem / L.stride[1]);
  const int x = static_cast<int>(rem - y * L.stride[1]);
  return {x, y, z};
}

// Row p of P as a 3D point (z = 0 for a 2D cage).
Eigen::Vector3d point_of(const Eigen::MatrixXd& P, Eigen::Index p, int dim) {
  return Eigen::Vector3d(P(p, 0), P(p, 1), dim == 3 ? P(p, 2) : 0.0);
}

// The regular grid over the cage's bounding box: `grid` cells of size h along its longest axis, padded by
// 2 cells, each active axis rounded up to a multiple of 2^(levels-1) so that every multigrid level halves it.
struct GridLayout {
  int dim = 3;
  double longest = 0;  // the cage's longest extent
  double h = 0;        // cell size
  int nlevels = 1;     // multigrid levels
  int cells[3] = {0, 0, 0};
  Eigen::Vector3d origin;  // position of node (0, 0, 0)
  Eigen::Vector3d node_pos(int x, int y, int z) const {
    return Eigen::Vector3d(origin.x() + x * h, origin.y() + y * h, dim == 3 ? origin.z() + z * h : 0.0);
  }
};

GridLayout layout_grid(const CageBoundary& cage, int grid) {
  GridLayout g;
  g.dim = cage.dim;
  Eigen::Vector3d lo = cage.X.colwise().minCoeff().transpose(), hi = cage.X.colwise().maxCoeff().transpose();
  if (g.dim == 2) lo.z() = hi.z() = 0;
  g.longest = (hi - lo).maxCoeff();
  if (!(g.longest > 0)) throw Error("harmonic coordinates: the cage has zero extent");
  g.h = g.longest / grid;
  const int pad = 2;
  const int longest_cells = grid + 2 * pad;
  while (g.nlevels < 6 && (longest_cells >> g.nlevels) >= 6) ++g.nlevels;  // coarsest ~6-12 cells
  const int multiple = 1 << (g.nlevels - 1);
  for (int a = 0; a < g.dim; ++a) {
    int c = static_cast<int>(std::ceil((hi(a) - lo(a)) / g.h - 1e-9)) + 2 * pad;
    c = std::max(c, 2 * multiple);
    g.cells[a] = (c + multiple - 1) / multiple * multiple;
  }
  g.origin = lo;
  for (int a = 0; a < g.dim; ++a) g.origin(a) = 0.5 * (lo(a) + hi(a)) - 0.5 * g.cells[a] * g.h;  // centred
  return g;
}

// Refuses a grid whose solve would not fit in memory (before anything large is allocated).
void check_memory(const GridLayout& g, int grid, Eigen::Index points, Eigen::Index cage_vertices, int threads) {
  double node_count = 1;
  for (int a = 0; a < g.dim; ++a) node_count *= g.cells[a] + 1.0;
  const double bytes = static_cast<double>(harmonic_memory_estimate(
      node_count > 1e18 ? static_cast<std::size_t>(1e18) : static_cast<std::size_t>(node_count),
      static_cast<std::size_t>(points), static_cast<std::size_t>(cage_vertices), threads));
  if (bytes > static_cast<double>(memory_budget())) {
    std::ostringstream msg;
    msg.precision(1);
    msg << std::fixed << "harmonic grid " << grid << "^" << g.dim << " needs ~" << bytes / double(1ull << 30)
        << " GiB; reduce --grid";
    throw Error(msg.str());
  }
}

// The finest level's box of nodes (its unknowns are set by classify_nodes).
Level fine_level(const GridLayout& g) {
  Level fine;
  for (int a = 0; a < 3; ++a) fine.n[a] = a < g.dim ? g.cells[a] + 1 : 1;
  fine.stride[1] = fine.n[0];
  fine.stride[2] = static_cast<Eigen::Index>(fine.n[0]) * fine.n[1];
  fine.count = fine.stride[2] * fine.n[2];
  return fine;
}

// Step 1, rasterise the cage: the nearest cage element (and its squared distance) of every node within
// a band of 2.5 cells of the boundary; -1 / infinity elsewhere.
struct CageRaster {
  std::vector<int> near_elem;
  std::vector<float> near_d2;
};

CageRaster rasterise_cage(const CageBoundary& cage, const GridLayout& g, const Level& fine) {
  const size_t N = static_cast<size_t>(fine.count);
  const double band = 2.5 * g.h;
  CageRaster r;
  r.near_elem.assign(N, -1);
  r.near_d2.assign(N, std::numeric_limits<float>::infinity());
  for (Eigen::Index e = 0; e < cage.E.rows(); ++e) {
    // The element's bounding box grown by the band, in node indices.
    Eigen::Vector3d emin = cage.X.row(cage.E(e, 0)).transpose(), emax = emin;
    for (Eigen::Index k = 1; k < cage.E.cols(); ++k) {
      emin = emin.cwiseMin(cage.X.row(cage.E(e, k)).transpose());
      emax = emax.cwiseMax(cage.X.row(cage.E(e, k)).transpose());
    }
    int b0[3] = {0, 0, 0}, b1[3] = {0, 0, 0};
    for (int a = 0; a < g.dim; ++a) {
      b0[a] = std::max(0, static_cast<int>(std::floor((emin(a) - band - g.origin(a)) / g.h)));
      b1[a] = std::min(fine.n[a] - 1, static_cast<int>(std::ceil((emax(a) + band - g.origin(a)) / g.h)));
    }
    double w[3];
    for (int z = b0[2]; z <= b1[2]; ++z)
      for (int y = b0[1]; y <= b1[1]; ++y)
        for (int x = b0[0]; x <= b1[0]; ++x) {
          const size_t i = static_cast<size_t>(fine.index(x, y, z));
          const double d2 = closest_on_element(cage, e, g.node_pos(x, y, z), w);
          if (d2 <= band * band && d2 < r.near_d2[i]) {
            r.near_d2[i] = static_cast<float>(d2);
            r.near_elem[i] = static_cast<int>(e);
          }
        }
  }
  return r;
}

// Step 2a: flood-fills kExterior from the padded box corner (outside the cage) through the kUnknown
// nodes; the boundary layer is watertight, so the fill stops at the cage.
void flood_fill_exterior(const Level& fine, int dim, std::vector<uint8_t>& label) {
  std::deque<Eigen::Index> queue;
  label[0] = kExterior;
  queue.push_back(0);
  while (!queue.empty()) {
    const Eigen::Index i = queue.front();
    queue.pop_front();
    const std::array<int, 3> c = node_coords(fine, i);
    for (int a = 0; a < dim; ++a)
      for (int s = -1; s <= 1; s += 2) {
        const int v = c[static_cast<size_t>(a)] + s;
        if (v < 0 || v >= fine.n[a]) continue;
        const Eigen::Index j = i + s * fine.stride[a];
        if (label[static_cast<size_t>(j)] == kUnknown) {
          label[static_cast<size_t>(j)] = kExterior;
          queue.push_back(j);
        }
      }
  }
}

// Step 2, classify the nodes: boundary (within half a cell of the cage, plus slack), exterior (flood
// fill), interior (the rest: the unknowns, marked active in `fine`).
std::vector<uint8_t> classify_nodes(const CageRaster& raster, const GridLayout& g, Level& fine) {
  const size_t N = static_cast<size_t>(fine.count);
  std::vector<uint8_t> label(N, kUnknown);
  const double boundary_d2 = (0.55 * g.h) * (0.55 * g.h);
  for (size_t i = 0; i < N; ++i)
    if (raster.near_elem[i] >= 0 && raster.near_d2[i] <= boundary_d2) label[i] = kBoundary;
  flood_fill_exterior(fine, g.dim, label);
  fine.active.assign(N, 0);
  for (size_t i = 0; i < N; ++i)
    if (label[i] == kUnknown) {
      label[i] = kInterior;
      fine.active[i] = 1;
    }
  return label;
}

// Step 3, boundary values: the cage's mean value coordinates at each boundary node. On the cage they are its
// piecewise-linear hat functions (the Dirichlet data of the paper), and because they reproduce
// linear functions exactly, so does the discrete solution (the grid Laplacian is exact on linear
// functions): an unposed cage leaves the mesh in place. Negative values (possible near concave
// parts of the cage) are clamped to 0 and the node's values renormalised, keeping HC >= 0.
// Returned per cage vertex: the boundary nodes where its value is positive.
struct BoundaryValue {
  Eigen::Index node;
  double weight;
};

std::vector<std::vector<BoundaryValue>> boundary_values_per_vertex(const CageBoundary& cage, const GridLayout& g,
                                                                   const Level& fine,
                                                                   const std::vector<uint8_t>& label, int threads) {
  const Eigen::Index nc = cage.X.rows();
  std::vector<std::vector<BoundaryValue>> boundary_of_vertex(static_cast<size_t>(nc));
  std::vector<Eigen::Index> nodes;
  for (int z = 0; z < fine.n[2]; ++z)
    for (int y = 0; y < fine.n[1]; ++y)
      for (int x = 0; x < fine.n[0]; ++x)
        if (label[static_cast<size_t>(fine.index(x, y, z))] == kBoundary) nodes.push_back(fine.index(x, y, z));
  Eigen::MatrixXd Q(static_cast<Eigen::Index>(nodes.size()), 3);
  for (size_t k = 0; k < nodes.size(); ++k) {
    const std::array<int, 3> c = node_coords(fine, nodes[k]);
    Q.row(static_cast<Eigen::Index>(k)) = g.node_pos(c[0], c[1], c[2]).transpose();
  }
  const Eigen::MatrixXd M = cage_mean_value_coordinates(cage, Q, threads);
  for (size_t k = 0; k < nodes.size(); ++k) {
    const auto row = M.row(static_cast<Eigen::Index>(k));
    const double positive = row.cwiseMax(0.0).sum();
    if (!(positive > 0)) continue;
    for (Eigen::Index i = 0; i < nc; ++i)
      if (row(i) > 0) boundary_of_vertex[static_cast<size_t>(i)].push_back({nodes[k], row(i) / positive});
  }
  return boundary_of_vertex;
}

// The next coarser level: coarse node I is an unknown when fine node 2I is.
Level coarsen(const Level& F, int dim) {
  Level C;
  for (int a = 0; a < 3; ++a) C.n[a] = F.n[a] > 1 ? (F.n[a] - 1) / 2 + 1 : 1;
  C.stride[1] = C.n[0];
  C.stride[2] = static_cast<Eigen::Index>(C.n[0]) * C.n[1];
  C.count = C.stride[2] * C.n[2];
  C.active.assign(static_cast<size_t>(C.count), 0);
  for (int z = 0; z < C.n[2]; ++z)
    for (int y = 0; y < C.n[1]; ++y)
      for (int x = 0; x < C.n[0]; ++x)
        C.active[static_cast<size_t>(C.index(x, y, z))] =
            F.active[static_cast<size_t>(F.index(2 * x, 2 * y, dim == 3 ? 2 * z : 0))];
  build_level_lists(C);
  return C;
}

// Step 4a, the solver's multigrid hierarchy: up to nlevels levels, stopping early at a level with no unknowns.
Multigrid build_multigrid(Level fine, int nlevels, int dim) {
  Multigrid mg;
  build_level_lists(fine);
  mg.levels.push_back(std::move(fine));
  for (int l = 1; l < nlevels; ++l) {
    Level C = coarsen(mg.levels.back(), dim);
    if (C.colour[0].size() + C.colour[1].size() == 0) break;
    mg.levels.push_back(std::move(C));
  }
  return mg;
}

// How each mesh point reads the coordinates off the grid.
struct PointSamples {
  int corners = 8;                   // cell corners per point: 8 (3D) or 4 (2D)
  Eigen::MatrixXi corner_node;       // corners x points, so that one point's stencil is contiguous
  Eigen::MatrixXd corner_weight;     // interpolation weights over the non-exterior corners
  Eigen::VectorXd blend;             // weight of the exact boundary value
  std::vector<std::array<std::pair<int, double>, 3>> boundary_value;  // (cage vertex, hat weight) at the
                                                                      // closest cage point
  std::vector<Eigen::Index> near_surface;  // points that need the inside/outside test
  std::vector<char> is_outside;
  int outside = 0;
};

// Step 5a: (bi/tri)linear interpolation weights of point p (at q) over the non-exterior corners of its
// cell, normalised; a point with only exterior corners takes the boundary value (blend 1). Appends the
// cage elements rasterised at the corners to `candidates`; returns whether all corners are interior.
bool cell_stencil(const GridLayout& g, const Level& L0, const std::vector<uint8_t>& label,
                  const std::vector<int>& near_elem, const Eigen::Vector3d& q, Eigen::Index p, PointSamples& s,
                  std::vector<int>& candidates) {
  int base[3] = {0, 0, 0};
  double frac[3] = {0, 0, 0};
  for (int a = 0; a < g.dim; ++a) {
    const double t = (q(a) - g.origin(a)) / g.h;
    base[a] = std::clamp(static_cast<int>(std::floor(t)), 0, L0.n[a] - 2);
    frac[a] = std::clamp(t - base[a], 0.0, 1.0);
  }
  double total = 0;
  bool all_interior = true;
  for (int k = 0; k < s.corners; ++k) {
    const int dx = k & 1, dy = (k >> 1) & 1, dz = (k >> 2) & 1;
    const Eigen::Index node = L0.index(base[0] + dx, base[1] + dy, base[2] + dz);
    s.corner_node(k, p) = static_cast<int>(node);
    const uint8_t lab = label[static_cast<size_t>(node)];
    if (lab != kInterior) all_interior = false;
    if (near_elem[static_cast<size_t>(node)] >= 0) candidates.push_back(near_elem[static_cast<size_t>(node)]);
    if (lab == kExterior) continue;
    const double w = (dx ? frac[0] : 1 - frac[0]) * (dy ? frac[1] : 1 - frac[1]) *
                     (g.dim == 3 ? (dz ? frac[2] : 1 - frac[2]) : 1.0);
    s.corner_weight(k, p) = w;
    total += w;
  }
  if (total > 1e-12) s.corner_weight.col(p) /= total;
  if (total <= 1e-12) s.blend(p) = 1;  // only exterior corners: use the boundary value
  return all_interior;
}

// Step 5b: the closest point of the candidate elements gives point p its boundary value, and a blend
// weight rising linearly from 0 one cell away to 1 on the cage. A point on the cage itself (winding
// number ~1/2, ambiguous) is inside with exactly the boundary value.
void closest_candidate_boundary_value(const CageBoundary& cage, const GridLayout& g, const Eigen::Vector3d& q,
                                      Eigen::Index p, std::vector<int>& candidates, PointSamples& s) {
  std::sort(candidates.begin(), candidates.end());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  double best = std::numeric_limits<double>::infinity(), w[3], bw[3] = {0, 0, 0};
  int best_e = -1;
  for (int e : candidates) {
    const double d2 = closest_on_element(cage, e, q, w);
    if (d2 < best) {
      best = d2;
      best_e = e;
      std::copy(w, w + 3, bw);
    }
  }
  const int dim = g.dim;
  for (int k = 0; k < 3; ++k)
    s.boundary_value[static_cast<size_t>(p)][static_cast<size_t>(k)] = {k < dim ? cage.E(best_e, k) : 0,
                                                                        k < dim ? bw[k] : 0.0};
  s.blend(p) = std::max(s.blend(p), std::clamp(1.0 - std::sqrt(best) / g.h, 0.0, 1.0));
  if (std::sqrt(best) <= 1e-9 * g.longest) {
    s.blend(p) = 1;
    if (!s.near_surface.empty() && s.near_surface.back() == p) s.near_surface.pop_back();
  }
}

// Step 5, sampling stencils of the mesh points: how each one reads the grid, and near the cage its
// boundary value and blend weight.
PointSamples sample_points(const Eigen::MatrixXd& P, const CageBoundary& cage, const GridLayout& g, const Level& L0,
                           const std::vector<uint8_t>& label, const std::vector<int>& near_elem) {
  const Eigen::Index np = P.rows();
  PointSamples s;
  s.corners = g.dim == 3 ? 8 : 4;
  s.corner_node.resize(s.corners, np);
  s.corner_weight = Eigen::MatrixXd::Zero(s.corners, np);
  s.blend = Eigen::VectorXd::Zero(np);
  s.boundary_value.resize(static_cast<size_t>(np));
  for (Eigen::Index p = 0; p < np; ++p) {
    const Eigen::Vector3d q = point_of(P, p, g.dim);
    std::vector<int> candidates;
    if (!cell_stencil(g, L0, label, near_elem, q, p, s, candidates)) s.near_surface.push_back(p);
    if (candidates.empty()) continue;
    closest_candidate_boundary_value(cage, g, q, p, candidates, s);
  }
  s.is_outside.assign(static_cast<size_t>(np), 0);
  return s;
}

// Winding numbers of the near-surface points w.r.t. the cage (3D: triangles; 2D: the polygon).
Eigen::VectorXd near_surface_winding_numbers(const Eigen::MatrixXd& P, const CageBoundary& cage,
                                             const std::vector<Eigen::Index>& near_surface, int threads) {
  Eigen::VectorXd wn(static_cast<Eigen::Index>(near_surface.size()));
  if (cage.dim == 3) {
    Eigen::MatrixXd Q(static_cast<Eigen::Index>(near_surface.size()), 3);
    for (size_t k = 0; k < near_surface.size(); ++k) Q.row(static_cast<Eigen::Index>(k)) = P.row(near_surface[k]).head(3);
    wn = winding_number(cage.X, cage.E, Q, threads);
  } else {
    const Eigen::MatrixXd X2 = cage.X.leftCols(2);
    for (size_t k = 0; k < near_surface.size(); ++k)
      wn(static_cast<Eigen::Index>(k)) = polygon_winding_number(
          X2, cage.loop, Eigen::Vector2d(P(near_surface[k], 0), P(near_surface[k], 1)));
  }
  return wn;
}

// Step 6, inside/outside for the points near or beyond the cage surface: a point with winding number
// < 1/2 is outside, counted, and clamped to the closest point of the whole cage (its hat functions, blend 1).
void classify_outside_points(const Eigen::MatrixXd& P, const CageBoundary& cage, int threads, PointSamples& s) {
  if (s.near_surface.empty()) return;
  const int dim = cage.dim;
  const Eigen::VectorXd wn = near_surface_winding_numbers(P, cage, s.near_surface, threads);
  for (size_t k = 0; k < s.near_surface.size(); ++k) {
    if (wn(static_cast<Eigen::Index>(k)) >= 0.5) continue;
    ++s.outside;
    const Eigen::Index p = s.near_surface[k];
    s.is_outside[static_cast<size_t>(p)] = 1;
    const Eigen::Vector3d q = point_of(P, p, dim);
    double best = std::numeric_limits<double>::infinity(), w[3];
    for (Eigen::Index e = 0; e < cage.E.rows(); ++e) {
      const double d2 = closest_on_element(cage, e, q, w);
      if (d2 < best) {
        best = d2;
        for (int j = 0; j < 3; ++j)
          s.boundary_value[static_cast<size_t>(p)][static_cast<size_t>(j)] = {j < dim ? cage.E(e, j) : 0,
                                                                              j < dim ? w[j] : 0.0};
      }
    }
    s.blend(p) = 1;  // clamp to the closest cage point
  }
}

// Step 7a: the right-hand side for one cage vertex: its Dirichlet values at the boundary neighbours of
// interior nodes.
void dirichlet_rhs(const Level& L0, const std::vector<BoundaryValue>& bv, std::vector<double>& rhs) {
  std::fill(rhs.begin(), rhs.end(), 0.0);
  for (const BoundaryValue& b : bv)
    for (Eigen::Index o : L0.offsets)
      for (int s = -1; s <= 1; s += 2) {
        const Eigen::Index j = b.node + s * o;
        if (j >= 0 && j < L0.count && L0.active[static_cast<size_t>(j)]) rhs[static_cast<size_t>(j)] += b.weight;
      }
}

// Step 7b: the whole grid function of one cage vertex: the solution on the interior, its Dirichlet values
// on the boundary, 0 outside.
void assemble_field(const Level& L0, const std::vector<double>& x, const std::vector<BoundaryValue>& bv,
                    std::vector<double>& field) {
  std::fill(field.begin(), field.end(), 0.0);
  for (int c = 0; c < 2; ++c)
    for (Eigen::Index i : L0.colour[c]) field[static_cast<size_t>(i)] = x[static_cast<size_t>(i)];
  for (const BoundaryValue& b : bv) field[static_cast<size_t>(b.node)] = b.weight;
}

// Step 7c: reads the grid function off at every mesh point into column k of G.
void sample_field(const PointSamples& s, const std::vector<double>& field, Eigen::Index k, Eigen::MatrixXd& G) {
  for (Eigen::Index p = 0; p < G.rows(); ++p) {
    double v = 0;
    for (int c = 0; c < s.corners; ++c) v += s.corner_weight(c, p) * field[static_cast<size_t>(s.corner_node(c, p))];
    G(p, k) = v;
  }
}

// Step 7, solve one Laplace problem per cage vertex (multigrid-preconditioned CG), columns spread over
// threads; each column's values at the mesh points go to G (#points x #cage vertices).
Eigen::MatrixXd solve_laplace_per_vertex(const Multigrid& mg,
                                         const std::vector<std::vector<BoundaryValue>>& boundary_of_vertex,
                                         const PointSamples& s, Eigen::Index np, int threads,
                                         const ProgressFn& progress) {
  const Level& L0 = mg.levels[0];
  const Eigen::Index nc = static_cast<Eigen::Index>(boundary_of_vertex.size());
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(np, nc);
  std::atomic<Eigen::Index> next_column{0};
  std::atomic<Eigen::Index> done{0};
  std::atomic<bool> cancelled{false};
  const Eigen::Index max_iterations = 200;
  auto worker = [&](bool report) {
    Workspace ws;
    mg.init_workspace(ws);
    std::vector<double> field(static_cast<size_t>(L0.count), 0.0);
    for (;;) {
      if (cancelled.load()) return;
      const Eigen::Index k = next_column.fetch_add(1);
      if (k >= nc) return;
      const auto& bv = boundary_of_vertex[static_cast<size_t>(k)];
      dirichlet_rhs(L0, bv, ws.res);
      mg.pcg(ws, 1e-10, static_cast<int>(max_iterations));
      assemble_field(L0, ws.x, bv, field);
      sample_field(s, field, k, G);
      const Eigen::Index finished = done.fetch_add(1) + 1;
      if (report && progress && !progress(0.05 + 0.95 * static_cast<double>(finished) / static_cast<double>(nc)))
        cancelled.store(true);
    }
  };
  {
    std::vector<std::thread> pool;
    const int workers = static_cast<int>(std::min<Eigen::Index>(threads, nc));
    for (int t = 1; t < workers; ++t) pool.emplace_back(worker, false);
    worker(true);  // this thread reports progress (callers' callbacks stay on the calling thread)
    for (auto& t : pool) t.join();
  }
  if (cancelled.load()) throw Error("cancelled");
  return G;
}

// Step 8: near the cage, blend towards its mean value coordinates (exact boundary values, linear
// precision) with the weights of steps 5b/6.
void blend_near_cage(const Eigen::MatrixXd& P, const CageBoundary& cage, const PointSamples& s, int threads,
                     Eigen::MatrixXd& G) {
  std::vector<Eigen::Index> blended;
  for (Eigen::Index p = 0; p < G.rows(); ++p)
    if (s.blend(p) > 0 && !s.is_outside[static_cast<size_t>(p)]) blended.push_back(p);
  Eigen::MatrixXd Qb(static_cast<Eigen::Index>(blended.size()), 3);
  for (size_t k = 0; k < blended.size(); ++k)
    Qb.row(static_cast<Eigen::Index>(k)) = point_of(P, blended[k], cage.dim).transpose();
  const Eigen::MatrixXd Mb = cage_mean_value_coordinates(cage, Qb, threads);
  for (size_t k = 0; k < blended.size(); ++k) {
    const Eigen::Index p = blended[k];
    const double lambda = s.blend(p);
    G.row(p) = (1 - lambda) * G.row(p) + lambda * Mb.row(static_cast<Eigen::Index>(k)).cwiseMax(0.0);
  }
}

// Step 9: outside points take the closest cage point's hat functions; every row is normalised to sum 1.
void clamp_outside_and_normalise(const PointSamples& s, Eigen::MatrixXd& G) {
  for (Eigen::Index p = 0; p < G.rows(); ++p) {
    if (s.is_outside[static_cast<size_t>(p)]) {
      G.row(p).setZero();
      for (const auto& [vertex, w] : s.boundary_value[static_cast<size_t>(p)]) G(p, vertex) += w;
    }
    const double sum = G.row(p).sum();
    if (sum > 1e-12) G.row(p) /= sum;
  }
}

Eigen::MatrixXd harmonic_coordinates(const Eigen::MatrixXd& P, const CageBoundary& cage, const BindOptions& options,
                                     const ProgressFn& progress, int* outside_count) {
  const int dim = cage.dim;
  const Eigen::Index nc = cage.X.rows();
  const int grid = options.grid;
  // 4096 cells (7e10 nodes in 3D) is past any machine's memory; the limit keeps a typo (--grid 100000) from
  // reaching the size arithmetic at all, the memory check below refuses what this machine cannot hold.
  if (grid < 4 || grid > kMaxHarmonicGrid)
    throw Error("harmonic grid must have between 4 and " + std::to_string(kMaxHarmonicGrid) +
                " cells along the longest cage axis (got " + std::to_string(grid) + ")");
  if (nc < dim + 1 || cage.E.rows() < 1) throw Error("harmonic coordinates need a cage with at least one face");

  // A cached result for the same points, cage and grid.
  const uint64_t key = options.cache_dir.empty() ? 0 : cache_key(P, cage, grid);
  const std::string cache_path = options.cache_dir.empty() ? std::string() : cache_file(options.cache_dir, key);
  if (!cache_path.empty()) {
    Eigen::MatrixXd cached;
    int outside = 0;
    if (load_cache(cache_path, key, P.rows(), nc, cached, outside)) {
      if (outside_count) *outside_count = outside;
      if (progress) progress(1.0);
      return cached;
    }
  }

  const GridLayout layout = layout_grid(cage, grid);
  const int threads = worker_thread_count(options.threads, nc);  // solves one column per cage vertex
  check_memory(layout, grid, P.rows(), nc, threads);
  Level fine = fine_level(layout);

  const CageRaster raster = rasterise_cage(cage, layout, fine);
  if (progress && !progress(0.02)) throw Error("cancelled");
  const std::vector<uint8_t> label = classify_nodes(raster, layout, fine);
  const std::vector<std::vector<BoundaryValue>> boundary_of_vertex =
      boundary_values_per_vertex(cage, layout, fine, label, options.threads);
  const Multigrid mg = build_multigrid(std::move(fine), layout.nlevels, dim);

  PointSamples samples = sample_points(P, cage, layout, mg.levels[0], label, raster.near_elem);
  classify_outside_points(P, cage, options.threads, samples);
  if (progress && !progress(0.05)) throw Error("cancelled");

  Eigen::MatrixXd G = solve_laplace_per_vertex(mg, boundary_of_vertex, samples, P.rows(), threads, progress);
  if (progress && !progress(1.0)) throw Error("cancelled");  // other threads may have solved the last columns

  blend_near_cage(P, cage, samples, options.threads, G);
  clamp_outside_and_normalise(samples, G);
  if (outside_count) *outside_count = samples.outside;
  if (!cache_path.empty()) store_cache(options.cache_dir, cache_path, key, G, samples.outside);
  return G;
}

}  // namespace

std::size_t harmonic_memory_estimate(std::size_t nodes, std::size_t points, std::size_t cage_vertices, int threads) {
  // Per node: label + active flag + nearest element + distance (10 B) and, per thread, the multigrid and
  // CG vectors (~9 doubles at the finest level, +1/7 for the coarse levels) plus the sampling field.
  const double per_node = 10.0 + std::max(1, threads) * (9.0 * 8.0 * 8.0 / 7.0 + 8.0);
  const double per_point = static_cast<double>(cage_vertices) * 8.0 + 8 * 12.0 + 48.0;
  const double total = per_node * static_cast<double>(nodes) + per_point * static_cast<double>(points);
  return total > 1.8e19 ? static_cast<std::size_t>(1.8e19) : static_cast<std::size_t>(total);
}

Eigen::MatrixXd harmonic_coordinates_3d(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV,
                                        const Eigen::MatrixXi& CT, const BindOptions& options,
                                        const ProgressFn& progress, int* outside_count) {
  CageBoundary cage;
  cage.dim = 3;
  cage.X = CV;
  cage.E = CT;
  return harmonic_coordinates(P, cage, options, progress, outside_count);
}

Eigen::MatrixXd harmonic_coordinates_2d(const Eigen::MatrixXd& P, const Cage2D& cage2, const BindOptions& options,
                                        const ProgressFn& progress, int* outside_count) {
  CageBoundary cage;
  cage.dim = 2;
  cage.X = Eigen::MatrixXd::Zero(cage2.P.rows(), 3);
  cage.X.leftCols(2) = cage2.P;
  const size_t n = cage2.loop.size();
  cage.E.resize(static_cast<Eigen::Index>(n), 2);
  for (size_t i = 0; i < n; ++i) cage.E.row(static_cast<Eigen::Index>(i)) << cage2.loop[i], cage2.loop[(i + 1) % n];
  cage.loop = cage2.loop;
  Eigen::MatrixXd P2 = Eigen::MatrixXd::Zero(P.rows(), 3);
  P2.leftCols(2) = P.leftCols(2);
  return harmonic_coordinates(P2, cage, options, progress, outside_count);
}

}  // namespace cw
