// Linear blend skinning: skeleton transforms, bone weights, the W * C form against the direct formula.
#include <gtest/gtest.h>

#include "tests/test_meshes.h"

#include <cmath>
#include <random>

#include "core/base/error.h"
#include "core/animation/linear_blend_skinning.h"

using namespace cw;
using cw_test::make_bar;


static Eigen::Quaterniond about(const Eigen::Vector3d& axis, double degrees) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(degrees * M_PI / 180, axis.normalized()));
}

TEST(Skeleton, BoneChainTransforms) {
  const Skeleton s = make_bone_chain({0, 0, 0}, {0, 0, 3}, 3);
  ASSERT_EQ(s.size(), 3);
  EXPECT_EQ(s.joints[0].name, "bone0");
  EXPECT_EQ(s.joints[2].parent, 1);
  const auto rest = s.rest_transforms();
  EXPECT_LT((rest[2].translation() - Eigen::Vector3d(0, 0, 2)).norm(), 1e-15);
  Eigen::MatrixXd from, to;
  s.rest_segments(from, to);
  EXPECT_LT((to.row(2) - Eigen::RowVector3d(0, 0, 3)).norm(), 1e-15);
  // Rotating the root 90 degrees about x swings every child joint: (0,0,2) -> (0,-2,0).
  std::vector<Eigen::Quaterniond> pose = rest_pose(s);
  pose[0] = about(Eigen::Vector3d::UnitX(), 90);
  const auto posed = s.posed_transforms(pose);
  EXPECT_LT((posed[2].translation() - Eigen::Vector3d(0, -2, 0)).norm(), 1e-12);
  // At rest the skinning transforms are identities.
  for (const auto& M : s.skinning_transforms(rest_pose(s))) EXPECT_LT((M.matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-14);
}

TEST(Skeleton, InvalidSkeletonsAreErrors) {
  EXPECT_THROW(make_bone_chain({0, 0, 0}, {0, 0, 1}, 0), Error);
  EXPECT_THROW(make_bone_chain({0, 0, 0}, {0, 0, 0}, 2), Error);
  Skeleton s = make_bone_chain({0, 0, 0}, {0, 0, 1}, 2);
  s.joints[0].parent = 1;
  EXPECT_THROW(s.validate("skel.json"), Error);
  Skeleton empty;
  EXPECT_THROW(empty.validate(), Error);
  Skeleton t = make_bone_chain({0, 0, 0}, {0, 0, 1}, 2);
  EXPECT_THROW(t.posed_transforms({Eigen::Quaterniond::Identity()}), Error);  // one rotation for two joints
}

TEST(BoneWeights, PartitionOfUnityTopKAndNearestBoneDominates) {
  const Mesh bar = make_bar(30, 8, 0.2, 3.0);
  const Skeleton s = make_bone_chain({0, 0, 0}, {0, 0, 3}, 6);
  BoneWeightOptions options;
  options.smoothing_iterations = 3;
  const Eigen::MatrixXd W = bone_weights(bar.V, bar.F, s, options);
  ASSERT_EQ(W.rows(), bar.V.rows());
  ASSERT_EQ(W.cols(), 6);
  for (Eigen::Index i = 0; i < W.rows(); ++i) {
    EXPECT_NEAR(W.row(i).sum(), 1.0, 1e-12);
    EXPECT_GE(W.row(i).minCoeff(), 0.0);
    EXPECT_LE((W.row(i).array() > 0).count(), 4);
    // The bone whose segment contains the vertex's z gets the largest weight.
    const int own = std::min(5, static_cast<int>(bar.V(i, 2) / 0.5));
    Eigen::Index best;
    W.row(i).maxCoeff(&best);
    if (std::fmod(bar.V(i, 2), 0.5) > 0.05 && std::fmod(bar.V(i, 2), 0.5) < 0.45) EXPECT_EQ(best, own) << i;
  }
  // Without smoothing, inverse distance with power p: w_a / w_b = (d_b / d_a)^p.
  // (A single point has a zero bounding box, so eps = 1e-3 * 1e-12 is negligible.)
  options.smoothing_iterations = 0;
  options.max_influences = 6;
  Eigen::MatrixXd P(1, 3);
  P << 0.2, 0, 0.25;
  const Eigen::MatrixXd Wp = bone_weights(P, {}, s, options);
  const double d0 = 0.2, d1 = std::hypot(0.2, 0.25);  // to segment 0 (z in [0, .5]) and segment 1's start
  EXPECT_NEAR(Wp(0, 0) / Wp(0, 1), std::pow(d1 / d0, 4.0), 1e-6);
  EXPECT_NEAR(Wp.sum(), 1.0, 1e-15);
  EXPECT_THROW(bone_weights(bar.V, bar.F, s, BoneWeightOptions{0.0}), Error);
}

TEST(LinearBlendSkinning, RestPoseGivesTheRestMesh) {
  const Mesh bar = make_bar(20, 8, 0.2, 2.0);
  const Skeleton s = make_bone_chain({0, 0, 0}, {0, 0, 2}, 4);
  const Eigen::MatrixXd W = bone_weights(bar.V, bar.F, s);
  const auto M = s.skinning_transforms(rest_pose(s));
  EXPECT_LT((linear_blend_skinning(bar.V, W, M) - bar.V).cwiseAbs().maxCoeff(), 1e-14);
  const WeightMatrix WM = lbs_weight_matrix(bar.V, W);
  EXPECT_EQ(WM.cols(), 16);
  EXPECT_LT((WM.apply(lbs_controls(M)) - bar.V).cwiseAbs().maxCoeff(), 1e-6 * bbox_diagonal(bar.V));
}

TEST(LinearBlendSkinning, OneRotatedBoneRotatesItsVerticesRigidly) {
  const Mesh bar = make_bar(20, 8, 0.2, 2.0);
  const Skeleton s = make_bone_chain({0, 0, 0}, {0, 0, 2}, 2);
  // Hard weights: z >= 1 belongs to bone 1 only.
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(bar.V.rows(), 2);
  for (Eigen::Index i = 0; i < W.rows(); ++i) W(i, bar.V(i, 2) >= 1.0 ? 1 : 0) = 1;
  std::vector<Eigen::Quaterniond> pose = rest_pose(s);
  pose[1] = about(Eigen::Vector3d(1, 1, 0), 50);
  const auto M = s.skinning_transforms(pose);
  const Eigen::MatrixXd D = linear_blend_skinning(bar.V, W, M);
  const Eigen::Matrix3d R = pose[1].toRotationMatrix();
  const Eigen::Vector3d pivot(0, 0, 1);  // joint 1
  for (Eigen::Index i = 0; i < D.rows(); ++i) {
    const Eigen::Vector3d v = bar.V.row(i).transpose();
    const Eigen::Vector3d expected = W(i, 1) == 1 ? Eigen::Vector3d(pivot + R * (v - pivot)) : v;
    EXPECT_LT((D.row(i).transpose() - expected).norm(), 1e-14) << i;
  }
  // Rigid: distances between bone-1 vertices are preserved.
  EXPECT_NEAR((D.row(bar.V.rows() - 1) - D.row(bar.V.rows() - 5)).norm(),
              (bar.V.row(bar.V.rows() - 1) - bar.V.row(bar.V.rows() - 5)).norm(), 1e-14);
}

TEST(LinearBlendSkinning, WeightMatrixFormEqualsTheDirectFormula) {
  const Mesh bar = make_bar(30, 10, 0.3, 3.0);
  const Skeleton s = make_bone_chain({0, 0, -0.1}, {0, 0, 3.1}, 5);
  BoneWeightOptions options;
  options.smoothing_iterations = 2;
  const Eigen::MatrixXd W = bone_weights(bar.V, bar.F, s, options);
  const WeightMatrix WM = lbs_weight_matrix(bar.V, W);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-60, 60);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<Eigen::Quaterniond> pose;
    for (int b = 0; b < s.size(); ++b)
      pose.push_back(about(Eigen::Vector3d(angle(rng), angle(rng), angle(rng)), angle(rng)));
    const auto M = s.skinning_transforms(pose);
    const Eigen::MatrixXd direct = linear_blend_skinning(bar.V, W, M);
    const Eigen::MatrixXd viaW = WM.apply(lbs_controls(M));
    EXPECT_LT((direct - viaW).cwiseAbs().maxCoeff(), 1e-6 * bbox_diagonal(bar.V));
    EXPECT_GT((direct - bar.V).cwiseAbs().maxCoeff(), 0.1);  // the pose really moves the mesh
  }
  EXPECT_THROW(lbs_weight_matrix(bar.V, W.topRows(3)), Error);
}

TEST(LinearBlendSkinning, ControlsLayout) {
  Eigen::Affine3d M = Eigen::Affine3d::Identity();
  M.linear() << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  M.translation() << 10, 11, 12;
  const Eigen::MatrixXd C = lbs_controls({Eigen::Affine3d::Identity(), M});
  ASSERT_EQ(C.rows(), 8);
  EXPECT_EQ(C(4, 1), 4);   // A^T
  EXPECT_EQ(C(5, 0), 2);
  EXPECT_EQ(C(7, 2), 12);  // t^T
  // Row of W for vertex (x,y,z) with weight 1 on bone 1: [0 0 0 0 x y z 1] * C = (A v + t)^T.
  Eigen::MatrixXd V(1, 3);
  V << 1, -1, 2;
  Eigen::MatrixXd w(1, 2);
  w << 0, 1;
  const Eigen::MatrixXd out = lbs_weight_matrix(V, w).apply(C);
  const Eigen::Vector3d expected = M * Eigen::Vector3d(1, -1, 2);
  EXPECT_LT((out.row(0).transpose() - expected).norm(), 1e-5);
}
