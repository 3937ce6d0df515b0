// Far-field continuation (docs/performance-solver.md#far-field). The heat
// solution decays like exp(-d/√t) and underflows several hundred edge
// lengths from the sources, where ∇u has no direction left. A vertex is
// trusted while its heat is above the trust threshold; when some reachable
// vertex is not, the outermost trusted vertices next to untrusted ones (the
// frontier, close to a level set of u and so of distance) become the
// sources of a further heat solve, weighted by their own heat rescaled to 1:
// by Varadhan's formula that continues exp(-d/√t) past the frontier,
// offsets included. Faces take their direction from the latest field
// trusted at their corners. Nothing changes where the first field already
// covers the mesh.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "heat/solver_impl.h"
#include "parallel.h"
#include "tuning.h"

namespace heatgeo::core {

using detail::PooledMatrix;
using detail::WorkMatrix;
using heat::kInf;
using heat::kUntrusted;
using tuning::kBatchChunk;
using Impl = HeatSolver::Impl;

namespace heat {

double trustThreshold(double peak, bool full_range) {
  return full_range ? tuning::kTrustFloor : tuning::kTrustRatio * peak;
}

}  // namespace heat

bool Impl::scaleToPeak(double* column, std::ptrdiff_t stride,
                       std::span<const std::uint32_t> rows) const {
  if (!full_range) return false;
  // u <= max_j b_j / M_jj: A = M + tL is an M-matrix with A 1 >= M 1, so
  // A^-1 >= 0 and A^-1 M 1 <= 1 (docs/performance-solver.md#far-field).
  double bound = 0;
  for (std::uint32_t v : rows) {
    const double b = column[v * stride];
    if (b == 0) continue;
    const double m = heat_mass[v];
    if (!(m > 0)) return false;  // an unreferenced vertex: no mass, no bound
    bound = std::max(bound, b / m);
  }
  if (!(bound > 0) || !std::isfinite(bound)) return false;
  // A power of 2: exact, so that where no heat underflows either way the
  // distances are bit for bit those of the unscaled heat.
  const double scale =
      std::exp2(std::floor(std::log2(tuning::kHeatPeak / (heat_headroom * bound))));
  if (!(scale >= 1) || !std::isfinite(scale)) return false;
  for (std::uint32_t v : rows) column[v * stride] *= scale;
  return true;
}

namespace {

static_assert(kBatchChunk <= 8, "a set's bit in a byte");

// One continueFarField call: its per-vertex bit sets, and each step's
// passes. Every pass splits the rows (or faces) over `parts` threads, and
// every set's scans share one pass.
class Continuation {
 public:
  using FarField = Impl::FarField;

  Continuation(const Impl& impl, std::span<FarField> sets, unsigned threads,
               std::vector<std::unique_ptr<PooledMatrix>>* stage_rows)
      : impl_(impl),
        sets_(sets),
        stage_rows_(stage_rows),
        by_rows_(stage_rows != nullptr),
        n_(static_cast<Eigen::Index>(impl.num_operator_vertices)),
        nv_(impl.num_operator_vertices),
        threads_(threads),
        parts_(heat::partsFor(threads, nv_)),
        untrusted_bits_(nv_),
        stage_bits_(nv_),
        front_bits_(parts_),
        wanted_(parts_),
        front_rows_(parts_) {
    open_.resize(sets.size());
    for (std::size_t j = 0; j < sets.size(); ++j) {
      open_[j] = j;
      sets[j].extra.reserve(tuning::kMaxContinuations);  // `fields` points into it
    }
  }

  int run() {
    int solves = 0;
    for (int s = 0; s < tuning::kMaxContinuations && !open_.empty(); ++s) {
      if (!step(s)) break;
      ++solves;
    }
    return solves;
  }

 private:
  template <class Pass>
  void overRows(const Pass& pass) const {  // pass(part, v0, v1)
    detail::runParts(parts_, [&](std::size_t part, std::size_t parts) {
      const auto [v0, v1] = detail::partOf(n_, part, parts);
      pass(part, v0, v1);
    });
  }
  Eigen::Index columnOf(std::size_t i) const {
    return by_rows_ ? sets_[open_[i]].column : static_cast<Eigen::Index>(i);
  }
  double* rhsColumn(Eigen::Index col) const { return rhs_->data() + (by_rows_ ? col : col * n_); }

  // One continuation step from stage s: false when no set solves.
  bool step(int s) {
    // Open set i's right-hand side is column i, or by rows the set's own
    // column of the chunk (row v's values at v kc).
    const auto kc = static_cast<Eigen::Index>(kBatchChunk);
    auto rhs_buffer = std::make_unique<PooledMatrix>(
        by_rows_ ? kc : n_, by_rows_ ? n_ : static_cast<Eigen::Index>(open_.size()));
    rhs_ = &**rhs_buffer;
    rhs_->setZero();
    for (std::size_t i = 0; i < open_.size(); ++i) {
      const FarField& ff = sets_[open_[i]];
      stage_of_[i] = ff.stage.data();
      field_of_[i] = ff.fields[static_cast<std::size_t>(s)];
      field_stride_[i] = ff.strides[static_cast<std::size_t>(s)];
    }
    markStages(s);
    scanFaces();
    mergeFrontier();
    if (!buildRhs()) return false;
    std::optional<PooledMatrix> w_buffer;  // by columns: the solution
    const double* w = solve(w_buffer);
    trustSolved(s, w);
    keepFields(w, w_buffer);
    if (by_rows_) stage_rows_->push_back(std::move(rhs_buffer));
    return true;
  }

  // Per vertex, bit i for open set i: its stage there is untrusted, or is s.
  void markStages(int s) {
    overRows([&](std::size_t, Eigen::Index v0, Eigen::Index v1) {
      for (Eigen::Index v = v0; v < v1; ++v) {
        unsigned untrusted = 0, at_stage = 0;
        for (std::size_t i = 0; i < open_.size(); ++i) {
          const std::uint8_t st = stage_of_[i][v];
          untrusted |= unsigned{st == kUntrusted} << i;
          at_stage |= unsigned{st == s} << i;
        }
        untrusted_bits_[static_cast<std::size_t>(v)] = static_cast<std::uint8_t>(untrusted);
        stage_bits_[static_cast<std::size_t>(v)] = static_cast<std::uint8_t>(at_stage);
      }
    });
  }

  // Per thread, over its part of the faces: the frontier's bits (stage-s
  // vertices sharing a face with an untrusted one), and the rows the solve
  // must get right, the corners of faces with an untrusted corner (nothing
  // else reads it, so its backward solve skips the rest of the factor).
  void scanFaces() {
    const std::vector<Triangle>& op_faces = impl_.operatorFaces();
    detail::runParts(parts_, [&](std::size_t part, std::size_t parts) {
      std::vector<std::uint8_t>& front = front_bits_[part];
      std::vector<char>& want = wanted_[part];
      front.assign(nv_, 0);
      want.assign(nv_, 0);
      const auto [f0, f1] = detail::partOf(op_faces.size(), part, parts);
      for (std::size_t f = f0; f < f1; ++f) {
        const Triangle& t = op_faces[f];
        const unsigned untrusted =
            untrusted_bits_[t[0]] | untrusted_bits_[t[1]] | untrusted_bits_[t[2]];
        if (untrusted == 0) continue;
        for (std::uint32_t v : t) {
          want[v] = 1;
          front[v] |= static_cast<std::uint8_t>(untrusted & stage_bits_[v]);
        }
      }
    });
  }

  // The frontier's bits and the wanted rows merged into the first thread's,
  // and each set's peak on its frontier.
  void mergeFrontier() {
    front_peaks_.assign(parts_, {});
    any_.assign(parts_, 0);
    overRows([&](std::size_t part, Eigen::Index v0, Eigen::Index v1) {
      std::array<double, kBatchChunk>& peak = front_peaks_[part];
      unsigned seen = 0;
      for (Eigen::Index v = v0; v < v1; ++v) {
        const auto vi = static_cast<std::size_t>(v);
        unsigned front = front_bits_[0][vi];
        if (parts_ > 1) {
          char want = wanted_[0][vi];
          for (std::size_t p = 1; p < parts_; ++p) {
            front |= front_bits_[p][vi];
            want |= wanted_[p][vi];
          }
          front_bits_[0][vi] = static_cast<std::uint8_t>(front);
          wanted_[0][vi] = want;
        }
        seen |= front;
        for (; front != 0; front &= front - 1) {
          const auto i = static_cast<std::size_t>(std::countr_zero(front));
          peak[i] = std::max(peak[i], field_of_[i][v * field_stride_[i]]);
        }
      }
      any_[part] = seen;
    });
  }

  // Sets with a frontier of positive heat solve; each one's right-hand side
  // is its frontier's heat over that peak, scaled to peak where it may be.
  // By columns the solved sets' columns come first, in order. False when no
  // set solves (each set without a frontier left is done).
  bool buildRhs() {
    std::vector<char> scaled(open_.size(), 0);
    std::array<double, kBatchChunk> peak_of{};
    unsigned solving_bits = 0;  // bit i: open set i solves
    unsigned any = 0;
    for (unsigned seen : any_) any |= seen;
    for (std::size_t i = 0; i < open_.size(); ++i) {
      for (const auto& peaks : front_peaks_) peak_of[i] = std::max(peak_of[i], peaks[i]);
      if ((any >> i & 1u) && peak_of[i] > 0) solving_bits |= 1u << i;
    }
    const std::ptrdiff_t row_stride = by_rows_ ? static_cast<std::ptrdiff_t>(kBatchChunk) : 1;
    for (auto& rows : front_rows_) {
      for (auto& r : rows) r.clear();
    }
    overRows([&](std::size_t part, Eigen::Index v0, Eigen::Index v1) {
      for (Eigen::Index v = v0; v < v1; ++v) {
        for (unsigned front = front_bits_[0][static_cast<std::size_t>(v)] & solving_bits;
             front != 0; front &= front - 1) {
          const auto i = static_cast<std::size_t>(std::countr_zero(front));
          rhsColumn(columnOf(i))[v * row_stride] = field_of_[i][v * field_stride_[i]] / peak_of[i];
          front_rows_[part][i].push_back(static_cast<std::uint32_t>(v));
        }
      }
    });
    for (std::size_t i = 0; i < open_.size(); ++i) {
      if (!(solving_bits >> i & 1u)) continue;
      std::vector<std::uint32_t>& rows = front_rows_[0][i];
      for (std::size_t p = 1; p < parts_; ++p) {
        rows.insert(rows.end(), front_rows_[p][i].begin(), front_rows_[p][i].end());
      }
      scaled[i] = impl_.scaleToPeak(rhsColumn(columnOf(i)), row_stride, rows);
    }
    solved_.clear();
    solved_column_.clear();
    scaled_.assign(open_.size(), 0);
    for (std::size_t i = 0; i < open_.size(); ++i) {
      if (!(solving_bits >> i & 1u)) continue;
      Eigen::Index col = columnOf(i);
      if (!by_rows_) {
        col = static_cast<Eigen::Index>(solved_.size());
        if (col != static_cast<Eigen::Index>(i))
          rhs_->col(col) = rhs_->col(static_cast<Eigen::Index>(i));
      }
      scaled_[solved_.size()] = scaled[i];
      solved_.push_back(open_[i]);
      solved_column_.push_back(col);
    }
    return !solved_.empty();
  }

  // The step's heat solve, of the wanted rows only: in place by rows (the
  // chunk's other columns are zero), else into `w_buffer`.
  const double* solve(std::optional<PooledMatrix>& w_buffer) const {
    if (by_rows_) {
      impl_.heat_neumann->solveInterleavedInFactorOrder(rhs_->data(), kBatchChunk, &wanted_[0],
                                                        threads_);
      return rhs_->data();
    }
    const auto solved_count = static_cast<Eigen::Index>(solved_.size());
    w_buffer.emplace(n_, solved_count);
    impl_.heatSolve(rhs_->leftCols(solved_count), **w_buffer, threads_, &wanted_[0]);
    return (*w_buffer)->data();
  }

  double wAt(const double* w, std::size_t i, Eigen::Index v) const {
    const std::ptrdiff_t w_row = by_rows_ ? static_cast<std::ptrdiff_t>(kBatchChunk) : 1;
    return w[v * w_row + (by_rows_ ? solved_column_[i] : solved_column_[i] * n_)];
  }

  // Each solved set's peak, then its untrusted vertices that this solve
  // trusts (stage s + 1); sets that grew and still have untrusted vertices
  // stay open.
  void trustSolved(int s, const double* w) {
    std::vector<std::vector<double>> peaks(parts_);
    overRows([&](std::size_t part, Eigen::Index v0, Eigen::Index v1) {
      std::vector<double>& peak = peaks[part];
      peak.assign(solved_.size(), -kInf);
      for (Eigen::Index v = v0; v < v1; ++v) {
        for (std::size_t i = 0; i < solved_.size(); ++i) peak[i] = std::max(peak[i], wAt(w, i, v));
      }
    });
    std::vector<double> trust(solved_.size());
    for (std::size_t i = 0; i < solved_.size(); ++i) {
      double peak = peaks[0][i];
      for (std::size_t p = 1; p < parts_; ++p) peak = std::max(peak, peaks[p][i]);
      trust[i] = heat::trustThreshold(peak, scaled_[i] != 0);
    }
    std::array<std::uint8_t*, kBatchChunk> solved_stage{};
    for (std::size_t i = 0; i < solved_.size(); ++i)
      solved_stage[i] = sets_[solved_[i]].stage.data();
    std::vector<unsigned> grew(parts_), left(parts_);  // per thread: bit i, solved set i's
    overRows([&](std::size_t part, Eigen::Index v0, Eigen::Index v1) {
      unsigned grown = 0, remaining = 0;
      for (Eigen::Index v = v0; v < v1; ++v) {
        for (std::size_t i = 0; i < solved_.size(); ++i) {
          if (solved_stage[i][v] != kUntrusted) continue;
          if (wAt(w, i, v) > trust[i]) {
            solved_stage[i][v] = static_cast<std::uint8_t>(s + 1);
            grown |= 1u << i;
          } else {
            remaining |= 1u << i;
          }
        }
      }
      grew[part] = grown;
      left[part] = remaining;
    });
    unsigned any_grew = 0, any_left = 0;
    for (std::size_t p = 0; p < parts_; ++p) {
      any_grew |= grew[p];
      any_left |= left[p];
    }
    open_.clear();
    for (std::size_t i = 0; i < solved_.size(); ++i) {
      if ((any_grew >> i & 1u) && (any_left >> i & 1u)) open_.push_back(solved_[i]);
    }
  }

  // Each solved set keeps its field: by columns a copy of its column of the
  // solution, by rows the chunk's rows themselves.
  void keepFields(const double* w, std::optional<PooledMatrix>& w_buffer) {
    if (!by_rows_) {
      detail::runParts(parts_, [&](std::size_t part, std::size_t parts) {
        for (std::size_t i = part; i < solved_.size(); i += parts) {
          FarField& ff = sets_[solved_[i]];
          ff.extra.emplace_back(n_);
          detail::adviseHugePages(ff.extra.back().data(),
                                  sizeof(double) * static_cast<std::size_t>(n_));
          ff.extra.back() = (*w_buffer)->col(static_cast<Eigen::Index>(i));
          ff.fields.push_back(ff.extra.back().data());
          ff.strides.push_back(1);
        }
      });
      return;
    }
    for (std::size_t i = 0; i < solved_.size(); ++i) {
      FarField& ff = sets_[solved_[i]];
      ff.fields.push_back(w + solved_column_[i]);
      ff.strides.push_back(static_cast<std::ptrdiff_t>(kBatchChunk));
    }
  }

  const Impl& impl_;
  std::span<FarField> sets_;
  std::vector<std::unique_ptr<PooledMatrix>>* stage_rows_;
  const bool by_rows_;
  const Eigen::Index n_;
  const std::size_t nv_;
  const unsigned threads_;
  const std::size_t parts_;
  std::vector<std::uint8_t> untrusted_bits_, stage_bits_;
  std::vector<std::vector<std::uint8_t>> front_bits_;  // per thread
  std::vector<std::vector<char>> wanted_;              // per thread, merged into [0]
  std::vector<std::array<std::vector<std::uint32_t>, kBatchChunk>> front_rows_;  // per thread
  std::vector<std::array<double, kBatchChunk>> front_peaks_;
  std::vector<unsigned> any_;
  std::vector<std::size_t> open_;  // the sets still open
  WorkMatrix* rhs_ = nullptr;      // this step's right-hand sides
  std::array<const std::uint8_t*, kBatchChunk> stage_of_{};
  std::array<const double*, kBatchChunk> field_of_{};
  std::array<std::ptrdiff_t, kBatchChunk> field_stride_{};
  std::vector<std::size_t> solved_;  // this step's solved sets
  std::vector<Eigen::Index> solved_column_;
  std::vector<char> scaled_;
};

}  // namespace

int Impl::continueFarField(std::span<FarField> sets, unsigned threads,
                           std::vector<std::unique_ptr<PooledMatrix>>* stage_rows) const {
  return Continuation(*this, sets, threads, stage_rows).run();
}

}  // namespace heatgeo::core
