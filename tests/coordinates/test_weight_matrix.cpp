// WeightMatrix: dense/sparse storage, top-K truncation with renormalisation, apply() against the
// naive product (float SIMD path, far-from-origin controls, both SIMD levels), memory accounting,
// and the top-K deformation error measure.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <mutex>
#include <random>
#include <vector>

#include "core/base/error.h"
#include "core/weights/huge_pages.h"
#include "core/weights/weight_matrix.h"
#include "tests/test_util.h"

namespace {

using Eigen::MatrixXd;

// Random rows that sum to 1 with a few dominant entries (like coordinates), some negative.
MatrixXd random_weights(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.05, 1.0);
  MatrixXd W(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) W(i, j) = std::pow(std::max(0.0, u(rng)), 6) - 0.002;
    W.row(i) /= W.row(i).sum();
  }
  return W;
}

MatrixXd random_controls(int n, unsigned seed, double offset = 0.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  MatrixXd C(n, 3);
  for (int i = 0; i < C.size(); ++i) C.data()[i] = u(rng) + offset;
  return C;
}

double extent(const MatrixXd& P) { return (P.colwise().maxCoeff() - P.colwise().minCoeff()).norm(); }

TEST(WeightMatrix, DenseApplyMatchesNaiveProduct) {
  // sizes that exercise the row blocks (256), the 4-column steps and both tails
  for (auto [rows, cols] : {std::pair{1, 1}, {7, 5}, {300, 13}, {1000, 150}, {2500, 37}}) {
    const MatrixXd Wd = random_weights(rows, cols, rows + cols);
    const cw::WeightMatrix W = cw::WeightMatrix::from_dense(Wd);
    for (double offset : {0.0, 1e5}) {
      const MatrixXd C = random_controls(cols, 3, offset);
      const MatrixXd naive = Wd * C;
      const MatrixXd out = W.apply(C);
      ASSERT_EQ(out.rows(), rows);
      ASSERT_EQ(out.cols(), 3);
      // float path: error relative to the extent of C, independent of the offset
      EXPECT_LE((out - naive).cwiseAbs().maxCoeff(), 2e-6 * extent(C)) << rows << "x" << cols << " offset " << offset;
      EXPECT_LE((W.apply_exact(C) - naive).cwiseAbs().maxCoeff(), 1e-12 * (1 + std::abs(offset)));
    }
  }
}

TEST(WeightMatrix, BaselineSimdApplyMatches) {
  const MatrixXd Wd = random_weights(777, 61, 4);
  const cw::WeightMatrix W = cw::WeightMatrix::from_dense(Wd);
  const MatrixXd C = random_controls(61, 5);
  cw::set_simd_baseline_only(true);
  const MatrixXd a = W.apply(C);
  cw::set_simd_baseline_only(false);
  EXPECT_LE((a - Wd * C).cwiseAbs().maxCoeff(), 2e-6 * extent(C));
}

TEST(WeightMatrix, ApplyWithOtherColumnCounts) {
  const MatrixXd Wd = random_weights(50, 9, 6);
  const cw::WeightMatrix W = cw::WeightMatrix::from_dense(Wd);
  MatrixXd C = MatrixXd::Random(9, 5);
  EXPECT_LE((W.apply(C) - Wd * C).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_THROW(W.apply(MatrixXd::Zero(8, 3)), cw::Error);
}

TEST(WeightMatrix, TopKAtLeastColsEqualsDense) {
  const MatrixXd Wd = random_weights(40, 12, 7);
  const cw::WeightMatrix W = cw::WeightMatrix::from_dense(Wd);
  for (int K : {12, 13, 100}) {
    const cw::WeightMatrix T = W.top_k(K);
    EXPECT_EQ(T.to_dense(), Wd);
    const cw::TopKError e = cw::topk_error(W, T, random_controls(12, 8));
    EXPECT_EQ(e.max_relative, 0.0);
    EXPECT_EQ(e.rms_relative, 0.0);
  }
  EXPECT_THROW(W.top_k(0), cw::Error);
}

TEST(WeightMatrix, TopKKeepsLargestAndRenormalises) {
  const MatrixXd Wd = random_weights(200, 30, 9);
  const cw::WeightMatrix W = cw::WeightMatrix::from_dense(Wd);
  for (int K : {1, 4, 8}) {
    const cw::WeightMatrix T = W.top_k(K);
    ASSERT_TRUE(T.is_sparse());
    const MatrixXd D = T.to_dense();
    for (int i = 0; i < Wd.rows(); ++i) {
      EXPECT_NEAR(D.row(i).sum(), 1.0, 1e-12);  // partition of unity kept
      // exactly the K largest |w| survive, all scaled by the same factor
      std::vector<double> mags(Wd.cols());
      for (int j = 0; j < Wd.cols(); ++j) mags[j] = std::abs(Wd(i, j));
      std::vector<double> sorted = mags;
      std::sort(sorted.rbegin(), sorted.rend());
      const double threshold = sorted[K - 1];
      int kept = 0;
      double kept_sum = 0;
      for (int j = 0; j < Wd.cols(); ++j)
        if (mags[j] >= threshold) kept_sum += Wd(i, j);
      for (int j = 0; j < Wd.cols(); ++j) {
        if (D(i, j) != 0.0) {
          ++kept;
          EXPECT_GE(mags[j], threshold);
          EXPECT_NEAR(D(i, j), Wd(i, j) / kept_sum, 1e-12);
        }
      }
      EXPECT_EQ(kept, K);
    }
    // without renormalisation the kept weights are unchanged
    const MatrixXd raw = W.top_k(K, false).to_dense();
    for (int i = 0; i < raw.size(); ++i)
      if (raw.data()[i] != 0.0) EXPECT_EQ(raw.data()[i], Wd.data()[i]);
  }
}

// Row i of W's top-K without renormalisation, written out: the K largest nonzero |w|, the lower
// column first among equal magnitudes.
Eigen::RowVectorXd expected_top_k_row(const MatrixXd& Wd, int i, int K) {
  std::vector<int> order(static_cast<size_t>(Wd.cols()));
  for (int j = 0; j < Wd.cols(); ++j) order[static_cast<size_t>(j)] = j;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return std::abs(Wd(i, a)) > std::abs(Wd(i, b)); });
  Eigen::RowVectorXd expect = Eigen::RowVectorXd::Zero(Wd.cols());
  for (int k = 0, kept = 0; k < Wd.cols() && kept < K; ++k)
    if (Wd(i, order[static_cast<size_t>(k)]) != 0.0) expect(order[static_cast<size_t>(k)]) = Wd(i, order[static_cast<size_t>(k)]), ++kept;
  return expect;
}

// The editor's drag weights: the moved controls' columns, each weight kept where it is among its
// row's K largest, equal the same columns of top_k(K) without renormalisation (no ties in random
// weights), for the double, the single-precision and the sparse storage; bad input is refused.
TEST(WeightMatrix, ColumnsAtLeastTheRowsKthMagnitudeAreTopKColumns) {
  MatrixXd Wd = random_weights(300, 40, 21);
  Wd.row(7).setZero();
  Wd(7, 3) = 0.5;  // fewer than K non-zero weights: floor 0, the non-zero one kept
  const std::vector<Eigen::Index> cols = {3, 17, 39};
  for (const cw::WeightMatrix& W : {cw::WeightMatrix::from_dense(Wd), cw::WeightMatrix::from_dense(Wd).single_precision(),
                                    cw::WeightMatrix::from_sparse(Wd.sparseView())}) {
    const MatrixXd stored = W.to_dense();
    const int K = 6;
    const Eigen::VectorXf floor = W.row_kth_magnitudes(K);
    ASSERT_EQ(floor.size(), Wd.rows());
    EXPECT_EQ(floor(7), 0.0f);
    const MatrixXd top = W.top_k(K, false).to_dense();
    const MatrixXd S = MatrixXd(W.columns_at_least(cols, floor));
    ASSERT_EQ(S.rows(), Wd.rows());
    ASSERT_EQ(S.cols(), 3);
    for (size_t k = 0; k < cols.size(); ++k)
      for (int i = 0; i < Wd.rows(); ++i) EXPECT_EQ(S(i, Eigen::Index(k)), top(i, cols[k])) << "row " << i << " column " << cols[k];
    EXPECT_EQ(S(7, 0), stored(7, 3));
    EXPECT_THROW(W.columns_at_least({40}, floor), cw::Error);
    EXPECT_THROW(W.columns_at_least(cols, Eigen::VectorXf::Zero(3)), cw::Error);
    EXPECT_THROW(W.row_kth_magnitudes(0), cw::Error);
  }
}

// A moved sparse W keeps its arrays: no copy of the weights on the editor's way from top_k to the
// renderer (Eigen 3.4's SparseMatrix would copy on move).
TEST(WeightMatrix, SparseWeightsMoveWithoutCopying) {
  cw::WeightMatrix W = cw::WeightMatrix::from_sparse(MatrixXd::Random(50, 8).sparseView());
  const double* values = W.sparse().valuePtr();
  const cw::WeightMatrix moved(std::move(W));
  EXPECT_EQ(moved.sparse().valuePtr(), values);
  cw::WeightMatrix assigned;
  assigned = cw::WeightMatrix(moved.top_k(3));
  const double* kept = assigned.sparse().valuePtr();
  const auto shared = std::make_shared<const cw::WeightMatrix>(std::move(assigned));
  EXPECT_EQ(shared->sparse().valuePtr(), kept);
  EXPECT_EQ(shared->to_dense(), moved.top_k(3).to_dense());
}

// Rows with fewer nonzero weights than K (none at all, too) keep what they have: the result's rows are
// closed up in its compressed storage, columns increasing within each row, on the threaded path.
TEST(WeightMatrix, TopKRowsWithFewerThanKWeights) {
  const int rows = 8000, cols = 40, K = 6;
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> count(0, K + 2), column(0, cols - 1);
  std::uniform_real_distribution<double> value(-1.0, 1.0);
  MatrixXd Wd = MatrixXd::Zero(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int k = count(rng); k > 0; --k) Wd(i, column(rng)) = value(rng);
  const cw::WeightMatrix dense = cw::WeightMatrix::from_dense(Wd);
  const cw::WeightMatrix sparse = cw::WeightMatrix::from_sparse(Wd.sparseView());
  for (const cw::WeightMatrix* W : {&dense, &sparse}) {
    const cw::WeightMatrix T = W->top_k(K, false);
    ASSERT_TRUE(T.is_sparse());
    const MatrixXd got = T.to_dense();
    long long nonzeros = 0;
    for (int i = 0; i < rows; ++i) {
      const Eigen::RowVectorXd expect = expected_top_k_row(Wd, i, K);
      nonzeros += (expect.array() != 0.0).count();
      ASSERT_EQ(got.row(i), expect) << "row " << i << (W == &dense ? " (dense)" : " (sparse)");
      int previous = -1;
      for (cw::SparseRowMatrix::InnerIterator it(T.sparse(), i); it; ++it) {
        ASSERT_GT(it.col(), previous) << "row " << i;
        previous = static_cast<int>(it.col());
      }
    }
    EXPECT_EQ(T.sparse().nonZeros(), nonzeros);
    const MatrixXd C = MatrixXd::Random(cols, 3);
    EXPECT_LT((T.apply(C) - got * C).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// Ties: magnitudes from a few levels (and both signs), so many rows have ties at the K-th largest;
// the lowest columns win them. Big enough for the multithreaded path, dense and sparse input.
TEST(WeightMatrix, TopKBreaksTiesByColumnOnEveryThreadSplit) {
  const int rows = 3000, cols = 120, K = 7;
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> level(0, 5), sign(0, 1);
  MatrixXd Wd(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) Wd(i, j) = (sign(rng) ? 1.0 : -1.0) * 0.25 * level(rng);
  const cw::WeightMatrix dense = cw::WeightMatrix::from_dense(Wd);
  const cw::WeightMatrix sparse = cw::WeightMatrix::from_sparse(Wd.sparseView());
  for (const cw::WeightMatrix* W : {&dense, &sparse}) {
    const MatrixXd got = W->top_k(K, false).to_dense();
    for (int i = 0; i < rows; ++i) {
      ASSERT_EQ(got.row(i), expected_top_k_row(Wd, i, K)) << "row " << i << (W == &dense ? " (dense)" : " (sparse)");
    }
  }
}

TEST(WeightMatrix, TopKAffineColumnsOnly) {
  // first 6 columns affine (sum to 1), last 4 are non-affine terms that must stay unscaled
  MatrixXd Wd(3, 10);
  Wd << 0.5, 0.3, 0.1, 0.05, 0.03, 0.02, 0.9, -0.8, 0.01, 0.001,  //
      0.2, 0.2, 0.2, 0.2, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0,            //
      1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.4, 0.3, 0.2, 0.1;
  const MatrixXd D = cw::WeightMatrix::from_dense(Wd).top_k(4, true, 6).to_dense();
  // row 0 keeps 0.9, -0.8, 0.5, 0.3: affine part rescaled to sum 1, the others as they were
  EXPECT_NEAR(D(0, 0), 0.5 / 0.8, 1e-12);
  EXPECT_NEAR(D(0, 1), 0.3 / 0.8, 1e-12);
  EXPECT_EQ(D(0, 6), 0.9);
  EXPECT_EQ(D(0, 7), -0.8);
  EXPECT_NEAR(D.row(1).head(6).sum(), 1.0, 1e-12);
  EXPECT_NEAR(D(2, 0), 1.0, 1e-12);
}

TEST(WeightMatrix, TopKOfSparseAndSparseApply) {
  const MatrixXd Wd = random_weights(120, 40, 10);
  const cw::WeightMatrix T16 = cw::WeightMatrix::from_dense(Wd).top_k(16);
  const cw::WeightMatrix T4 = T16.top_k(4);
  const cw::WeightMatrix direct = cw::WeightMatrix::from_dense(Wd).top_k(4);
  EXPECT_LE((T4.to_dense() - direct.to_dense()).cwiseAbs().maxCoeff(), 1e-12);
  const MatrixXd C = random_controls(40, 11);
  EXPECT_LE((T16.apply(C) - T16.to_dense() * C).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(WeightMatrix, TopKErrorMeasuresDeformationDifference) {
  const MatrixXd Wd = random_weights(300, 50, 12);
  const cw::WeightMatrix W = cw::WeightMatrix::from_dense(Wd);
  const MatrixXd C = random_controls(50, 13);
  const cw::WeightMatrix T = W.top_k(3);
  const cw::TopKError e = cw::topk_error(W, T, C);
  const MatrixXd A = Wd * C, B = T.to_dense() * C;
  const Eigen::VectorXd dist = (B - A).rowwise().norm();
  const double diag = extent(A);
  EXPECT_NEAR(e.max_relative, dist.maxCoeff() / diag, 1e-12);
  EXPECT_NEAR(e.rms_relative, std::sqrt(dist.squaredNorm() / dist.size()) / diag, 1e-12);
  EXPECT_GT(e.max_relative, 0.0);
  EXPECT_LE(e.rms_relative, e.max_relative);
  EXPECT_LT(cw::topk_error(W, W.top_k(20), C).rms_relative, e.rms_relative);
  EXPECT_THROW(cw::topk_error(W, cw::WeightMatrix::from_dense(random_weights(10, 50, 1)), C), cw::Error);
}

TEST(WeightMatrix, MemoryBytes) {
  const int rows = 1000, cols = 64;
  const cw::WeightMatrix W = cw::WeightMatrix::from_dense(random_weights(rows, cols, 14));
  const size_t dense_weights = size_t(rows) * cols * sizeof(double);
  EXPECT_GE(W.memory_bytes(), dense_weights);
  EXPECT_LE(W.memory_bytes(), dense_weights * 2);  // + float copy + row sums
  const cw::WeightMatrix T = W.top_k(8);
  EXPECT_EQ(T.sparse().nonZeros(), rows * 8);
  EXPECT_GE(T.memory_bytes(), size_t(rows) * 8 * (sizeof(double) + sizeof(int)));
  EXPECT_LE(T.memory_bytes(), size_t(rows) * 8 * (sizeof(double) + sizeof(int)) + (rows + 1) * sizeof(int) + 64);
  EXPECT_LT(T.memory_bytes(), W.memory_bytes() / 5);
  EXPECT_EQ(cw::WeightMatrix().memory_bytes(), 0u);
  EXPECT_TRUE(cw::WeightMatrix().empty());
}

TEST(WeightMatrix, LargeApplyIsMultithreadedAndExact) {
  // big enough to take the threaded path (> 2e5 multiply-adds)
  const MatrixXd Wd = random_weights(5000, 150, 15);
  const cw::WeightMatrix W = cw::WeightMatrix::from_dense(Wd);
  const MatrixXd C = random_controls(150, 16, 3.0);
  MatrixXd out(1, 1);
  W.apply(C, out);  // resizes
  EXPECT_LE((out - Wd * C).cwiseAbs().maxCoeff(), 2e-6 * extent(C));
}

// from_dense_rows hands out row blocks that cover every row exactly once, on one thread or several,
// and gives the matrix from_dense gives for the same weights: same doubles, and (through apply, which
// runs on the float copy and the row sums) the same float copy and row sums, bit for bit.
TEST(WeightMatrix, DenseRowFillMatchesFromDense) {
  // odd row counts (SIMD and block tails), threaded sizes (> 2e5 entries), a wide matrix (smaller blocks)
  for (auto [rows_, cols_] : {std::pair{1, 1}, {7, 5}, {3001, 129}, {5003, 124}, {1001, 1000}}) {
    const int rows = rows_, cols = cols_;  // structured bindings cannot be captured by lambdas in C++17
    const MatrixXd Wd = random_weights(rows, cols, rows + 3 * cols);
    const cw::WeightMatrix reference = cw::WeightMatrix::from_dense(Wd);
    const MatrixXd C = random_controls(cols, 17, 10.0);
    const MatrixXd expected = reference.apply(C);
    for (int threads : {0, 1, 2}) {
      std::mutex mutex;
      std::vector<int> written(static_cast<size_t>(rows), 0);
      const cw::WeightMatrix W = cw::WeightMatrix::from_dense_rows(
          rows, cols,
          [&](Eigen::Index begin, Eigen::Index end, double* out) {
            for (Eigen::Index j = 0; j < cols; ++j)
              for (Eigen::Index i = begin; i < end; ++i) out[j * rows + i] = Wd(i, j);
            std::lock_guard<std::mutex> lock(mutex);
            for (Eigen::Index i = begin; i < end; ++i) ++written[static_cast<size_t>(i)];
          },
          threads);
      const std::string what =
          std::to_string(rows) + "x" + std::to_string(cols) + " threads " + std::to_string(threads);
      EXPECT_EQ(std::count(written.begin(), written.end(), 1), rows) << what;
      ASSERT_FALSE(W.is_sparse());
      ASSERT_EQ(W.rows(), rows);
      ASSERT_EQ(W.cols(), cols);
      EXPECT_EQ((W.dense() - Wd).cwiseAbs().maxCoeff(), 0.0) << what;
      EXPECT_EQ((W.apply(C) - expected).cwiseAbs().maxCoeff(), 0.0) << what;
      EXPECT_EQ(W.memory_bytes(), reference.memory_bytes()) << what;
    }
  }
}

TEST(WeightMatrix, DenseRowFillEdgeCasesAndBadInput) {
  int calls = 0;
  const cw::WeightMatrix none =
      cw::WeightMatrix::from_dense_rows(0, 4, [&](Eigen::Index, Eigen::Index, double*) { ++calls; });
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(none.cols(), 4);
  EXPECT_EQ(none.apply(MatrixXd::Zero(4, 3)).rows(), 0);
  EXPECT_EQ(calls, 0);
  const auto fill = [](Eigen::Index, Eigen::Index, double*) {};
  EXPECT_EQ(cw_test::error_of([&] { cw::WeightMatrix::from_dense_rows(-1, 3, fill); }),
            "weight matrix: negative size -1 x 3");
  EXPECT_EQ(cw_test::error_of([] { cw::WeightMatrix::from_dense_rows(3, 3, nullptr); }),
            "weight matrix: no fill function for the dense rows");
}

// Huge-page advice is only given for buffers of at least two huge pages and never changes contents.
TEST(HugePages, AdviceOnlyForBigBuffersAndKeepsData) {
  std::vector<double> small(1000, 1.5);
  EXPECT_FALSE(cw::advise_huge_pages(small.data(), small.size() * sizeof(double)));
  EXPECT_FALSE(cw::advise_huge_pages(nullptr, size_t(64) << 20));
  std::vector<double> big(size_t(1) << 20, 2.5);  // 8 MiB, already written
  const bool advised = cw::advise_huge_pages(big.data(), big.size() * sizeof(double));
#if defined(__linux__)
  if (std::filesystem::exists("/sys/kernel/mm/transparent_hugepage/enabled")) {
    EXPECT_TRUE(advised);
  }
#endif
  (void)advised;
  EXPECT_EQ(std::count(big.begin(), big.end(), 2.5), static_cast<long>(big.size()));
  EXPECT_EQ(std::count(small.begin(), small.end(), 1.5), 1000);
}

}  // namespace
