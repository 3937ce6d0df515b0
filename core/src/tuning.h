// Every tuning constant of the core, in one place. Each has a one-line
// reason and names the docs page that holds its evidence. Algorithmic
// choices that change results (thresholds of trust, time-step factors)
// live here too when they were chosen by measurement.
#pragma once

#include <cstddef>

namespace heatgeo::core::tuning {

// ---------------------------------------------------------------------------
// Heat solver: prepare policy, queries, batches, far field, field step
// (evidence: docs/performance-solver.md)
// ---------------------------------------------------------------------------



// ---------------------------------------------------------------------------
// Cholesky factors: layout, compact storage, solve schedule
// (evidence: docs/performance-factor.md)
// ---------------------------------------------------------------------------

// Supernodes with at least this many entries take BLAS for one right-hand
// side; smaller ones run plain loops, cheaper than a BLAS call's overhead.
// (docs/performance-factor.md#supernodal-solve-kernels)
constexpr int kSolveBlasMinEntries = 2048;
// The same for several right-hand sides: dtrsm and dgemm amortize a call over
// the columns, so they pay from smaller blocks on.
// (docs/performance-factor.md#supernodal-solve-kernels)
constexpr int kSolveBlasMinEntriesBatch = 256;

// Supernodes of at most this many columns are stored inverted,
// [L_d^-1; L_o L_d^-1]: one matrix-vector product per solve step instead of
// a chain of dependent divisions. (docs/performance-factor.md#inverted-supernodes)
constexpr int kInverseMaxCols = 1024;
// Inverted supernodes of more columns are inverted with dtrsm, fewer with
// plain loops (two BLAS calls per small supernode cost more there).
// (docs/performance-factor.md#inverted-supernodes)
constexpr int kInvertLoopsMaxCols = 64;

// A factor gets a multi-threaded solve schedule from this many entries:
// below it, starting threads costs more than they save.
// (docs/performance-factor.md#solve-schedule)
constexpr double kParallelSolveMinEntries = 5.0e5;
// ...and only when the longest thread's share plus the serial top of the
// tree is at most this fraction of the whole. (docs/performance-factor.md#solve-schedule)
constexpr double kParallelSolveMaxSpan = 0.75;
// The schedule search splits at most this many subtrees off the top...
// (docs/performance-factor.md#solve-schedule)
constexpr int kScheduleMaxSplits = 256;
// ...and stops once the serial top holds more than this fraction of the work.
// (docs/performance-factor.md#solve-schedule)
constexpr double kScheduleMaxTopShare = 0.25;

// Rows per block in the permutation passes of several right-hand sides: the
// block's rows of the interleaved vector stay in cache across the columns.
// (docs/performance-factor.md#permutation-passes)
constexpr std::ptrdiff_t kPermuteRowBlock = 64;

// Right-hand sides a simplicial solve takes at once, interleaved: eight
// doubles, one cache line a row. (docs/performance-factor.md#simplicial-solves)
constexpr std::size_t kSimplicialInterleave = 8;

}  // namespace heatgeo::core::tuning
