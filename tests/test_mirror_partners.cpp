// Mirror partners (core/geometry/mirror_partners.h): across x, y, z = the bounding-box centre, within
// 1e-6 of the diagonal, on-plane points their own partners.
#include <gtest/gtest.h>

#include <cmath>

#include "core/base/error.h"
#include "core/base/resources.h"
#include "core/geometry/mirror_partners.h"
#include "core/io/mesh_io.h"

TEST(MirrorPartners, TheBarCageIsSymmetricAboutEveryAxis) {
  const cw::Mesh cage = cw::load_mesh(cw::resource_path("assets/bar_cage.obj"));
  const Eigen::MatrixXd& V = cage.V;
  for (int axis = 0; axis < 3; ++axis) {
    const auto partner = cw::mirror_partners(V, axis);
    ASSERT_EQ(partner.size(), size_t(V.rows()));
    EXPECT_EQ(cw::count_mirror_partners(partner), int(V.rows())) << "axis " << axis;
    const double centre = 0.5 * (V.col(axis).minCoeff() + V.col(axis).maxCoeff());
    int on_plane = 0;
    for (Eigen::Index i = 0; i < V.rows(); ++i) {
      const int j = partner[size_t(i)];
      ASSERT_GE(j, 0);
      EXPECT_EQ(partner[size_t(j)], int(i)) << "partners pair up";
      Eigen::Vector3d m = V.row(i).transpose();
      m[axis] = 2 * centre - m[axis];
      EXPECT_LT((V.row(j).transpose() - m).norm(), 1e-9);
      on_plane += j == int(i);
    }
    if (axis == 2) EXPECT_GT(on_plane, 0) << "the bar cage has a ring of vertices at z = 0";
  }
}

TEST(MirrorPartners, ToleranceIsRelativeToTheDiagonalAndTheCentreIsTheBoxs) {
  Eigen::MatrixXd V(6, 3);
  // The box spans x 3..7 (plane x = 5, not x = 0), y 0..2: diagonal sqrt(20).
  V << 3, 0, 0, 7, 0, 0, 5, 2, 0, 6, 1, 0, 4, 1, 0, 6.5, 0.5, 0;
  const double diag = std::sqrt(20.0);
  EXPECT_EQ(cw::mirror_partners(V, 0), (std::vector<int>{1, 0, 2, 4, 3, -1}));
  V(4, 0) = 4 + 0.5e-6 * diag;  // within 1e-6 of the diagonal
  auto p = cw::mirror_partners(V, 0);
  EXPECT_EQ(p[3], 4);
  EXPECT_EQ(p[4], 3);
  V(4, 0) = 4 + 2e-6 * diag;  // beyond it
  p = cw::mirror_partners(V, 0);
  EXPECT_EQ(p[3], -1);
  EXPECT_EQ(p[4], -1);
  EXPECT_EQ(cw::count_mirror_partners(p), 3);
}

TEST(MirrorPartners, BadInput) {
  EXPECT_THROW(cw::mirror_partners(Eigen::MatrixXd::Zero(3, 3), 3), cw::Error);
  Eigen::MatrixXd V = Eigen::MatrixXd::Zero(2, 3);
  V(0, 0) = NAN;
  EXPECT_THROW(cw::mirror_partners(V, 0), cw::Error);
  EXPECT_TRUE(cw::mirror_partners(Eigen::MatrixXd(0, 3), 1).empty());
}
