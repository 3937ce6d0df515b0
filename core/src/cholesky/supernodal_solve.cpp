// Our own solve on CHOLMOD's supernodal LL' factor, for three reasons.
// (1) The forward solve skips every supernode whose part of the right-hand
//     side is still zero when it is reached: a heat query's right-hand side
//     has a few nonzeros, so only the supernodes on their elimination-tree
//     paths to the root are touched. (2) No workspace is allocated per
//     supernode, and single right-hand sides on small blocks use plain loops
//     rather than BLAS-2 calls, whose per-call overhead dominates on the many
//     small supernodes of a surface mesh. (3) Disjoint subtrees of the
//     elimination tree are independent, so the solve runs on several threads
//     (solve_schedule.h): a triangular solve reads each factor entry once,
//     and one core alone does not saturate memory.
// The values of small supernodes are stored inverted (factor_layout.h),
// which CHOLMOD's own solve does not know: supernodal factors always solve
// here.
#include <algorithm>
#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

#include "cholmod_solver.h"
#include "factor_state.h"
#include "parallel.h"
#include "supernodal_view.h"
#include "tuning.h"
#include "work_pool.h"

namespace heatgeo::core::detail {
namespace {

using tuning::kPermuteRowBlock;

// The eight-column compact kernels' width (compactTimes8).
constexpr std::size_t kCompactWidth = 8;

// One solve call: y = P b (interleaved), L y' = y, L' z = y', x = P' z.
class SupernodalSolve {
 public:
  SupernodalSolve(const CholeskyFactor::State& state, std::size_t n, const double* b, double* x,
                  std::size_t ncols, const std::vector<char>* wanted, bool factor_order,
                  bool interleaved, unsigned threads)
      : state_(state),
        // Two to seven right-hand sides on compact blocks are solved as
        // eight, the rest zero: the eight-column kernels then serve them,
        // where their own count would decode every compact block for dgemm.
        padded_(!interleaved && ncols > 1 && ncols < kCompactWidth && state.values.compact &&
                        kAvx2Fma
                    ? kCompactWidth
                    : ncols),
        view_(state.factor, state.values, padded_, state.max_rows),
        n_(static_cast<std::ptrdiff_t>(n)),
        k_(static_cast<std::ptrdiff_t>(padded_)),
        k_real_(static_cast<std::ptrdiff_t>(ncols)),
        // In factor order B and X are already permuted: P is the identity.
        perm_(factor_order ? nullptr : static_cast<const int*>(state.factor->Perm)),
        iperm_(state.iperm.data()),
        nsuper_(static_cast<std::ptrdiff_t>(state.factor->nsuper)),
        work_size_(state.max_rows * padded_ +
                   (padded_ > 1 && state.values.compact ? state.values.max_inverted : 0)),
        threads_(state.schedule ? state.schedule->threadsFor(threads) : 1),
        b_(b),
        x_(x),
        wanted_(wanted),
        // Without a permutation one right-hand side is solved in x itself.
        in_place_(interleaved || (k_ == 1 && perm_ == nullptr)) {}

  void run() {
    std::optional<PooledMatrix> y_buffer;
    if (!in_place_) y_buffer.emplace(n_ * k_, 1);
    y_ = in_place_ ? x_ : (*y_buffer)->data();
    permuteIn();
    markNeeded();
    // Uninitialized, as the threads' buffers: every kernel writes its part
    // before reading it (docs/performance-factor.md#work-buffers).
    const AlignedDoubles work_buffer(work_size_);
    if (threads_ < 2) {
      for (std::ptrdiff_t sn = 0; sn < nsuper_; ++sn) view_.forward(sn, y_, work_buffer.data());
      for (std::ptrdiff_t sn = nsuper_ - 1; sn >= 0; --sn) backwardOne(sn, y_, work_buffer.data());
    } else {
      scheduled(work_buffer.data());
    }
    permuteOut();
  }

 private:
  // y's row for B's row j.
  std::ptrdiff_t yRow(std::ptrdiff_t j) const { return perm_ ? iperm_[j] : j; }

  // pass(j0, j1) over [0, n), split over the solve's threads in blocks of
  // kPermuteRowBlock rows: the permutations are passes of random accesses
  // over all rows (docs/performance-factor.md#permutation-passes).
  template <class Pass>
  void overRows(const Pass& pass) const {
    if (threads_ < 2) {
      pass(std::ptrdiff_t{0}, n_);
      return;
    }
    const auto t = static_cast<std::ptrdiff_t>(threads_);
    auto bound = [&](std::ptrdiff_t p) {
      return p == t ? n_ : (n_ * p / t) / kPermuteRowBlock * kPermuteRowBlock;
    };
    runParts(threads_, [&](std::size_t p, std::size_t) {
      pass(bound(static_cast<std::ptrdiff_t>(p)), bound(static_cast<std::ptrdiff_t>(p) + 1));
    });
  }

  // y = P b, interleaved: the k values of row i at y[i k .. i k + k). With
  // several right-hand sides rows are taken in blocks: each column of B is
  // read in order within a block, and the block's rows of y stay in cache
  // across the columns. y is uninitialized: this writes every entry.
  void permuteIn() {
    const std::ptrdiff_t n = n_, k = k_, k_real = k_real_;
    const double* const b = b_;
    double* const y = y_;
    const int* const perm = perm_;
    if (in_place_) {
      if (b != x_) std::copy(b, b + n * k, x_);
    } else if (k == 1) {
      overRows([&](std::ptrdiff_t i0, std::ptrdiff_t i1) {
        for (std::ptrdiff_t i = i0; i < i1; ++i) y[i] = b[perm ? perm[i] : i];
      });
    } else {
      overRows([&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
        for (std::ptrdiff_t j0 = r0; j0 < r1; j0 += kPermuteRowBlock) {
          const std::ptrdiff_t j1 = std::min(r1, j0 + kPermuteRowBlock);
          for (std::ptrdiff_t c = 0; c < k_real; ++c) {
            const double* bc = b + c * n;
            for (std::ptrdiff_t j = j0; j < j1; ++j) y[yRow(j) * k + c] = bc[j];
          }
          for (std::ptrdiff_t c = k_real; c < k; ++c) {
            for (std::ptrdiff_t j = j0; j < j1; ++j) y[yRow(j) * k + c] = 0.0;
          }
        }
      });
    }
  }

  // x = P' z, 0 on the rows not wanted.
  void permuteOut() const {
    const std::ptrdiff_t n = n_, k = k_, k_real = k_real_;
    const std::vector<char>* const wanted = wanted_;
    double* const x = x_;
    const double* const y = y_;
    if (in_place_) {
      if (wanted == nullptr) return;
      for (std::ptrdiff_t j = 0; j < n; ++j) {
        if (!(*wanted)[static_cast<std::size_t>(j)]) std::fill(x + j * k, x + (j + 1) * k, 0.0);
      }
      return;
    }
    overRows([&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
      for (std::ptrdiff_t j0 = r0; j0 < r1; j0 += kPermuteRowBlock) {
        const std::ptrdiff_t j1 = std::min(r1, j0 + kPermuteRowBlock);
        for (std::ptrdiff_t c = 0; c < k_real; ++c) {
          double* xc = x + c * n;
          for (std::ptrdiff_t j = j0; j < j1; ++j) {
            const bool keep = wanted == nullptr || (*wanted)[static_cast<std::size_t>(j)];
            xc[j] = keep ? y[yRow(j) * k + c] : 0.0;
          }
        }
      }
    });
  }

  // With `wanted`, the backward solve visits the supernodes holding a wanted
  // row and their ancestors (whose values those rows read); a supernode's
  // parent comes later (postorder), so one ascending pass marks them all.
  void markNeeded() {
    if (wanted_ == nullptr) return;
    needed_.assign(static_cast<std::size_t>(nsuper_), 0);
    for (std::ptrdiff_t sn = 0; sn < nsuper_; ++sn) {
      for (int j = view_.super[sn]; j < view_.super[sn + 1]; ++j) {
        if ((*wanted_)[static_cast<std::size_t>(perm_ ? perm_[j] : j)]) {
          needed_[static_cast<std::size_t>(sn)] = 1;
          break;
        }
      }
    }
    for (std::ptrdiff_t sn = 0; sn < nsuper_; ++sn) {
      const int parent = state_.parent[static_cast<std::size_t>(sn)];
      if (needed_[static_cast<std::size_t>(sn)] && parent >= 0) {
        needed_[static_cast<std::size_t>(parent)] = 1;
      }
    }
  }

  void backwardOne(std::ptrdiff_t sn, double* y, double* work) const {
    if (needed_.empty() || needed_[static_cast<std::size_t>(sn)]) view_.backward(sn, y, work);
  }

  void forwardRanges(const SolveSchedule::Ranges& ranges, double* work, double* top) const {
    for (const auto& [lo, hi] : ranges) {
      for (int sn = lo; sn <= hi; ++sn) view_.forward(sn, y_, work, top, view_.super[hi + 1]);
    }
  }
  void backwardRanges(const SolveSchedule::Ranges& ranges, double* work) const {
    for (auto it = ranges.rbegin(); it != ranges.rend(); ++it) {
      for (int sn = it->second; sn >= it->first; --sn) backwardOne(sn, y_, work);
    }
  }

  // The solve on the schedule's threads (solve_schedule.h). Thread 0 works
  // in y throughout; every other thread sends its updates of the top's rows
  // to a buffer of its own, zeroed there, summed into y after the forward
  // subtrees. A subtree's own rows end where its supernodes' columns do:
  // the rows of a supernode beyond them are its ancestors', in the top.
  void scheduled(double* work) const {
    const SolveSchedule& schedule = *state_.schedule;
    const std::vector<SolveSchedule::Ranges>& ranges = schedule.ranges(threads_);
    const int* super = view_.super;
    const std::ptrdiff_t k = k_;
    // Not from the pool: only the top's rows of a thread's buffer are ever
    // touched, and a pooled block, touched in full by earlier uses, would
    // hold all of its pages.
    std::vector<AlignedDoubles> tops, works;
    tops.reserve(threads_ - 1);
    works.reserve(threads_ - 1);
    for (unsigned t = 1; t < threads_; ++t) {
      tops.emplace_back(static_cast<std::size_t>(n_ * k));
      works.emplace_back(work_size_);
    }
    auto rowsOf = [&](int sn) {
      return std::pair(static_cast<std::ptrdiff_t>(super[sn]) * k,
                       static_cast<std::ptrdiff_t>(super[sn + 1]) * k);
    };
    for (const AlignedDoubles& top : tops) {
      for (int sn : schedule.top) {
        const auto [from, end] = rowsOf(sn);
        std::fill(top.data() + from, top.data() + end, 0.0);
      }
    }
    auto workOf = [&](std::size_t p) { return p == 0 ? work : works[p - 1].data(); };
    runParts(threads_, [&](std::size_t p, std::size_t) {
      forwardRanges(ranges[p], workOf(p), p == 0 ? nullptr : tops[p - 1].data());
    });
    for (const AlignedDoubles& top : tops) {
      const double* const from_thread = top.data();
      double* const y = y_;
      for (int sn : schedule.top) {
        const auto [from, end] = rowsOf(sn);
        for (std::ptrdiff_t i = from; i < end; ++i) y[i] += from_thread[i];
      }
    }
    for (int sn : schedule.top) view_.forward(sn, y_, work);

    for (auto it = schedule.top.rbegin(); it != schedule.top.rend(); ++it) {
      backwardOne(*it, y_, work);
    }
    runParts(threads_, [&](std::size_t p, std::size_t) { backwardRanges(ranges[p], workOf(p)); });
  }

  const CholeskyFactor::State& state_;
  const std::size_t padded_;
  const SupernodalView view_;
  const std::ptrdiff_t n_, k_, k_real_;  // k_: y's row stride (padded); k_real_: columns of B, X
  const int* const perm_;
  const int* const iperm_;  // row j of A is row iperm_[j] of L
  const std::ptrdiff_t nsuper_;
  const std::size_t work_size_;
  const unsigned threads_;
  const double* const b_;
  double* const x_;
  const std::vector<char>* const wanted_;
  const bool in_place_;
  double* y_ = nullptr;
  std::vector<char> needed_;
};

}  // namespace

void CholeskyFactor::solveSupernodal(const double* b, double* x, std::size_t ncols,
                                     const std::vector<char>* wanted, bool factor_order,
                                     bool interleaved, unsigned threads) const {
  SupernodalSolve(*state_, n_, b, x, ncols, wanted, factor_order, interleaved, threads).run();
}

}  // namespace heatgeo::core::detail
