// make_box_cage: closed, 2-manifold, consistently outward, encloses the box, expected counts.
#include <gtest/gtest.h>

#include <map>
#include <utility>

#include "core/geometry/box_cage.h"
#include "core/base/error.h"

namespace {

// Signed volume by the divergence theorem over the fan-triangulated faces.
double signed_volume(const cw::Mesh& m) {
  const Eigen::MatrixXi T = cw::triangulate(m.F);
  double v = 0;
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    const Eigen::Vector3d a = m.V.row(T(t, 0)), b = m.V.row(T(t, 1)), c = m.V.row(T(t, 2));
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

const Eigen::AlignedBox3d kBox(Eigen::Vector3d(-1.0, 0.5, 2.0), Eigen::Vector3d(3.0, 1.5, 2.5));

}  // namespace

class BoxCage : public ::testing::TestWithParam<int> {};

TEST_P(BoxCage, CountsMatchTheLatticeSurface) {
  const int n = GetParam();
  const cw::Mesh cage = cw::make_box_cage(kBox, n);
  EXPECT_EQ(cage.V.rows(), (n + 1) * (n + 1) * (n + 1) - (n - 1) * (n - 1) * (n - 1));
  EXPECT_EQ(cage.num_faces(), 6 * n * n);
  for (const auto& f : cage.F) EXPECT_EQ(f.size(), 4u);
  EXPECT_NO_THROW(cw::check_mesh(cage));
}

TEST_P(BoxCage, ClosedManifoldAndConsistentlyOriented) {
  const cw::Mesh cage = cw::make_box_cage(kBox, GetParam());
  std::map<std::pair<int, int>, int> directed;
  for (const auto& f : cage.F)
    for (size_t k = 0; k < f.size(); ++k) ++directed[{f[k], f[(k + 1) % f.size()]}];
  for (const auto& [edge, count] : directed) {
    EXPECT_EQ(count, 1) << "directed edge repeated: faces disagree on orientation";
    auto opposite = directed.find({edge.second, edge.first});
    ASSERT_NE(opposite, directed.end()) << "boundary edge " << edge.first << "-" << edge.second;
    EXPECT_EQ(opposite->second, 1);
  }
  const long edges = static_cast<long>(directed.size()) / 2;
  EXPECT_EQ(cage.V.rows() - edges + cage.num_faces(), 2) << "Euler characteristic of a sphere";
  // Every vertex is used.
  std::vector<int> used(cage.V.rows(), 0);
  for (const auto& f : cage.F)
    for (int i : f) used[i] = 1;
  for (int u : used) EXPECT_EQ(u, 1);
}

TEST_P(BoxCage, OutwardAndEnclosesThePaddedBox) {
  const double padding = 0.05;
  const cw::Mesh cage = cw::make_box_cage(kBox, GetParam(), padding);
  const double pad = padding * kBox.diagonal().norm();
  const Eigen::Vector3d lo = cw::bbox_min(cage.V), hi = cw::bbox_max(cage.V);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(lo[c], kBox.min()[c] - pad, 1e-12);
    EXPECT_NEAR(hi[c], kBox.max()[c] + pad, 1e-12);
  }
  const Eigen::Vector3d size = hi - lo;
  EXPECT_NEAR(signed_volume(cage), size.prod(), 1e-9 * size.prod()) << "positive volume = outward faces";
  // Each face's normal points away from the box centre.
  const Eigen::Vector3d centre = (lo + hi) / 2;
  for (const auto& f : cage.F) {
    const Eigen::Vector3d a = cage.V.row(f[0]), b = cage.V.row(f[1]), c = cage.V.row(f[2]);
    const Eigen::Vector3d n = (b - a).cross(c - a);
    EXPECT_GT(n.dot(a - centre), 0.0);
  }
  // All cage vertices lie on the box surface.
  for (Eigen::Index i = 0; i < cage.V.rows(); ++i) {
    const Eigen::Vector3d p = cage.V.row(i);
    const double to_surface = std::min((p - lo).cwiseAbs().minCoeff(), (hi - p).cwiseAbs().minCoeff());
    EXPECT_LT(to_surface, 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(Subdivisions, BoxCage, ::testing::Values(1, 2, 3, 5));

TEST(BoxCage, FlatBoxStillGetsVolume) {
  const Eigen::AlignedBox3d flat(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 0));
  const cw::Mesh cage = cw::make_box_cage(flat, 2, 0.0);
  EXPECT_GT(signed_volume(cage), 0.0);
}

TEST(BoxCage, RejectsBadInput) {
  EXPECT_THROW(cw::make_box_cage(kBox, 0), cw::Error);
  EXPECT_THROW(cw::make_box_cage(kBox, 1000), cw::Error);
  EXPECT_THROW(cw::make_box_cage(Eigen::AlignedBox3d(), 2), cw::Error);
  EXPECT_THROW(cw::make_box_cage(kBox, 2, -1.0), cw::Error);
}
