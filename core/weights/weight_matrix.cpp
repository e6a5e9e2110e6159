#include "core/weights/weight_matrix.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <thread>

#include "core/base/error.h"
#include "core/base/thread_count.h"
#include "core/weights/huge_pages.h"

// SIMD helpers pass 32-byte vectors between always-inlined functions (see mean_value_coordinates.cpp).
#pragma GCC diagnostic ignored "-Wpsabi"

namespace cw {
namespace {

// Runs fn(begin, end) over [0, n) split evenly over `max_threads` threads (0 = the hardware threads)
// when the work is big enough to amortise starting them (a thread start costs ~20 us; 1e5
// multiply-adds cost about as much).
template <class Fn>
void split_rows(Eigen::Index n, double work, Fn&& fn, int max_threads = 0) {
  const int threads = work > 2e5 ? worker_thread_count(max_threads, n / 64) : 1;
  if (threads <= 1) {
    fn(Eigen::Index(0), n);
    return;
  }
  // Block boundaries on multiples of 64 rows keep each thread's output cache lines its own.
  const Eigen::Index per = ((n + threads - 1) / threads + 63) / 64 * 64;
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) {
    const Eigen::Index b = std::min(n, t * per), e = std::min(n, (t + 1) * per);
    if (b < e) pool.emplace_back([&fn, b, e] { fn(b, e); });
  }
  fn(Eigen::Index(0), std::min(n, per));
  for (auto& th : pool) th.join();
}

// Calls row(i, weights) for each row i in [begin, end); weights(fn) calls fn(j, w_ij) for the row's
// stored weights in increasing j (dense W: the non-zero ones). Dense W is column-major: rows are read
// from row-major copies of 64-row blocks (a row read in place touches one cache line per weight).
template <class Row>
void for_each_row(const WeightMatrix& W, Eigen::Index begin, Eigen::Index end, Row&& row) {
  constexpr Eigen::Index kBlock = 64;
  const Eigen::Index nc = W.cols();
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> block;
  for (Eigen::Index i = begin; i < end; ++i) {
    if (W.is_sparse()) {
      row(i, [&](auto&& fn) {
        for (SparseRowMatrix::InnerIterator it(W.sparse(), i); it; ++it) fn(Eigen::Index(it.col()), it.value());
      });
      continue;
    }
    if ((i - begin) % kBlock == 0) {
      const Eigen::Index len = std::min(kBlock, end - i);
      if (W.dense().size())
        block = W.dense().middleRows(i, len);
      else
        block = W.dense_float().middleRows(i, len).cast<double>();
    }
    const double* weights = block.data() + ((i - begin) % kBlock) * nc;
    row(i, [&](auto&& fn) {
      for (Eigen::Index j = 0; j < nc; ++j)
        if (weights[j] != 0.0) fn(j, weights[j]);
    });
  }
}

template <int L>
struct FloatLanes {
  typedef float F __attribute__((vector_size(4 * L)));
};

// out rows [b, e) (+= offset) of W (column-major float, leading dimension ld) times C given as three
// float columns. Rows go in blocks whose three accumulators stay in L1; four columns of W are consumed
// per pass over a block so each accumulator load/store is shared by 12 multiply-adds.
template <int L>
__attribute__((always_inline)) inline void dense_apply_float(const float* W, Eigen::Index ld, Eigen::Index cols,
                                                             const float* Cx, const float* Cy, const float* Cz,
                                                             Eigen::Index b, Eigen::Index e, double* out,
                                                             const double* row_sums, const double c0[3]) {
  typedef typename FloatLanes<L>::F F;
  constexpr int kBlock = 256;
  alignas(64) float acc[3][kBlock];
  for (Eigen::Index b0 = b; b0 < e; b0 += kBlock) {
    const Eigen::Index len = std::min<Eigen::Index>(kBlock, e - b0);
    const Eigen::Index nvec = len / L;
    std::memset(acc, 0, sizeof acc);
    Eigen::Index j = 0;
    for (; j + 4 <= cols; j += 4) {
      const float* w0 = W + j * ld + b0;
      const float* w1 = w0 + ld;
      const float* w2 = w1 + ld;
      const float* w3 = w2 + ld;
      for (Eigen::Index v = 0; v < nvec; ++v) {
        F a0, a1, a2, x0, x1, x2, x3;
        std::memcpy(&a0, &acc[0][v * L], sizeof(F));
        std::memcpy(&a1, &acc[1][v * L], sizeof(F));
        std::memcpy(&a2, &acc[2][v * L], sizeof(F));
        std::memcpy(&x0, w0 + v * L, sizeof(F));
        std::memcpy(&x1, w1 + v * L, sizeof(F));
        std::memcpy(&x2, w2 + v * L, sizeof(F));
        std::memcpy(&x3, w3 + v * L, sizeof(F));
        a0 += x0 * Cx[j] + x1 * Cx[j + 1] + x2 * Cx[j + 2] + x3 * Cx[j + 3];
        a1 += x0 * Cy[j] + x1 * Cy[j + 1] + x2 * Cy[j + 2] + x3 * Cy[j + 3];
        a2 += x0 * Cz[j] + x1 * Cz[j + 1] + x2 * Cz[j + 2] + x3 * Cz[j + 3];
        std::memcpy(&acc[0][v * L], &a0, sizeof(F));
        std::memcpy(&acc[1][v * L], &a1, sizeof(F));
        std::memcpy(&acc[2][v * L], &a2, sizeof(F));
      }
      for (Eigen::Index r = nvec * L; r < len; ++r) {
        const float x0 = w0[r], x1 = w1[r], x2 = w2[r], x3 = w3[r];
        acc[0][r] += x0 * Cx[j] + x1 * Cx[j + 1] + x2 * Cx[j + 2] + x3 * Cx[j + 3];
        acc[1][r] += x0 * Cy[j] + x1 * Cy[j + 1] + x2 * Cy[j + 2] + x3 * Cy[j + 3];
        acc[2][r] += x0 * Cz[j] + x1 * Cz[j + 1] + x2 * Cz[j + 2] + x3 * Cz[j + 3];
      }
    }
    for (; j < cols; ++j) {
      const float* w0 = W + j * ld + b0;
      for (Eigen::Index r = 0; r < len; ++r) {
        acc[0][r] += w0[r] * Cx[j];
        acc[1][r] += w0[r] * Cy[j];
        acc[2][r] += w0[r] * Cz[j];
      }
    }
    const Eigen::Index rows = ld;
    for (int c = 0; c < 3; ++c)
      for (Eigen::Index r = 0; r < len; ++r)
        out[c * rows + b0 + r] = static_cast<double>(acc[c][r]) + row_sums[b0 + r] * c0[c];
  }
}

void dense_apply_float_sse(const float* W, Eigen::Index ld, Eigen::Index cols, const float* Cx, const float* Cy,
                           const float* Cz, Eigen::Index b, Eigen::Index e, double* out, const double* row_sums,
                           const double c0[3]) {
  dense_apply_float<4>(W, ld, cols, Cx, Cy, Cz, b, e, out, row_sums, c0);
}
__attribute__((target("avx2,fma"))) void dense_apply_float_avx2(const float* W, Eigen::Index ld, Eigen::Index cols,
                                                                const float* Cx, const float* Cy, const float* Cz,
                                                                Eigen::Index b, Eigen::Index e, double* out,
                                                                const double* row_sums, const double c0[3]) {
  dense_apply_float<8>(W, ld, cols, Cx, Cy, Cz, b, e, out, row_sums, c0);
}

std::atomic<bool> g_baseline_only{false};

// Rows per block of the float copy and row sums: the block's doubles (~1 MiB at most) are still in
// L2 when the row sums read them again. Multiples of 64 rows keep block starts aligned.
Eigen::Index copy_block_rows(Eigen::Index cols) {
  const Eigen::Index fit = (Eigen::Index(1) << 20) / (8 * std::max<Eigen::Index>(cols, 1)) / 64 * 64;
  return std::clamp<Eigen::Index>(fit, 64, 512);
}

void check_controls(const WeightMatrix& W, const Eigen::MatrixXd& C) {
  if (C.rows() != W.cols())
    throw Error("control matrix has " + std::to_string(C.rows()) + " rows but the weight matrix has " +
                std::to_string(W.cols()) + " columns");
}

}  // namespace

bool simd_avx2_enabled() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has && !g_baseline_only.load(std::memory_order_relaxed);
}
void set_simd_baseline_only(bool baseline_only) { g_baseline_only = baseline_only; }

void WeightMatrix::allocate_dense_copies() {
  // Uninitialised: the threads of copy_dense_rows do the first touch, on huge pages where possible
  // (a 100k x 129 float copy is ~13k page faults in 4 KiB pages).
  Df_.resize(rows_ * cols_);
  advise_huge_pages(Df_.data(), static_cast<std::size_t>(Df_.size()) * sizeof(float));
  row_sums_.resize(rows_);
}

void WeightMatrix::copy_dense_rows(const double* src, Eigen::Index ld, Eigen::Index b, Eigen::Index e) {
  const Eigen::Index block = copy_block_rows(cols_);
  for (Eigen::Index b0 = b; b0 < e; b0 += block) {
    const Eigen::Index len = std::min(block, e - b0);
    const double* first = src + (b0 - b);
    for (Eigen::Index j = 0; j < cols_; ++j) {
      const double* from = first + j * ld;
      float* dst = Df_.data() + j * rows_ + b0;
      for (Eigen::Index i = 0; i < len; ++i) dst[i] = static_cast<float>(from[i]);
    }
    // Left to right along each row, whatever the block: the same sums for every way W is built.
    double* sums = row_sums_.data() + b0;
    std::fill(sums, sums + len, 0.0);
    for (Eigen::Index j = 0; j < cols_; ++j)
      for (Eigen::Index i = 0; i < len; ++i) sums[i] += first[j * ld + i];
  }
}

Eigen::MatrixXd WeightMatrix::float_rows(Eigen::Index b, Eigen::Index e) const {
  return dense_float().middleRows(b, e - b).cast<double>();
}

WeightMatrix WeightMatrix::from_dense(Eigen::MatrixXd W) {
  WeightMatrix m;
  m.sparse_ = false;
  m.rows_ = W.rows();
  m.cols_ = W.cols();
  m.D_ = std::move(W);
  // Float copy and row sums over row blocks in parallel, one read of W: for a 100k x 129 matrix this
  // pass is as costly as many binds themselves, mostly first-touch page faults on the float copy.
  m.allocate_dense_copies();
  split_rows(m.rows_, static_cast<double>(m.D_.size()), [&m](Eigen::Index b, Eigen::Index e) {
    m.copy_dense_rows(m.D_.data() + b, m.rows_, b, e);
  });
  return m;
}

WeightMatrix WeightMatrix::from_dense_rows(Eigen::Index rows, Eigen::Index cols, const DenseRowFill& fill,
                                           int threads) {
  if (rows < 0 || cols < 0)
    throw Error("weight matrix: negative size " + std::to_string(rows) + " x " + std::to_string(cols));
  if (!fill) throw Error("weight matrix: no fill function for the dense rows");
  if (threads < 0) throw Error("weight matrix: threads must be 0 (all hardware threads) or positive");
  WeightMatrix m;
  m.sparse_ = false;
  m.rows_ = rows;
  m.cols_ = cols;
  m.D_.resize(rows, cols);  // uninitialised; fill does the first touch
  advise_huge_pages(m.D_.data(), static_cast<std::size_t>(m.D_.size()) * sizeof(double));
  m.allocate_dense_copies();
  const Eigen::Index block = copy_block_rows(cols);
  split_rows(
      rows, static_cast<double>(m.D_.size()),
      [&m, &fill, block](Eigen::Index b, Eigen::Index e) {
        for (Eigen::Index b0 = b; b0 < e; b0 += block) {
          const Eigen::Index e0 = std::min(e, b0 + block);
          fill(b0, e0, m.D_.data());
          m.copy_dense_rows(m.D_.data() + b0, m.rows_, b0, e0);
        }
      },
      threads);
  return m;
}

WeightMatrix WeightMatrix::single_precision_from_blocks(Eigen::Index rows, Eigen::Index cols,
                                                        const DenseRowBlock& block, Eigen::Index block_rows,
                                                        int threads, const std::function<bool(double)>& progress) {
  if (rows < 0 || cols < 0)
    throw Error("weight matrix: negative size " + std::to_string(rows) + " x " + std::to_string(cols));
  if (!block) throw Error("weight matrix: no function for the dense row blocks");
  if (block_rows < 1) throw Error("weight matrix: row blocks need at least one row");
  WeightMatrix m;
  m.sparse_ = false;
  m.rows_ = rows;
  m.cols_ = cols;
  m.allocate_dense_copies();
  parallel_chunks(rows, threads, block_rows, progress, [&](long long b, long long e, int) {
    const Eigen::MatrixXd B = block(b, e);
    if (B.rows() != e - b || B.cols() != cols)
      throw Error("weight matrix: a row block is " + std::to_string(B.rows()) + " x " + std::to_string(B.cols()) +
                  ", expected " + std::to_string(e - b) + " x " + std::to_string(cols));
    m.copy_dense_rows(B.data(), B.rows(), b, e);
  });
  return m;
}

WeightMatrix WeightMatrix::single_precision() const {
  if (sparse_ || is_single_precision()) return *this;
  WeightMatrix m;
  m.rows_ = rows_;
  m.cols_ = cols_;
  m.Df_ = Df_;
  m.row_sums_ = row_sums_;
  return m;
}

Eigen::VectorXd WeightMatrix::column(Eigen::Index j) const {
  if (j < 0 || j >= cols()) throw Error("weight matrix: no column " + std::to_string(j));
  if (sparse_) return Eigen::VectorXd(S_.col(j));
  if (D_.size()) return D_.col(j);
  return dense_float().col(j).cast<double>();
}

Eigen::VectorXf WeightMatrix::row_kth_magnitudes(int K) const {
  if (K <= 0) throw Error("top-K: K must be at least 1 (got " + std::to_string(K) + ")");
  const Eigen::Index n = rows(), nc = cols();
  Eigen::VectorXf kth = Eigen::VectorXf::Zero(n);
  split_rows(n, static_cast<double>(n) * static_cast<double>(nc), [&](Eigen::Index begin, Eigen::Index end) {
    std::vector<double> magnitudes;
    magnitudes.reserve(static_cast<size_t>(sparse_ ? 16 : nc));
    const auto take = [&](Eigen::Index i) {
      if (magnitudes.size() < static_cast<size_t>(K)) return;
      std::nth_element(magnitudes.begin(), magnitudes.begin() + (K - 1), magnitudes.end(), std::greater<double>());
      // Rounded toward zero, so every one of the K largest stays at or above it.
      const double m = magnitudes[static_cast<size_t>(K - 1)];
      float f = static_cast<float>(m);
      if (static_cast<double>(f) > m) f = std::nextafter(f, 0.0f);
      kth(i) = f;
    };
    for_each_row(*this, begin, end, [&](Eigen::Index i, auto&& weights) {
      magnitudes.clear();
      weights([&](Eigen::Index, double w) {
        if (w != 0.0) magnitudes.push_back(std::abs(w));
      });
      take(i);
    });
  });
  return kth;
}

SparseRowMatrix WeightMatrix::columns_at_least(const std::vector<Eigen::Index>& cols, const Eigen::VectorXf& floor) const {
  const Eigen::Index n = rows();
  if (floor.size() != n)
    throw Error("weight matrix: " + std::to_string(floor.size()) + " row floors for " + std::to_string(n) + " rows");
  for (Eigen::Index j : cols)
    if (j < 0 || j >= this->cols()) throw Error("weight matrix: no column " + std::to_string(j));
  // Column j of a dense W is contiguous (column-major): one pass per column.
  const auto weight = [&](Eigen::Index i, Eigen::Index j) -> double {
    if (D_.size()) return D_(i, j);
    return Df_[static_cast<size_t>(j * rows_ + i)];
  };
  std::vector<Eigen::Triplet<double>> kept;
  for (size_t k = 0; k < cols.size(); ++k) {
    const Eigen::Index j = cols[k];
    for (Eigen::Index i = 0; i < n; ++i) {
      const double w = sparse_ ? S_.coeff(i, j) : weight(i, j);
      if (w != 0.0 && std::abs(w) >= floor(i)) kept.emplace_back(static_cast<int>(i), static_cast<int>(k), w);
    }
  }
  SparseRowMatrix S(n, static_cast<Eigen::Index>(cols.size()));
  S.setFromTriplets(kept.begin(), kept.end());
  return S;
}

WeightMatrix& WeightMatrix::operator=(WeightMatrix&& other) noexcept {
  sparse_ = other.sparse_;
  rows_ = other.rows_;
  cols_ = other.cols_;
  D_ = std::move(other.D_);
  S_.swap(other.S_);
  Df_ = std::move(other.Df_);
  row_sums_ = std::move(other.row_sums_);
  return *this;
}

WeightMatrix WeightMatrix::from_sparse(SparseRowMatrix W) {
  WeightMatrix m;
  m.sparse_ = true;
  m.S_.swap(W);  // Eigen 3.4's sparse move assignment copies; swap hands the arrays over
  m.S_.makeCompressed();
  return m;
}

Eigen::MatrixXd WeightMatrix::to_dense() const {
  if (sparse_) return Eigen::MatrixXd(S_);
  return D_.size() || rows_ * cols_ == 0 ? D_ : Eigen::MatrixXd(dense_float().cast<double>());
}

WeightMatrix WeightMatrix::top_k(int K, bool renormalise, Eigen::Index affine_cols) const {
  if (K <= 0) throw Error("top-K: K must be at least 1 (got " + std::to_string(K) + ")");
  if (K >= cols()) return *this;
  const Eigen::Index n = rows(), nc = cols();
  const Eigen::Index affine = affine_cols < 0 ? nc : std::min(affine_cols, nc);
  // Rows are independent: each writes its kept weights straight into K slots of the result's
  // compressed storage, in parallel; rows that keep fewer are closed up after. No triplets or
  // per-row copies: the result is the only allocation that grows with the matrix.
  if (static_cast<double>(n) * K > static_cast<double>(std::numeric_limits<int>::max()))
    throw Error("top-K: " + std::to_string(n) + " rows x " + std::to_string(K) + " weights exceed the sparse index range");
  SparseRowMatrix S(n, nc);
  S.resizeNonZeros(n * K);
  std::vector<int> kept_count(static_cast<size_t>(n));
  int* const kept_cols = S.innerIndexPtr();
  double* const kept_values = S.valuePtr();
  struct Entry {
    double magnitude, value;
    Eigen::Index col;
  };
  // The K largest magnitudes, ties broken by column: a strict order, so the kept set is unique.
  const auto larger = [](const Entry& a, const Entry& b) {
    return a.magnitude != b.magnitude ? a.magnitude > b.magnitude : a.col < b.col;
  };
  split_rows(n, static_cast<double>(n) * static_cast<double>(nc), [&](Eigen::Index begin, Eigen::Index end) {
    // The kept entries as a heap whose front is the weakest of them. Columns arrive in increasing
    // order, so once K are kept an entry no larger in magnitude than the weakest loses the tie too:
    // one comparison per weight.
    std::vector<Entry> heap;
    heap.reserve(static_cast<size_t>(K) + 1);
    double weakest = 0;
    const auto offer = [&](double magnitude, double value, Eigen::Index col) {
      if (heap.size() == static_cast<size_t>(K)) {
        if (magnitude <= weakest) return;
        std::pop_heap(heap.begin(), heap.end(), larger);
        heap.back() = {magnitude, value, col};
      } else {
        heap.push_back({magnitude, value, col});
      }
      std::push_heap(heap.begin(), heap.end(), larger);
      weakest = heap.front().magnitude;
    };
    for_each_row(*this, begin, end, [&](Eigen::Index i, auto&& weights) {
      heap.clear();
      double affine_sum = 0;
      weights([&](Eigen::Index j, double w) {
        offer(std::abs(w), w, j);
        if (j < affine) affine_sum += w;
      });
      double kept_affine = 0;
      for (const Entry& e : heap)
        if (e.col < affine) kept_affine += e.value;
      // Rescale the kept affine weights so the row keeps its sum (partition of unity). When the kept
      // weights sum to ~0 the scale would explode; leave that row unscaled.
      double scale = 1.0;
      if (renormalise && std::abs(kept_affine) > 1e-12 * std::max(1.0, std::abs(affine_sum)))
        scale = affine_sum / kept_affine;
      std::sort(heap.begin(), heap.end(), [](const Entry& a, const Entry& b) { return a.col < b.col; });
      const size_t slot = static_cast<size_t>(i) * K;
      for (size_t k = 0; k < heap.size(); ++k) {
        kept_cols[slot + k] = static_cast<int>(heap[k].col);
        kept_values[slot + k] = heap[k].col < affine ? heap[k].value * scale : heap[k].value;
      }
      kept_count[static_cast<size_t>(i)] = static_cast<int>(heap.size());
    });
  });
  // Close up the rows in place (each moves down, never past a row not yet moved).
  int* const outer = S.outerIndexPtr();
  Eigen::Index filled = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const size_t slot = static_cast<size_t>(i) * K;
    const int count = kept_count[static_cast<size_t>(i)];
    outer[i] = static_cast<int>(filled);
    if (static_cast<size_t>(filled) != slot) {
      std::copy(kept_cols + slot, kept_cols + slot + count, kept_cols + filled);
      std::copy(kept_values + slot, kept_values + slot + count, kept_values + filled);
    }
    filled += count;
  }
  outer[n] = static_cast<int>(filled);
  S.resizeNonZeros(filled);
  WeightMatrix m;
  m.sparse_ = true;
  m.S_.swap(S);
  return m;
}

void WeightMatrix::apply(const Eigen::MatrixXd& C, Eigen::MatrixXd& out) const {
  check_controls(*this, C);
  const Eigen::Index n = rows(), k = C.cols();
  out.resize(n, k);
  if (n == 0) return;
  if (sparse_) {
    split_rows(n, static_cast<double>(S_.nonZeros()) * static_cast<double>(k), [&](Eigen::Index b, Eigen::Index e) {
      for (Eigen::Index i = b; i < e; ++i) {
        for (Eigen::Index c = 0; c < k; ++c) out(i, c) = 0.0;
        for (SparseRowMatrix::InnerIterator it(S_, i); it; ++it)
          for (Eigen::Index c = 0; c < k; ++c) out(i, c) += it.value() * C(it.col(), c);
      }
    });
    return;
  }
  if (k != 3 || cols() == 0) {
    split_rows(n, static_cast<double>(rows_ * cols_) * static_cast<double>(k), [&](Eigen::Index b, Eigen::Index e) {
      if (D_.size())
        out.middleRows(b, e - b).noalias() = D_.middleRows(b, e - b) * C;
      else
        out.middleRows(b, e - b).noalias() = float_rows(b, e) * C;
    });
    return;
  }
  // Centroid shift: W C = (W 1) c0 + W (C - c0); the float part only carries offsets from c0.
  const Eigen::RowVector3d centroid = C.colwise().mean();
  const double c0[3] = {centroid(0), centroid(1), centroid(2)};
  const Eigen::Index nc = cols();
  std::vector<float> Cs(static_cast<size_t>(3 * nc));
  for (Eigen::Index j = 0; j < nc; ++j)
    for (int c = 0; c < 3; ++c) Cs[c * nc + j] = static_cast<float>(C(j, c) - c0[c]);
  const bool avx2 = simd_avx2_enabled();
  double* dst = out.data();
  split_rows(n, static_cast<double>(rows_ * cols_) * 3.0, [&](Eigen::Index b, Eigen::Index e) {
    if (avx2)
      dense_apply_float_avx2(Df_.data(), n, nc, &Cs[0], &Cs[nc], &Cs[2 * nc], b, e, dst, row_sums_.data(), c0);
    else
      dense_apply_float_sse(Df_.data(), n, nc, &Cs[0], &Cs[nc], &Cs[2 * nc], b, e, dst, row_sums_.data(), c0);
  });
}

Eigen::MatrixXd WeightMatrix::apply(const Eigen::MatrixXd& C) const {
  Eigen::MatrixXd out;
  apply(C, out);
  return out;
}

Eigen::MatrixXd WeightMatrix::apply_exact(const Eigen::MatrixXd& C) const {
  check_controls(*this, C);
  Eigen::MatrixXd out(rows(), C.cols());
  if (sparse_) {
    out.noalias() = S_ * C;
  } else if (D_.size() || rows_ * cols_ == 0) {
    out.noalias() = D_ * C;
  } else {
    constexpr Eigen::Index kBlock = 4096;  // float rows widened a block at a time
    for (Eigen::Index b = 0; b < rows_; b += kBlock) {
      const Eigen::Index e = std::min(rows_, b + kBlock);
      out.middleRows(b, e - b).noalias() = float_rows(b, e) * C;
    }
  }
  return out;
}

std::size_t WeightMatrix::memory_bytes() const {
  if (sparse_) {
    using Index = SparseRowMatrix::StorageIndex;
    return static_cast<std::size_t>(S_.nonZeros()) * (sizeof(double) + sizeof(Index)) +
           static_cast<std::size_t>(S_.outerSize() + 1) * sizeof(Index);
  }
  return static_cast<std::size_t>(D_.size()) * sizeof(double) + Df_.size() * sizeof(float) +
         static_cast<std::size_t>(row_sums_.size()) * sizeof(double);
}

TopKError topk_error(const WeightMatrix& dense, const WeightMatrix& topk, const Eigen::MatrixXd& C) {
  if (dense.rows() != topk.rows() || dense.cols() != topk.cols())
    throw Error("top-K error: the two weight matrices have different shapes");
  TopKError err;
  if (dense.rows() == 0) return err;
  const Eigen::MatrixXd A = dense.apply_exact(C), B = topk.apply_exact(C);
  const double diag = (A.colwise().maxCoeff() - A.colwise().minCoeff()).norm();
  const Eigen::VectorXd dist = (B - A).rowwise().norm();
  const double scale = diag > 0 ? diag : 1.0;
  err.max_relative = dist.maxCoeff() / scale;
  err.rms_relative = std::sqrt(dist.squaredNorm() / static_cast<double>(dist.size())) / scale;
  return err;
}

}  // namespace cw
