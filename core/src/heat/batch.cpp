// One chunk of a query's source sets through the four steps of the heat
// method: heat, far field, field step, Poisson
// (docs/performance-solver.md#the-query-pipeline).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "heat/solver_impl.h"
#include "parallel.h"
#include "tuning.h"

namespace heatgeo::core {

using detail::CholeskyFactor;
using detail::PooledMatrix;
using detail::resizeAdvised;
using detail::WorkMatrix;
using heat::Clock;
using heat::kInf;
using heat::kUntrusted;
using heat::msSince;
using tuning::kBatchChunk;
using Impl = HeatSolver::Impl;

namespace heat {

unsigned sideBySideShare(unsigned threads) {
  return std::max(threads / 2, std::min(threads, tuning::kSideBySideSolveMinThreads));
}

}  // namespace heat

void Impl::solveInQueryOrder(const CholeskyFactor& factor, const double* b, double* x,
                             std::size_t ncols, unsigned threads,
                             const std::vector<char>* wanted) const {
  if (!rank.empty()) {
    factor.solveInFactorOrder(b, x, ncols, wanted, threads);
  } else if (wanted) {
    factor.solve(b, x, ncols, *wanted, threads);
  } else {
    factor.solve(b, x, ncols, threads);
  }
}

void Impl::heatSolve(Eigen::Ref<const Eigen::MatrixXd> rhs, Eigen::Ref<Eigen::MatrixXd> u,
                     unsigned threads, const std::vector<char>* wanted) const {
  const Eigen::Index k = rhs.cols();
  auto solveWith = [&](const CholeskyFactor& factor, const double* b, double* x, unsigned t) {
    solveInQueryOrder(factor, b, x, static_cast<std::size_t>(k), t, wanted);
  };
  std::vector<char> on_boundary(static_cast<std::size_t>(k), 0);
  for (Eigen::Index c = 0; c < k; ++c) {
    for (std::uint32_t v : boundary_list) {
      if (rhs(v, c) != 0) {
        on_boundary[c] = 1;
        break;
      }
    }
  }
  const bool use_dirichlet = heat_dirichlet && boundary_condition != BoundaryCondition::kNeumann;
  const bool need_neumann =
      !use_dirichlet || boundary_condition == BoundaryCondition::kAverage ||
      std::any_of(on_boundary.begin(), on_boundary.end(), [](char b) { return b != 0; });
  if (!use_dirichlet) {
    solveWith(*heat_neumann, rhs.data(), u.data(), threads);
    return;
  }
  PooledMatrix rhs_d_buffer(rhs.rows(), k);
  WorkMatrix& rhs_d = *rhs_d_buffer;
  rhs_d = rhs;
  for (std::uint32_t v : boundary_list) rhs_d.row(v).setZero();
  PooledMatrix ud_buffer(rhs.rows(), k);
  WorkMatrix& ud = *ud_buffer;
  // The two heat solves are independent: on large meshes they run side by
  // side (each is memory-bound on its own factor).
  if (need_neumann && rhs.rows() >= tuning::kParallelSolveMin && threads >= 2) {
    const unsigned share = heat::sideBySideShare(threads);
    detail::runParts(2, [&](std::size_t part, std::size_t) {
      if (part == 0) {
        solveWith(*heat_dirichlet, rhs_d.data(), ud.data(), share);
      } else {
        solveWith(*heat_neumann, rhs.data(), u.data(), share);
      }
    });
  } else {
    if (need_neumann) solveWith(*heat_neumann, rhs.data(), u.data(), threads);
    solveWith(*heat_dirichlet, rhs_d.data(), ud.data(), threads);
  }
  for (Eigen::Index c = 0; c < k; ++c) {
    if (on_boundary[c]) continue;  // Dirichlet would zero this heat: keep Neumann
    if (boundary_condition == BoundaryCondition::kAverage) {
      u.col(c) = 0.5 * (u.col(c) + ud.col(c));
    } else {
      u.col(c) = ud.col(c);
    }
  }
}

namespace {

// A chunk's heat right-hand sides: unit heat at each source, split over a
// face's corners for points. Set c's row r at data[r * row_stride + c *
// col_stride]: interleaved (by rows) or in columns.
struct BatchRhs {
  std::optional<PooledMatrix> buffer;
  double* data = nullptr;
  std::ptrdiff_t row_stride = 1, col_stride = 1;
  std::vector<std::vector<char>> reached;  // per set, per component: a source there
  std::vector<char> scaled;                // per set: scaled to peak (see tuning::kHeatPeak)
};

void batchRhs(const Impl& impl, std::span<const std::vector<Source>> sets, bool by_rows,
              BatchRhs& out) {
  const auto n = static_cast<Eigen::Index>(impl.num_operator_vertices);
  const auto k = static_cast<Eigen::Index>(sets.size());
  out.buffer.emplace(by_rows ? k : n, by_rows ? n : k);
  (*out.buffer)->setZero();
  out.data = (*out.buffer)->data();
  out.row_stride = by_rows ? k : 1;
  out.col_stride = by_rows ? 1 : n;
  auto rhsAt = [&](std::uint32_t r, Eigen::Index c) -> double& {
    return out.data[r * out.row_stride + c * out.col_stride];
  };
  out.reached.resize(static_cast<std::size_t>(k));
  out.scaled.resize(static_cast<std::size_t>(k));
  std::vector<std::uint32_t> rows;  // the column's nonzeros
  for (Eigen::Index c = 0; c < k; ++c) {
    std::vector<char>& reached = out.reached[static_cast<std::size_t>(c)];
    reached.assign(impl.components.count, 0);
    rows.clear();
    for (const Source& src : sets[static_cast<std::size_t>(c)]) {
      if (src.kind == Source::Kind::kVertex) {
        const std::uint32_t r = impl.rowOf(src.vertex);
        rhsAt(r, c) += 1.0;
        reached[impl.components.label[r]] = 1;
        rows.push_back(r);
      } else {
        const auto& bary = src.point.bary;
        const double sum = bary[0] + bary[1] + bary[2];
        const Triangle& f = impl.input.faces[src.point.face];
        for (int i = 0; i < 3; ++i) {
          const std::uint32_t r = impl.rowOf(f[i]);
          rhsAt(r, c) += bary[i] / sum;
          rows.push_back(r);
        }
        reached[impl.components.label[impl.rowOf(f[0])]] = 1;
      }
    }
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
    out.scaled[static_cast<std::size_t>(c)] =
        impl.scaleToPeak(out.data + c * out.col_stride, out.row_stride, rows);
  }
}

// The far-field test of an interleaved chunk's heat y (row r's kBatchChunk
// values at y + r kBatchChunk): each set's peak, then, in one pass for every
// set, the vertices it reaches below its trust threshold. Only sets with
// such a vertex get stages; far_of[c] is set c's index in the result, or -1.
std::vector<Impl::FarField> farFieldsOfRows(const Impl& impl, const BatchRhs& rhs, const double* y,
                                            unsigned threads, std::vector<std::ptrdiff_t>& far_of) {
  const auto n = static_cast<Eigen::Index>(impl.num_operator_vertices);
  constexpr std::size_t kc = kBatchChunk;
  const auto k = static_cast<std::ptrdiff_t>(kc);
  const std::size_t parts = threads;
  auto overRows = [&](const auto& pass) {  // pass(part, r0, r1)
    detail::runParts(parts, [&](std::size_t part, std::size_t count) {
      const auto [r0, r1] = detail::partOf(n, part, count);
      pass(part, r0, r1);
    });
  };
  std::vector<std::array<double, kc>> peaks(parts);
  overRows([&](std::size_t part, Eigen::Index r0, Eigen::Index r1) {
    std::array<double, kc>& peak = peaks[part];
    peak.fill(-kInf);
    for (Eigen::Index r = r0; r < r1; ++r) {
      const double* row = y + r * k;
      for (std::size_t c = 0; c < kc; ++c) peak[c] = std::max(peak[c], row[c]);
    }
  });
  std::array<double, kc> trust{};
  for (std::size_t c = 0; c < kc; ++c) {
    double peak = peaks[0][c];
    for (std::size_t p = 1; p < parts; ++p) peak = std::max(peak, peaks[p][c]);
    trust[c] = heat::trustThreshold(peak, rhs.scaled[c] != 0);
  }
  // Per component, bit c: set c has a source there. Per row, bit c: set c
  // reaches it below its trust threshold.
  static_assert(kBatchChunk <= 8, "a set's bit in a byte");
  const Components& components = impl.components;
  std::vector<std::uint8_t> reached_bits(components.count, 0);
  for (std::size_t c = 0; c < kc; ++c) {
    for (std::size_t label = 0; label < components.count; ++label) {
      if (rhs.reached[c][label]) reached_bits[label] |= static_cast<std::uint8_t>(1u << c);
    }
  }
  std::vector<std::uint8_t> untrusted(impl.num_operator_vertices);
  std::vector<unsigned> any(parts, 0);
  overRows([&](std::size_t part, Eigen::Index r0, Eigen::Index r1) {
    unsigned seen = 0;
    for (Eigen::Index r = r0; r < r1; ++r) {
      const double* row = y + r * k;
      unsigned bits = 0;
      for (std::size_t c = 0; c < kc; ++c) bits |= unsigned{!(row[c] > trust[c])} << c;
      bits &= reached_bits[components.label[r]];
      untrusted[static_cast<std::size_t>(r)] = static_cast<std::uint8_t>(bits);
      seen |= bits;
    }
    any[part] = seen;
  });
  unsigned seen = 0;
  for (unsigned a : any) seen |= a;
  std::vector<Impl::FarField> far;
  for (std::size_t c = 0; c < kc; ++c) {
    if (!(seen >> c & 1u)) continue;
    far_of[c] = static_cast<std::ptrdiff_t>(far.size());
    far.push_back({static_cast<Eigen::Index>(c), {}, {y + c}, {}, {k}});
    resizeAdvised(far.back().stage, impl.num_operator_vertices);
  }
  if (far.empty()) return far;
  overRows([&](std::size_t, Eigen::Index r0, Eigen::Index r1) {
    for (Eigen::Index r = r0; r < r1; ++r) {
      const unsigned bits = untrusted[static_cast<std::size_t>(r)];
      if (bits == 0) continue;
      for (Impl::FarField& ff : far) {
        if (bits >> ff.column & 1u) ff.stage[static_cast<std::size_t>(r)] = kUntrusted;
      }
    }
  });
  return far;
}

// Nonpositive heat (unreached, or cotan noise) has no log: its faces get a
// non-finite gradient and no direction, as untrusted ones do. Split over the
// threads when there are enough values to pay for them.
void toLog(double* f, Eigen::Index count, unsigned threads) {
  const auto most = static_cast<std::size_t>(count / tuning::kParallelLogMin);
  const std::size_t parts = std::max<std::size_t>(1, std::min<std::size_t>(threads, most));
  detail::runParts(parts, [&](std::size_t part, std::size_t of) {
    const auto [v0, v1] = detail::partOf(count, part, of);
    for (Eigen::Index v = v0; v < v1; ++v) {
      f[v] = f[v] > 0 ? std::log(f[v]) : std::numeric_limits<double>::quiet_NaN();
    }
  });
}

// A full chunk on a large mesh, in query order, with the Neumann heat
// alone, kept interleaved from the right-hand sides to φ: the heat solved
// in place, the field step reading it as its vertex-major copy and writing
// the divergence so, the Poisson system solved in place, and φ read so by
// the read-out. Far fields continue from the rows; with directions from
// ∇log u, the heat and the continuations' fields are logged once all
// continuations have read them.
void solveChunkByRows(const Impl& impl, BatchRhs& rhs, std::optional<PooledMatrix>& phi_rows,
                      QueryTiming& timing, unsigned threads) {
  const auto n = static_cast<Eigen::Index>(impl.num_operator_vertices);
  const auto k = static_cast<Eigen::Index>(kBatchChunk);
  const auto heat_start = Clock::now();
  double* y = rhs.data;
  impl.heat_neumann->solveInterleavedInFactorOrder(y, kBatchChunk, nullptr, threads);
  std::vector<Impl::FarField> far;
  std::vector<std::ptrdiff_t> far_of(kBatchChunk, -1);  // index in `far`
  if (impl.far_field) far = farFieldsOfRows(impl, rhs, y, threads, far_of);
  std::vector<std::unique_ptr<PooledMatrix>> stage_rows;  // the continuations' fields
  if (!far.empty()) timing.continuation_solves += impl.continueFarField(far, threads, &stage_rows);
  if (impl.log_direction) {
    toLog(y, n * k, threads);
    for (const auto& stage : stage_rows) toLog((**stage).data(), n * k, threads);
  }
  timing.heat_ms = msSince(heat_start);

  const auto field_start = Clock::now();
  phi_rows.emplace(k, n);
  double* div = (*phi_rows)->data();
  std::vector<Impl::FieldColumn> columns;
  for (Eigen::Index c = 0; c < k; ++c) {
    const std::ptrdiff_t j = far_of[static_cast<std::size_t>(c)];
    if (j < 0) {
      columns.push_back({c, nullptr, nullptr});
    } else {
      const Impl::FarField& ff = far[static_cast<std::size_t>(j)];
      columns.push_back({c, &ff.fields, &ff.stage, &ff.strides});
    }
  }
  Eigen::MatrixXd unused;  // the columns' layout, not read with rows given
  impl.accumulateDivergenceFused(unused, columns, unused, threads, y, div);
  timing.field_ms = msSince(field_start);

  const auto poisson_start = Clock::now();
  for (std::uint32_t p : impl.pinned) std::fill(div + p * k, div + (p + 1) * k, 0.0);
  impl.poisson->solveInterleavedInFactorOrder(div, kBatchChunk, nullptr, threads);
  timing.poisson_ms = msSince(poisson_start);
}

// Columns of u whose heat is not trusted everywhere get far-field stages;
// the others are plain.
void splitFarFields(const Impl& impl, const WorkMatrix& u, const BatchRhs& rhs,
                    std::vector<Eigen::Index>& plain, std::vector<Impl::FarField>& far) {
  const auto n = static_cast<Eigen::Index>(impl.num_operator_vertices);
  for (Eigen::Index c = 0; c < u.cols(); ++c) {
    std::vector<std::uint8_t> stage;
    bool untrusted = false;
    if (impl.far_field) {
      const double trust =
          heat::trustThreshold(u.col(c).maxCoeff(), rhs.scaled[static_cast<std::size_t>(c)] != 0);
      stage.assign(impl.num_operator_vertices, 0);
      const std::vector<char>& reached = rhs.reached[static_cast<std::size_t>(c)];
      for (Eigen::Index v = 0; v < n; ++v) {
        if (reached[impl.components.label[v]] && !(u(v, c) > trust)) {
          stage[v] = kUntrusted;
          untrusted = true;
        }
      }
    }
    if (untrusted) {
      far.push_back({c, {}, {u.col(c).data()}, std::move(stage), {1}});
    } else {
      plain.push_back(c);
    }
  }
}

}  // namespace

void Impl::solveBatch(std::span<const std::vector<Source>> sets, std::optional<PooledMatrix>& phi,
                      std::optional<PooledMatrix>& phi_rows, QueryTiming& timing,
                      unsigned threads) const {
  const auto n = static_cast<Eigen::Index>(num_operator_vertices);
  const auto k = static_cast<Eigen::Index>(sets.size());
  // Each work matrix goes back to the pool as soon as its step is done, so
  // that the next step's one of the same size reuses its memory.
  const bool by_rows = !rank.empty() && k == static_cast<Eigen::Index>(kBatchChunk) &&
                       n >= tuning::kParallelSolveMin &&
                       !(heat_dirichlet && boundary_condition != BoundaryCondition::kNeumann);
  BatchRhs rhs;
  batchRhs(*this, sets, by_rows, rhs);
  if (by_rows) {
    solveChunkByRows(*this, rhs, phi_rows, timing, threads);
    return;
  }
  // (1) Heat.
  const auto heat_start = Clock::now();
  std::optional<PooledMatrix> u_buffer(std::in_place, n, k);
  heatSolve(**rhs.buffer, **u_buffer, threads);
  rhs.buffer.reset();
  WorkMatrix& u = **u_buffer;
  timing.heat_ms = msSince(heat_start);

  // (2) X = -∇u/|∇u| per face, (3) b = div X, fused: one pass over the
  // faces for every set, far-field sets (continued first, all together) too.
  const auto field_start = Clock::now();
  phi.emplace(n, k);        // the divergence, then φ
  WorkMatrix& div = **phi;  // = -(paper's ∇·X), integrated
  div.setZero();
  std::vector<Eigen::Index> plain;
  std::vector<FarField> far;
  splitFarFields(*this, u, rhs, plain, far);
  double continuation_ms = 0;
  if (!far.empty()) {
    const auto cont_start = Clock::now();
    timing.continuation_solves += continueFarField(far, threads);
    continuation_ms = msSince(cont_start);
  }
  if (log_direction) {
    for (Eigen::Index c : plain) toLog(u.col(c).data(), n, threads);
    for (FarField& ff : far) {
      toLog(u.col(ff.column).data(), n, threads);
      for (Eigen::VectorXd& e : ff.extra) toLog(e.data(), n, threads);
    }
  }
  std::vector<FieldColumn> columns;
  for (Eigen::Index c : plain) columns.push_back({c, nullptr, nullptr});
  for (const FarField& ff : far) {
    columns.push_back({ff.column, &ff.fields, &ff.stage, &ff.strides});
  }
  fieldStep(u, columns, div, threads);
  columns.clear();  // they point into `far`, whose fields point into u
  far.clear();
  u_buffer.reset();
  // Wall time: continuation solves count as heat, not as field work.
  timing.heat_ms += continuation_ms;
  timing.field_ms = msSince(field_start) - continuation_ms;

  // (4) L φ = div with one vertex per component fixed at 0.
  const auto poisson_start = Clock::now();
  for (std::uint32_t p : pinned) div.row(p).setZero();
  solveInQueryOrder(*poisson, div.data(), div.data(), static_cast<std::size_t>(k), threads);
  timing.poisson_ms = msSince(poisson_start);
}

}  // namespace heatgeo::core
