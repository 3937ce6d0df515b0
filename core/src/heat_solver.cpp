#include "heatgeo/heat_solver.h"

#include <malloc.h>
#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <functional>
#include <latch>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "cholmod_solver.h"
#include "heatgeo/error.h"
#include "heatgeo/intrinsic.h"
#include "heatgeo/operators.h"
#include "heatgeo/topology.h"
#include "work_pool.h"

namespace heatgeo::core {
namespace {

using Clock = std::chrono::steady_clock;
using detail::adviseHugePages;
using detail::CholeskyConfig;
using detail::CholeskyFactor;
using detail::CholeskySymbolic;
using detail::FactorOptions;
using detail::PooledMatrix;
using detail::reserveAdvised;
using detail::resizeAdvised;
using detail::WorkMatrix;
using detail::WorkPool;

constexpr double kInf = std::numeric_limits<double>::infinity();
// How many vertices ahead a batch's output, vertex by vertex, prefetches
// its rows of φ.
constexpr std::size_t kOutputPrefetch = 16;
// Faces per block when a single query's field step splits its faces
// between two threads.
constexpr std::size_t kFieldBlock = 4096;

// Below this many vertices a simplicial factor answers single queries as
// fast; above it the supernodal factor, whose solves run on two threads
// (cholmod_solver.cpp), answers them faster (26k vertices: 3.0-3.4 ms against
// 4.9-8.1; 44k: 6.2 against 8.7, on a loaded machine), holds 15-20% fewer
// bytes and solves batches better. Measured with bench_core.
constexpr std::size_t kSupernodalThreshold = 20'000;
// Below this many vertices the simplicial factorization itself is the
// faster one (11k vertices, both systems: 12-17 ms against 22-26 ms for
// supernodal factorizations converted to simplicial; at 26k it is 3x slower).
constexpr std::size_t kSimplicialFactorMax = 15'000;
// From this many vertices METIS's nested dissection is worth its slower
// analysis. Measured (bench_core, same day): at 104k-178k vertices METIS's
// factors are 17-22% smaller and queries 10-30% faster, but it prepares
// 1.6-1.9x slower (178k: 1.46-1.52 s against 0.79-0.83 s with AMD, where
// CGAL took 2.2-3.0 s), METIS being serial (see cholmod_solver.cpp). From
// 414k up the smaller factors weigh more (856 MB against 1081 MB held at
// 711k) and METIS still prepares 2.2x faster than CGAL.
constexpr std::size_t kMetisThreshold = 300'000;
// A refined mesh smaller than this is refined to about this many vertices
// (see prepare()). Measured with bench_accuracy, mean relative error
// against exact geodesics with the 0.5 h size bound alone, then with this:
// cube_quad+slivers (13 vertices) 7.61% -> 1.30%, blobby_3cc+slivers (3.5k)
// 1.39% -> 1.21%, cow 1.71% -> 1.21%, sphere966 1.31% -> 0.74%; worse only
// on elephant-with-holes+slivers, 1.62% -> 1.82%. Prepare then takes
// 0.1-0.2 s on such meshes.
constexpr double kRefineMinVertices = 20'000;
// A refined mesh of under kRefineMinVertices input vertices (refined to at
// least about that many) takes X = -∇(log u)/|∇(log u)| rather than
// -∇u/|∇u|, and t = kRefinedTimeScale·m·(refined mean edge)². The heat
// decays exponentially, so log u is close to linear across a face where u
// is not: the linear interpolant of log u points closer to the true
// direction, and with that noise gone a smaller t, which smooths less, pays.
// (With ∇u it did not: m = 0.7 made 6 of these 10 meshes worse, the noise
// growing faster than the smoothing shrank.) Measured with bench_accuracy,
// mean relative error against exact geodesics on the 10 benchmark meshes
// that auto refines (all of them small), against ∇u with m = 1 before:
//   scale                           before 0.25   0.2    0.15   0.1
//   sliver-heavy 8, geometric mean  1.00%  0.77%  0.76%  0.76%  0.80%
//   elephant-with-holes+slivers     1.82%  1.47%  1.35%  1.21%  1.02%
// The last is the worst of them against CGAL Direct. 0.15 is in the flat
// optimum and gains most there; worse than before only torus96x48+slivers
// (0.69% -> 0.80%), sphere966 (0.74% -> 0.77%) and fandisk+slivers (0.72%
// -> 0.73%). Not beyond that: on meshes kept on the flips log u did not pay
// at any m (torus96x48 2.18% -> 2.57% at m = 1, 4.3% at 0.25), and on the
// one large refined mesh measured (fandisk subdivided to 1.66M, refinement
// forced) it lost (0.78% -> 0.84%, max 1.02% -> 1.72% of the diameter),
// where t so small needs many more far-field continuations. The 40k-vertex
// 2000:1 strip, forced refined, gained (1.03% -> 0.43%) but keeps the old
// rule with every mesh of its size: one gain and one loss above this size
// are too little to choose by.
constexpr double kRefinedTimeScale = 0.15;

// Far-field continuation. The heat solution decays like exp(-d/√t): several
// hundred edge lengths from the sources (t = h²) it drops below 1e-295 of its
// peak, and soon after it underflows to 0, where ∇u has no direction left.
// A vertex is trusted while u > kTrustRatio·max(u). When some reachable
// vertex is not, the outermost trusted vertices next to untrusted ones (the
// frontier, close to a level set of u and so of distance) become the sources
// of a further heat solve, weighted by their own heat values rescaled to 1:
// by Varadhan's formula that continues exp(-d/√t) past the frontier, offsets
// included. Faces take their direction from the latest field trusted at
// their corners. Nothing changes where stage 0 already covers the mesh.
//
// Why so far down: with nonnegative edge weights (an intrinsic Delaunay
// triangulation's, but for boundary edges facing an obtuse angle) M + tL is
// an M-matrix, its Cholesky factor has nonpositive off-diagonal entries, and
// both triangular solves add terms of one sign only: no cancellation, so
// even a value 1e-290 below the peak carries full relative precision. What
// is lost is only what underflows: factor entries and products under
// ~1e-308, which the heat system's scaling (unit diagonal on average, see
// prepare) keeps that far below a peak of order 1. So the threshold sits 13
// orders above underflow. (Where cotan weights are negative, values far down
// are cancellation noise at any threshold; the continuation then starts
// where they turn nonpositive.) Measured against the 1e-250 used before:
// 0.90 -> 0.57 continuation solves per query on the 711k-vertex elephant-s4
// (30 random sources); 11 -> 10 on the 2000:1 strip and 11 -> 9 on the
// 2000:1 cylinder of test_far_field, same errors.
constexpr double kTrustRatio = 1e-295;

// Full-range heat. The threshold above is relative to the peak because a
// factor entry that underflowed in the factorization loses heat of up to
// ~1e-308 times the peak. Where both heat factors pass
// CholeskyFactor::fullRange() (checked at prepare: an M-matrix and no factor
// entry zero or subnormal that is not zero in exact arithmetic), nothing
// was lost there, and what a solve loses is only products under the
// smallest normal double: a value above kTrustFloor loses at most ~1e-9 of
// itself that way (a row sums at most some thousand lost terms of 2.2e-308
// each), whatever its ratio to the peak, besides the rounding of the stored
// entries (2^-21 relative each in compact factors, see prepare), which is
// relative too. So each source set's right-hand side is
// scaled to put its peak near kHeatPeak rather than near 1: about 580
// orders of magnitude of trusted heat rather than 295 (the headroom below
// takes a few, more in tiny units), twice the distance (about 1340 rather
// than 680 times √t) before a continuation is needed. Every bench mesh up
// to the 711k-vertex elephant-s4 passes the check (its smallest heat factor
// entry is 7e-193); fandisk-s4 (1.66M) and icosphere9 (2.6M) do not (their
// factors reach the subnormal range on their long top separators) and keep
// the relative threshold. That matters: a prototype that scaled without the
// check made icosphere9's max error 0.68% -> 0.78% of the diameter, its
// refined variant's 1.05% -> 4.32%. On elephant-s4, 15 sources: 13 had
// needed one continuation solve, none does; the heat step took 64-74 ms,
// now 49-51 (one A/B, alternating, on a busy machine).
//
// Never overflow: A = M + tL is an M-matrix with A 1 >= M 1 (L's rows sum to
// 0; a Dirichlet row only drops nonpositive terms), so A^-1 >= 0, A^-1 M 1
// <= 1, and u = A^-1 b <= max_j b_j / M_jj. scaleToPeak sets that bound to
// kHeatPeak / heat_headroom. With terms of one sign every partial sum of
// both triangular solves lies between 0 and its final value; the forward
// solve's y_i = (L' u)_i is at most L_ii u_i <= sqrt(A_ii) u_i, a face's
// gradient at most 3 max|∇φ_i| u: the headroom is the larger of those
// factors (and 1), and 1e290 leaves 18 orders above it to DBL_MAX.
constexpr double kHeatPeak = 1e290;
constexpr double kTrustFloor = 1e-295;
// The full-range check (CholeskyFactor::fullRange) costs 10-30% of a heat
// factorization (medians of 11: 26k vertices 27-28 -> 37-39 ms, with the
// pruned analysis its 657 zero weights need; 44k 44-45 -> 52-56 ms), which
// pays only where some heat falls below the relative threshold: at 295
// orders about 680 √t from the sources. So it runs from kFullRangeCheckMin
// vertices, and on smaller meshes whose bounding box's diagonal is at least
// kFullRangeCheckReach √t (a geodesic is at least as long as the segment;
// a smaller mesh folded so that its geodesics are longer keeps the relative
// threshold: slower far fields, the same results as before).
constexpr std::size_t kFullRangeCheckMin = 100'000;
constexpr double kFullRangeCheckReach = 500;

bool worthFullRange(const Mesh& mesh, std::size_t n_op, double t) {
  if (n_op >= kFullRangeCheckMin) return true;
  const BoundingBox box = boundingBox(mesh);
  const double diagonal =
      std::hypot(box.max[0] - box.min[0], box.max[1] - box.min[1], box.max[2] - box.min[2]);
  return diagonal >= kFullRangeCheckReach * std::sqrt(t);
}

// Heat above this is trusted: relative to its peak, or with full range
// (scaleToPeak scaled its right-hand side) down to the floor.
double trustThreshold(double peak, bool full_range) {
  return full_range ? kTrustFloor : kTrustRatio * peak;
}

// From this many vertices prepare() returns freed memory to the system.
constexpr std::size_t kTrimMin = 100'000;
// The most source sets solved together (see distanceBatch).
constexpr std::size_t kBatchChunk = 8;
// Batches of more than one chunk run their chunks side by side below this
// many vertices (see distanceBatch).
constexpr std::size_t kSideBySideMaxVertices = 1'000'000;
// Above this many vertices the Neumann and Dirichlet heat solves of a query,
// and its field step, run on two threads (below it a thread costs more than
// it saves).
constexpr Eigen::Index kParallelSolveMin = 20'000;
constexpr int kMaxContinuations = 64;

// While one is alive, the factor solves and field steps that its thread
// runs stay on that thread. A batch whose chunks run side by side on two
// threads (HeatSolver::distanceBatch) holds one in each.
thread_local bool serial_solves = false;
class SerialSolveScope {
 public:
  SerialSolveScope() : outer_(serial_solves) { serial_solves = true; }
  ~SerialSolveScope() { serial_solves = outer_; }
  SerialSolveScope(const SerialSolveScope&) = delete;
  SerialSolveScope& operator=(const SerialSolveScope&) = delete;

 private:
  bool outer_;
};
bool serialSolves() { return serial_solves; }
// The threads a factor solve on this thread may use.
unsigned solveThreadsHere() { return serial_solves ? 1 : 2; }

// Flush-to-zero and denormals-are-zero for the duration of a query, on
// this thread and the threads it starts (which inherit the floating-point
// environment). Far from the sources the heat solution decays through the
// subnormal range, where every multiply-add costs tens to hundreds of cycles:
// measured at 414k vertices, a batch of 16 took 651 ms with subnormals and
// 493-557 ms without. Subnormals lie far below the trust threshold
// (kTrustRatio times the peak), so no trusted value changes; the far field
// comes from the continuation either way.
class FlushSubnormals {
 public:
#if defined(__SSE2__)
  FlushSubnormals() : saved_(_mm_getcsr()) {
    _mm_setcsr(saved_ | kFlushToZero | kDenormalsAreZero);
  }
  ~FlushSubnormals() {
    _mm_setcsr(saved_);
  }

 private:
  static constexpr unsigned kFlushToZero = 0x8000;
  static constexpr unsigned kDenormalsAreZero = 0x0040;
  unsigned saved_;
#endif
};

// part(0, 2) and part(1, 2) side by side, the second on a thread of its
// own, when `two`; else part(0, 1). An exception from either is rethrown.
template <class Part>
void sharedOut(bool two, const Part& part) {
  if (!two) {
    part(std::size_t{0}, std::size_t{1});
    return;
  }
  std::exception_ptr failure;
  std::thread second([&] {
    try {
      part(std::size_t{1}, std::size_t{2});
    } catch (...) {
      failure = std::current_exception();
    }
  });
  try {
    part(std::size_t{0}, std::size_t{2});
  } catch (...) {
    second.join();
    throw;
  }
  second.join();
  if (failure) std::rethrow_exception(failure);
}

// Part `part` of `parts` of [0, count): what each of sharedOut's threads
// takes of the rows, vertices or faces it splits.
template <class Index>
std::pair<Index, Index> partOf(Index count, std::size_t part, std::size_t parts) {
  const Index step = count / static_cast<Index>(parts);
  return {step * static_cast<Index>(part),
          part + 1 == parts ? count : step * static_cast<Index>(part + 1)};
}

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Vertices on an edge with exactly one incident face, from the mesh's
// sortedEdgeKeys.
std::vector<char> boundaryVertices(std::size_t num_vertices,
                                   const std::vector<std::uint64_t>& keys) {
  std::vector<char> boundary(num_vertices, 0);
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i + 1;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    if (j - i == 1) boundary[keys[i] >> 32] = boundary[keys[i] & 0xffffffffu] = 1;
    i = j;
  }
  return boundary;
}

// Copies the values of `lower` and turns the rows and columns of the
// constrained vertices into identity rows, keeping every stored entry (as an
// explicit zero) so that all systems share one sparsity pattern.
SparseMatrix constrain(const SparseMatrix& lower, const std::vector<char>& constrained) {
  SparseMatrix out = lower;
  for (int col = 0; col < out.outerSize(); ++col) {
    for (SparseMatrix::InnerIterator it(out, col); it; ++it) {
      const auto row = it.row();
      if (row == col) {
        if (constrained[static_cast<std::size_t>(col)]) it.valueRef() = 1.0;
      } else if (constrained[static_cast<std::size_t>(row)] ||
                 constrained[static_cast<std::size_t>(col)]) {
        it.valueRef() = 0.0;
      }
    }
  }
  return out;
}

// The operators' faces (and their frames, kept beside them) reordered by
// the sum of their corners' rows: faces then come in about the order of
// their rows, and the field step's reads and writes of the per-vertex
// work vectors move through them in order rather than at the input's
// order. A counting sort (stable: ties keep their order). Batches of 16,
// field step per set (means of 20, alternating with the input's order):
// 178k vertices 2.04-2.40 -> 1.82-1.92 ms; 711k, whole batch per set
// 36.0 -> 31.5 ms (medians of 4).
template <class Frame>
void sortFacesByRank(std::vector<Triangle>& faces, std::vector<Frame>& frames, std::size_t n) {
  std::vector<std::size_t> start(3 * n + 1, 0);
  for (const Triangle& t : faces) ++start[std::size_t{t[0]} + t[1] + t[2] + 1];
  for (std::size_t k = 0; k < 3 * n; ++k) start[k + 1] += start[k];
  std::vector<Triangle> sorted_faces(faces.size());
  std::vector<Frame> sorted_frames;
  sorted_frames.reserve(frames.size());
  std::vector<std::uint32_t> order(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Triangle& t = faces[f];
    order[start[std::size_t{t[0]} + t[1] + t[2]]++] = static_cast<std::uint32_t>(f);
  }
  for (std::size_t i = 0; i < order.size(); ++i) {
    sorted_faces[i] = faces[order[i]];
    sorted_frames.push_back(frames[order[i]]);
  }
  faces = std::move(sorted_faces);
  frames = std::move(sorted_frames);
}

// The row r that best splits the faces in two: every corner below r, or
// every corner at or above it, with at least 40% of the faces on each side
// and the fewest straddling r. Faces (and frames) are then reordered
// stably into those three runs; returns {low_end, high_end}, or {} when
// more than kMaxStraddling of them straddle. In the factors' order (nested
// dissection or minimum degree) few do: measured 2.7% of fandisk-s1's
// faces, 1.8% at 44k vertices, 0.4% at 178k, 0.05% at 711k.
constexpr double kMaxStraddling = 0.1;
template <class Frame>
std::pair<std::size_t, std::size_t> bestFaceSplit(std::vector<Triangle>& faces,
                                                  std::vector<Frame>& frames, std::size_t n) {
  const std::size_t nf = faces.size();
  if (nf < 2 || n < 2) return {0, 0};
  // below[r]: faces whose largest corner is below r; from[r]: faces whose
  // smallest corner is at least r.
  std::vector<std::size_t> below(n + 1, 0), smallest_below(n + 1, 0);
  for (const Triangle& t : faces) {
    ++below[std::size_t{std::max({t[0], t[1], t[2]})} + 1];
    ++smallest_below[std::size_t{std::min({t[0], t[1], t[2]})} + 1];
  }
  for (std::size_t r = 0; r < n; ++r) {
    below[r + 1] += below[r];
    smallest_below[r + 1] += smallest_below[r];
  }
  std::size_t best_r = 0, best_straddling = nf;
  for (std::size_t r = 1; r < n; ++r) {
    const std::size_t low = below[r], high = nf - smallest_below[r];
    if (10 * low < 4 * nf || 10 * high < 4 * nf) continue;
    if (nf - low - high < best_straddling) {
      best_straddling = nf - low - high;
      best_r = r;
    }
  }
  if (best_r == 0 ||
      static_cast<double>(best_straddling) > kMaxStraddling * static_cast<double>(nf)) {
    return {0, 0};
  }
  std::vector<Triangle> sorted_faces;
  std::vector<Frame> sorted_frames;
  sorted_faces.reserve(nf);
  sorted_frames.reserve(nf);
  const auto r = static_cast<std::uint32_t>(best_r);
  for (int run = 0; run < 3; ++run) {
    for (std::size_t f = 0; f < nf; ++f) {
      const Triangle& t = faces[f];
      const int side = std::max({t[0], t[1], t[2]}) < r    ? 0
                       : std::min({t[0], t[1], t[2]}) >= r ? 1
                                                           : 2;
      if (side != run) continue;
      sorted_faces.push_back(t);
      sorted_frames.push_back(frames[f]);
    }
  }
  faces = std::move(sorted_faces);
  frames = std::move(sorted_frames);
  return {below[best_r], nf - best_straddling};
}

}  // namespace

struct HeatSolver::Impl {
  std::vector<Triangle> faces;  // the input's: surface points refer to these
  // The operators' faces, in query order, when they differ from `faces`
  // (intrinsic Delaunay, or the input's relabeled).
  std::vector<Triangle> intrinsic_faces;
  std::size_t num_vertices = 0;  // the input's: results cover these
  // The operators' vertices: the input's [0, num_vertices), then those a
  // refinement inserted. Every work vector of a query has this length.
  std::size_t num_operator_vertices = 0;
  Components components;
  std::vector<std::uint32_t> pinned;  // one vertex per component, fixed to 0 in the Poisson solve
  // The gradient operator of operators.h in face-corner form: for each face,
  // the 2D gradient of each corner's hat function, and the face's area. A
  // query reads it once per source set in one fused pass (gradient,
  // normalization, divergence), instead of two sparse products. In the
  // face's frame (corner 1 on the x axis) faceGradients' x components are
  // always (-a, a, -0) bit for bit, so only a is kept: 40 bytes a face
  // rather than 56 (the field pass streams every face once per query).
  struct FaceFrame {
    double gx1;
    double gy[3];
    double area;
    explicit FaceFrame(const FaceGradient& g)
        : gx1(g.gx[1]), gy{g.gy[0], g.gy[1], g.gy[2]}, area(g.area) {}
    // The gradient as faceGradients' full form computes it, same operations.
    double gradX(double u0, double u1, double u2) const { return -gx1 * u0 + gx1 * u1 + -0.0 * u2; }
    double gradY(double u0, double u1, double u2) const {
      return gy[0] * u0 + gy[1] * u1 + gy[2] * u2;
    }
  };
  std::vector<FaceFrame> face_gradient;
  // Full-range heat (see kHeatPeak): on, the heat system's mass diagonal
  // (lumped mass / mean mass) and the scale's headroom.
  bool full_range = false;
  std::vector<double> heat_mass;
  double heat_headroom = 1;
  // Scales a heat right-hand side (row v at column[v * stride], >= 0,
  // nonzero only on `rows`, each listed once) so that its heat peaks at most
  // at kHeatPeak; false (column unchanged) where it may not be. Only `rows` are read and scaled: a
  // query's right-hand side has a few nonzeros on hundreds of thousands of
  // rows.
  bool scaleToPeak(double* column, std::ptrdiff_t stride,
                   std::span<const std::uint32_t> rows) const;
  std::unique_ptr<CholeskyFactor> heat_neumann;
  std::unique_ptr<CholeskyFactor> heat_dirichlet;  // only on meshes with boundary, when asked
  std::unique_ptr<CholeskyFactor> poisson;
  BoundaryCondition boundary_condition = BoundaryCondition::kAverage;
  PrepareStats stats;
  std::size_t bytes = 0;

  std::vector<std::uint32_t> boundary_list;  // vertices on an edge with one face
  bool far_field = true;
  bool log_direction = false;
  bool parallel_solve = true;  // two threads for large solves and field steps

  // Query order. With supernodal factors, a query's work vectors hold
  // operator vertex v at row rank[v], the factors' own row order: then no
  // solve permutes its right-hand sides and results (two passes of random
  // accesses over all rows each), and a query maps rows to vertices once,
  // at its sources and its output. operatorFaces(), components.label,
  // pinned, boundary_list and heat_mass are in query order; `faces` stays
  // the input's. Empty rank: query order is the operators' own.
  std::vector<std::uint32_t> rank;
  std::uint32_t rowOf(std::uint32_t v) const { return rank.empty() ? v : rank[v]; }
  // A factor's solve with right-hand sides and results in query order.
  void solveInQueryOrder(const CholeskyFactor& factor, const double* b, double* x,
                         std::size_t ncols, const std::vector<char>* wanted = nullptr) const;

  // The faces the operators (and face_gradient) are built on, in query order.
  const std::vector<Triangle>& operatorFaces() const {
    return intrinsic_faces.empty() ? faces : intrinsic_faces;
  }
  // φ of each set into `phi` (n × sets, from the pool): the divergence's
  // buffer, solved in place, so that no work matrix of φ's own is held
  // through the heat and field steps.
  // Or, for a full chunk of plain sets on large meshes (see solveBatch),
  // into `phi_rows` instead (sets × n: row r of every set's φ in column r),
  // as the supernodal solves leave it.
  void solveBatch(std::span<const std::vector<Source>> sets, std::optional<PooledMatrix>& phi,
                  std::optional<PooledMatrix>& phi_rows, QueryTiming& timing) const;
  // The heat step for k right-hand sides under the configured boundary
  // condition; columns with heat on a boundary vertex use Neumann alone.
  // `wanted`, if given: only those rows of u are needed (the others come out 0).
  void heatSolve(Eigen::Ref<const Eigen::MatrixXd> rhs, Eigen::Ref<Eigen::MatrixXd> u,
                 const std::vector<char>* wanted = nullptr) const;
  // Accumulates the integrated divergence of X = -∇u/|∇u| into `div`, taking
  // each face's u from fields[max stage of its corners]; faces with an
  // untrusted corner (stage kUntrusted) contribute nothing. Faces
  // [face_begin, face_end) only.
  void accumulateDivergence(const std::vector<const double*>& fields,
                            const std::vector<std::uint8_t>* stage, double* div,
                            std::size_t face_begin, std::size_t face_end) const;
  // The same for several columns of u in one pass: for each, its column
  // (whose field is the first), and for a set with a far field its fields
  // and stages (null for one trusted everywhere).
  struct FieldColumn {
    Eigen::Index column = 0;
    const std::vector<const double*>* fields = nullptr;
    const std::vector<std::uint8_t>* stage = nullptr;
    const std::vector<std::ptrdiff_t>* strides = nullptr;  // the fields': see FarField
  };
  void accumulateDivergenceFused(Eigen::Ref<const Eigen::MatrixXd> u,
                                 std::span<const FieldColumn> cols, Eigen::Ref<Eigen::MatrixXd> div,
                                 bool two_threads, double* u_rows = nullptr,
                                 double* div_rows = nullptr) const;
  // The operators' faces in three runs (see bestFaceSplit): [0, low_end) have
  // every corner below some row, [low_end, high_end) every corner at or
  // above it, the rest (few) corners on both sides. Two threads then run the
  // first two side by side, writing the same vectors at rows of their own.
  struct FaceSplit {
    bool valid = false;
    std::size_t low_end = 0, high_end = 0;
  };
  FaceSplit face_split;
  // One source set's far-field continuation: its heat fields (the first is
  // its column of u, the others continuation solves held in `extra`, or in
  // rows of the chunk's sets) and each vertex's stage, the index of the
  // field trusted there. Field s's value at vertex v is fields[s][v *
  // strides[s]]: the stride is 1 for a column, k for one of k interleaved.
  struct FarField {
    Eigen::Index column = 0;
    std::vector<Eigen::VectorXd> extra;
    std::vector<const double*> fields;
    std::vector<std::uint8_t> stage;
    std::vector<std::ptrdiff_t> strides;
  };
  // Extends every set's fields and stages past its trusted region. Each step
  // solves the frontier heat of all sets still open as one multi-column heat
  // solve, so a batch pays for its continuations at batched cost. With
  // `stage_rows`, the sets are an interleaved chunk's (their columns its
  // columns, kBatchChunk of them, Neumann heat): each step's right-hand
  // sides and fields are kept as rows, one matrix a step appended there.
  // Returns the number of steps (solves) taken.
  int continueFarField(std::span<FarField> sets,
                       std::vector<std::unique_ptr<PooledMatrix>>* stage_rows = nullptr) const;
};

namespace {

// The lower triangle (diagonal included) of the pattern of any operator on
// n vertices with these edges (keys min << 32 | max, sorted, possibly
// repeated), values 1: enough for a fill-reducing ordering.
SparseMatrix edgePattern(std::size_t n, const std::vector<std::uint64_t>& sorted_keys) {
  // Sorted edge keys are the strict lower triangle in column order already:
  // column a holds its diagonal, then each b > a.
  SparseMatrix pattern(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  pattern.resizeNonZeros(static_cast<Eigen::Index>(n + sorted_keys.size()));  // at most
  int* outer = pattern.outerIndexPtr();
  int* inner = pattern.innerIndexPtr();
  std::size_t e = 0, slot = 0;
  for (std::size_t c = 0; c < n; ++c) {
    outer[c] = static_cast<int>(slot);
    inner[slot++] = static_cast<int>(c);
    for (; e < sorted_keys.size() && (sorted_keys[e] >> 32) == c; ++e) {
      const auto row = static_cast<int>(sorted_keys[e] & 0xffffffffu);
      if (row != inner[slot - 1]) inner[slot++] = row;  // each edge once, no loop
    }
  }
  outer[n] = static_cast<int>(slot);
  pattern.resizeNonZeros(static_cast<Eigen::Index>(slot));
  std::fill(pattern.valuePtr(), pattern.valuePtr() + slot, 1.0);
  return pattern;
}

}  // namespace

HeatSolver::HeatSolver(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
HeatSolver::~HeatSolver() = default;

std::shared_ptr<const HeatSolver> HeatSolver::prepare(const Mesh& mesh,
                                                      const PrepareOptions& options) {
  const auto start = Clock::now();
  validateMesh(mesh);
  if (!(options.time_factor > 0) || !std::isfinite(options.time_factor)) {
    throw Error(ErrorCode::kInvalidInput, "time factor must be a finite positive number");
  }
  auto impl = std::make_unique<Impl>();
  const std::size_t n = mesh.vertices.size();
  impl->faces = mesh.faces;
  impl->num_vertices = n;

  CholeskyConfig config;
  // kAuto: a supernodal factorization (several times faster than CHOLMOD's
  // simplicial one on all but small meshes: 44k vertices, 69% of the prepare
  // time went to the simplicial factorization), kept supernodal for the
  // solves from kSupernodalThreshold vertices and converted to simplicial
  // below it; below kSimplicialFactorMax, simplicial throughout.
  config.supernodal = options.method == FactorMethod::kSupernodal ||
                      (options.method == FactorMethod::kAuto && n >= kSimplicialFactorMax);
  config.simplicial_solves = options.method == FactorMethod::kAuto && n < kSupernodalThreshold;
  config.solve_threads = options.parallel_solve && std::thread::hardware_concurrency() >= 2 ? 2 : 1;
  config.metis = options.ordering == Ordering::kAuto ? n >= kMetisThreshold
                                                     : options.ordering == Ordering::kMetis;

  // The input's edges sorted once, for h here, its boundary below and the
  // flips' twins (each sort had cost as much as the whole operator assembly
  // of a small mesh).
  SortedHalfedges input_halfedges = sortedHalfedges(mesh.faces);
  const std::vector<std::uint64_t>& input_edges = input_halfedges.keys;
  EdgeLengths lengths = edgeLengths(mesh, meanEdgeLength(mesh, input_edges));
  const double h = lengths.mean_edge_length;
  if (!(h > 0)) throw Error(ErrorCode::kInvalidMesh, "mesh has zero mean edge length");
  // t follows the input's mean edge length for cotan and flips, so that a
  // time factor means the same smoothing for both (CGAL's intrinsic mode uses
  // the flipped edges' mean instead: bench_accuracy showed neither choice
  // better across meshes). A size-bounded refinement takes its own (below).
  double t = options.time_factor * h * h;

  // The triangulation the operators live on: the input's, or its intrinsic
  // Delaunay triangulation over the same vertices (so results still come out
  // at the input's vertices, in its order), possibly refined with vertices
  // n..n_op-1 appended (computed on, never reported).
  Mesh intrinsic_mesh;
  const Mesh* op_mesh = &mesh;
  std::vector<std::uint32_t> inserted_on_boundary;  // by a refinement, on the input's boundary
  std::vector<std::uint64_t> intrinsic_edges;       // IntrinsicTriangulation::edges
  impl->stats.laplacian = options.laplacian;
  if (options.laplacian != LaplacianKind::kCotan) {
    const auto idt_start = Clock::now();
    IntrinsicTriangulation idt;
    bool small_mesh = false;  // under kRefineMinVertices vertices, with a size bound
    const bool may_refine = options.laplacian == LaplacianKind::kIntrinsicDelaunayRefined ||
                            options.laplacian == LaplacianKind::kAuto;
    if (may_refine) {
      RefineOptions refine;
      refine.min_angle_degrees = options.refine_min_angle;
      refine.budget = options.refine_budget;
      refine.max_circumradius = options.refine_size;
      if (options.laplacian == LaplacianKind::kAuto) {
        if (!(options.refine_auto_fraction >= 0 && options.refine_auto_fraction <= 1)) {
          throw Error(ErrorCode::kInvalidInput, "refine_auto_fraction must be in [0, 1]");
        }
        // 0 would mean "always" to RefineOptions; here it means "any bad face".
        refine.min_bad_fraction = std::max(options.refine_auto_fraction, 1e-300);
      }
      // Chew's algorithm cannot reach angles above 30° in general (it
      // would stop only at the budget); a size bound under the size floor
      // (RefineOptions::min_circumradius) would refine everything.
      if (!(refine.min_angle_degrees >= 0 && refine.min_angle_degrees <= 30) ||
          !(refine.budget >= 0 && refine.budget <= 100) ||
          !(refine.max_circumradius == 0 ||
            (refine.max_circumradius >= 0.1 && refine.max_circumradius <= 1e6))) {
        throw Error(ErrorCode::kInvalidInput,
                    "refinement needs an angle bound in [0, 30] degrees, a budget in [0, 100] and "
                    "a size bound of 0 or in [0.1, 1e6]");
      }
      // A small mesh refines to about kRefineMinVertices vertices: a finer
      // intrinsic mesh (and the smaller t it takes) is what makes the heat
      // method accurate, and at this size it costs milliseconds.
      const double min_vertices = kRefineMinVertices;
      small_mesh = refine.max_circumradius > 0 && static_cast<double>(n) < min_vertices;
      if (small_mesh) {
        const double area = faceAreas(lengths).sum();
        // Equilateral faces of side e and circumradius e / √3 would give
        // about area / (0.866 e²) vertices; Chew's refinement stops with
        // faces under the bound, about twice as many (measured), hence 0.45.
        const double side = std::sqrt(area / (0.45 * min_vertices));
        const double size = side / std::sqrt(3.0) / h;
        if (size > 0 && size < refine.max_circumradius) {
          refine.max_circumradius = size;
          refine.min_circumradius = std::min(refine.min_circumradius, 0.25 * size);
          refine.budget = std::max(refine.budget, 2.0 * min_vertices / static_cast<double>(n));
        }
      }
      idt = intrinsicDelaunayRefined(mesh, lengths, refine, &input_halfedges);
      impl->stats.refine_ms = idt.refine_ms;
      impl->stats.laplacian = idt.refined ? LaplacianKind::kIntrinsicDelaunayRefined
                                          : LaplacianKind::kIntrinsicDelaunay;
    } else {
      idt = intrinsicDelaunay(mesh, lengths, &input_halfedges);
    }
    // Only the flips needed the slots; the keys serve on (4 bytes a side:
    // 17 MB at 711k vertices).
    std::vector<std::uint32_t>().swap(input_halfedges.slots);
    impl->stats.flips = idt.flips;
    impl->stats.non_delaunay_edges = idt.non_delaunay_edges;
    impl->stats.inserted_vertices = idt.inserted;
    impl->stats.refine_left_faces =
        idt.left_small_cone + idt.left_small + idt.left_trace + idt.left_budget;

    if (idt.refined && options.refine_size > 0) {
      // The mean over face sides (an interior edge counts twice, a
      // boundary edge once): close to the mean over edges, and cheap.
      double sum = 0;
      for (const auto& l : idt.lengths.lengths) sum += l[0] + l[1] + l[2];
      const double h_refined = sum / (3.0 * static_cast<double>(idt.lengths.lengths.size()));
      if (h_refined > 0) t = options.time_factor * h_refined * h_refined;
      if (h_refined > 0 && small_mesh) {
        t *= kRefinedTimeScale;
        impl->log_direction = true;
      }
    }
    lengths = std::move(idt.lengths);
    // The operators need only the vertex count: they are built from the
    // intrinsic lengths, and inserted vertices have no position in space.
    intrinsic_mesh.vertices = mesh.vertices;
    intrinsic_mesh.vertices.resize(idt.num_vertices, Vec3{0, 0, 0});
    intrinsic_mesh.faces = std::move(idt.faces);
    intrinsic_edges = std::move(idt.edges);
    op_mesh = &intrinsic_mesh;
    inserted_on_boundary = std::move(idt.inserted_on_boundary);
    impl->stats.intrinsic_ms = msSince(idt_start);
  }
  // From here on every per-vertex quantity covers the operators' vertices.
  const std::size_t n_op = op_mesh->vertices.size();
  impl->num_operator_vertices = n_op;
  const bool check_range = options.far_field && worthFullRange(mesh, n_op, t);
  // Compact factors: a query's solves read each factor about once, so
  // storing most entries in half the bytes shortens them. Double against
  // compact factors in one process, alternating, minima of 21 queries: 711k
  // vertices 86.3 -> 58.4 ms a query, 849 -> 444 MB held; 414k 56.9 -> 37.6
  // ms, 517 -> 285 MB. Batches decode each compact block for dgemm: 711k,
  // 37.4 -> 39.8 ms a set of 16. Each stored entry carries a relative error
  // of at most 2^-21, a perturbation of the factored matrix of that order.
  // The heat system is well conditioned, and an M-matrix's solves add terms
  // of one sign: u changes by about that much relative, far below what its
  // direction field needs. The Poisson system's condition number grows with
  // the mesh, so its error was measured: against double factors, distances
  // moved by at most 3e-7 of the largest on elephant-s2, elephant-s4 and
  // fandisk-s3 (means 1e-7 relative), and by 1.6e-6 (cotan, no far field:
  // 4.8e-6) on the 4000 × 4 strip, whose long thin shape conditions it
  // worst. The heat method's own error is ~1e-2.
  const FactorOptions heat_options{.check_range = check_range, .compact = options.compact_factors};
  const FactorOptions poisson_options{.compact = options.compact_factors};
  // The factors' size follows the operators' vertex count.
  config.supernodal = options.method == FactorMethod::kSupernodal ||
                      (options.method == FactorMethod::kAuto && n_op >= kSimplicialFactorMax);
  config.simplicial_solves = options.method == FactorMethod::kAuto && n_op < kSupernodalThreshold;
  config.metis = options.ordering == Ordering::kAuto ? n_op >= kMetisThreshold
                                                     : options.ordering == Ordering::kMetis;

  // The systems to factor, assembled by assemble() below.
  struct Systems {
    SparseMatrix heat, poisson, heat_dirichlet;  // lower triangles; heat_dirichlet if wanted
    bool has_boundary = false;
    bool want_dirichlet = false;
  };
  // The operators, then the three systems' lower triangles, all on the
  // pattern of L (which stores every diagonal entry).
  auto assemble = [&] {
    Systems out;
    impl->components = connectedComponents(n_op, op_mesh->faces);
    std::vector<char> boundary_op = boundaryVertices(n, input_edges);  // of the operators' vertices
    for (std::uint32_t v = 0; v < n; ++v) {
      if (boundary_op[v]) impl->boundary_list.push_back(v);
    }
    boundary_op.resize(n_op, 0);
    for (std::uint32_t v : inserted_on_boundary) {
      boundary_op[v] = 1;
      impl->boundary_list.push_back(v);
    }
    out.has_boundary = !impl->boundary_list.empty();

    const SparseMatrix laplacian = cotanLaplacian(*op_mesh, lengths);
    const Eigen::VectorXd mass = lumpedMass(*op_mesh, lengths);
    {
      const std::vector<FaceGradient> full = faceGradients(lengths);
      impl->face_gradient.reserve(full.size());
      for (const FaceGradient& g : full) impl->face_gradient.emplace_back(g);
    }

    const SparseMatrix lower = laplacian.triangularView<Eigen::Lower>();
    std::vector<char> isolated(n_op, 0);
    {
      std::vector<char> referenced(n_op, 0);
      for (const Triangle& f : op_mesh->faces) {
        for (std::uint32_t v : f) referenced[v] = 1;
      }
      for (std::size_t v = 0; v < n_op; ++v) isolated[v] = !referenced[v];
    }
    // The heat system divided by the mean lumped mass: its diagonal is then
    // of order 1 and so are its factor and the peak of u whatever the mesh's
    // units, which the far-field trust threshold relies on (see kTrustRatio);
    // u matters only up to a factor.
    const double mean_mass = mass.sum() / static_cast<double>(std::max<std::size_t>(n_op, 1));
    const double heat_scale = mean_mass > 0 && std::isfinite(mean_mass) ? 1.0 / mean_mass : 1.0;
    SparseMatrix heat = lower * (t * heat_scale);
    for (int col = 0; col < heat.outerSize(); ++col) {
      for (SparseMatrix::InnerIterator it(heat, col); it; ++it) {
        if (it.row() == col) it.valueRef() += mass[col] * heat_scale;
      }
    }
    if (check_range) {
      impl->heat_mass.resize(n_op);
      for (std::size_t v = 0; v < n_op; ++v) impl->heat_mass[v] = mass[v] * heat_scale;
      double headroom = std::max(1.0, std::sqrt(heat.diagonal().maxCoeff()));
      for (const Impl::FaceFrame& g : impl->face_gradient) {
        headroom = std::max({headroom, 3 * std::abs(g.gx1), 3 * std::abs(g.gy[0]),
                             3 * std::abs(g.gy[1]), 3 * std::abs(g.gy[2])});
      }
      impl->heat_headroom = headroom;
    }
    // M + tL has an empty row at an unreferenced vertex. Most meshes have
    // none, and then the copy constrain() makes is skipped.
    const bool any_isolated = std::find(isolated.begin(), isolated.end(), 1) != isolated.end();
    out.heat = any_isolated ? constrain(heat, isolated) : std::move(heat);

    // L is singular once per connected component (its null space is the
    // constants on each). Fixing one vertex per component to 0 removes
    // exactly that null space; since the discrete divergence of any field
    // sums to 0 on each component, the remaining system is consistent and
    // its solution is the exact minimizer up to the per-component constant
    // that the final shift removes anyway.
    std::vector<char> fixed = isolated;
    impl->pinned.assign(impl->components.count, UINT32_MAX);
    for (std::uint32_t v = 0; v < n_op; ++v) {
      std::uint32_t& p = impl->pinned[impl->components.label[v]];
      if (p == UINT32_MAX) {
        p = v;
        fixed[v] = 1;
      }
    }
    out.poisson = constrain(lower, fixed);

    out.want_dirichlet = out.has_boundary && options.boundary != BoundaryCondition::kNeumann;
    if (out.want_dirichlet) {
      std::vector<char> clamp = isolated;
      for (std::size_t v = 0; v < n_op; ++v) clamp[v] = clamp[v] || boundary_op[v];
      out.heat_dirichlet = constrain(out.heat, clamp);
    }
    return out;
  };

  // The fill-reducing ordering and symbolic analysis need only the pattern.
  // It must be the operators' own: an ordering of the input's edges, before
  // the flips, left 1.3-3.4x larger factors (measured: 26k vertices, 106 MB
  // against 31 MB held). The input's edges are sorted already; the intrinsic
  // triangulation lists each of its edges once, half as many keys to sort as
  // its faces' (the pattern had taken 1.7 ms of the ordering's 7 at 11k
  // vertices, 10 of 63 at 44k).
  auto analyze = [&] {
    const SparseMatrix pattern =
        intrinsic_edges.empty() ? edgePattern(n_op, input_edges)
                                : edgePattern(n_op, keySorted(intrinsic_edges, n_op,
                                                              [](std::uint64_t k) { return k; }));
    return std::make_unique<const CholeskySymbolic>(pattern, config);
  };

  // With parallel_factor, two threads from here. This one orders and
  // analyzes the pattern (the longer chain: the ordering is the costliest
  // part of the analysis, METIS's half of the prepare time from 100k
  // vertices), then factors the heat system(s); a worker meanwhile assembles
  // the operators and the systems, then factors the Poisson system. The
  // chain stays on the thread that is already running: a new thread may wait
  // for a core on a loaded machine (stage trace under load: an ordering
  // thread had started 0.5-4 ms after its creation at 11k-44k vertices, and
  // a Poisson thread created at the factorization 1-3 ms late).
  Systems systems;
  std::unique_ptr<const CholeskySymbolic> symbolic;
  std::exception_ptr analyze_failure, failure, worker_failure;
  const auto analyze_start = Clock::now();
  if (options.parallel_factor) {
    std::latch assembled(1), analyzed(1);
    std::thread worker([&] {
      try {
        systems = assemble();
      } catch (...) {
        worker_failure = std::current_exception();
      }
      assembled.count_down();
      analyzed.wait();
      if (worker_failure || !symbolic) return;
      try {
        impl->poisson =
            std::make_unique<CholeskyFactor>(*symbolic, systems.poisson, poisson_options);
      } catch (...) {
        worker_failure = std::current_exception();
      }
    });
    try {
      symbolic = analyze();
    } catch (...) {
      analyze_failure = std::current_exception();
    }
    impl->stats.analyze_ms = msSince(analyze_start);
    analyzed.count_down();
    assembled.wait();
    const auto factor_start = Clock::now();
    if (symbolic && !worker_failure) {
      try {
        impl->heat_neumann =
            std::make_unique<CholeskyFactor>(*symbolic, systems.heat, heat_options);
        if (systems.want_dirichlet) {
          impl->heat_dirichlet =
              std::make_unique<CholeskyFactor>(*symbolic, systems.heat_dirichlet, heat_options);
        }
      } catch (...) {
        failure = std::current_exception();
      }
    }
    worker.join();
    impl->stats.factor_ms = msSince(factor_start);
  } else {
    try {
      systems = assemble();
      symbolic = analyze();
      impl->stats.analyze_ms = msSince(analyze_start);
      const auto factor_start = Clock::now();
      impl->heat_neumann = std::make_unique<CholeskyFactor>(*symbolic, systems.heat, heat_options);
      if (systems.want_dirichlet) {
        impl->heat_dirichlet =
            std::make_unique<CholeskyFactor>(*symbolic, systems.heat_dirichlet, heat_options);
      }
      impl->poisson = std::make_unique<CholeskyFactor>(*symbolic, systems.poisson, poisson_options);
      impl->stats.factor_ms = msSince(factor_start);
    } catch (...) {
      failure = std::current_exception();
    }
  }
  for (const std::exception_ptr& e : {analyze_failure, worker_failure, failure}) {
    if (e) std::rethrow_exception(e);
  }
  const bool has_boundary = systems.has_boundary;
  if (op_mesh != &mesh) impl->intrinsic_faces = std::move(intrinsic_mesh.faces);

  impl->boundary_condition = has_boundary ? options.boundary : BoundaryCondition::kNeumann;
  impl->stats.time_step = t;
  impl->stats.mean_edge_length = h;
  impl->stats.components = impl->components.count;
  impl->far_field = options.far_field;
  impl->parallel_solve = options.parallel_solve;
  impl->stats.far_field = options.far_field;
  impl->full_range = options.far_field && impl->heat_neumann->fullRange() &&
                     (!impl->heat_dirichlet || impl->heat_dirichlet->fullRange());
  impl->stats.full_range_heat = impl->full_range;
  if (!impl->full_range) impl->heat_mass = {};
  impl->stats.boundary_vertices = impl->boundary_list.size();
  impl->stats.mollify_delta = lengths.mollify_delta;
  impl->stats.supernodal = config.supernodal && !config.simplicial_solves;
  impl->stats.metis = config.metis;
  impl->stats.parallel_solve = impl->poisson->solveThreads() > 1;

  // Query order (see Impl::rank): every factor comes from one symbolic
  // analysis, so they share the row order (checked: a solve in query order
  // with another factor's order would be wrong, not slow).
  const int* order = impl->poisson->supernodalOrder();
  auto sharesOrder = [&](const std::unique_ptr<CholeskyFactor>& factor) {
    const int* other = factor ? factor->supernodalOrder() : order;
    return other != nullptr && std::equal(order, order + n_op, other);
  };
  if (order != nullptr && sharesOrder(impl->heat_neumann) && sharesOrder(impl->heat_dirichlet)) {
    std::vector<std::uint32_t> rank(n_op);
    for (std::size_t i = 0; i < n_op; ++i)
      rank[static_cast<std::size_t>(order[i])] = static_cast<std::uint32_t>(i);
    if (impl->intrinsic_faces.empty()) impl->intrinsic_faces = impl->faces;
    for (Triangle& f : impl->intrinsic_faces) {
      for (std::uint32_t& v : f) v = rank[v];
    }
    sortFacesByRank(impl->intrinsic_faces, impl->face_gradient, n_op);
    const auto [low_end, high_end] =
        bestFaceSplit(impl->intrinsic_faces, impl->face_gradient, n_op);
    impl->face_split = {high_end > 0, low_end, high_end};
    std::vector<std::uint32_t> label(n_op);
    for (std::size_t v = 0; v < n_op; ++v) label[rank[v]] = impl->components.label[v];
    impl->components.label = std::move(label);
    for (std::uint32_t& p : impl->pinned) p = rank[p];
    for (std::uint32_t& v : impl->boundary_list) v = rank[v];
    if (!impl->heat_mass.empty()) {
      std::vector<double> mass(n_op);
      for (std::size_t v = 0; v < n_op; ++v) mass[rank[v]] = impl->heat_mass[v];
      impl->heat_mass = std::move(mass);
    }
    impl->rank = std::move(rank);
  }

  std::size_t bytes = impl->heat_neumann->bytes() + impl->poisson->bytes();
  if (impl->heat_dirichlet) bytes += impl->heat_dirichlet->bytes();
  bytes += impl->face_gradient.size() * sizeof(Impl::FaceFrame);
  bytes += (impl->faces.size() + impl->intrinsic_faces.size()) * sizeof(Triangle);
  bytes += n_op * sizeof(std::uint32_t);  // component labels
  bytes += impl->boundary_list.size() * sizeof(std::uint32_t);
  bytes += impl->pinned.size() * sizeof(std::uint32_t);
  bytes += impl->heat_mass.size() * sizeof(double);
  bytes += impl->rank.size() * sizeof(std::uint32_t);
  impl->bytes = bytes + sizeof(Impl);
  // Give the preparation's freed temporaries (matrices, flip structures,
  // CHOLMOD workspace) back to the system, so that the process's resident
  // memory tracks bytesHeld(), which the server's cache budgets by.
  if (n_op >= kTrimMin) malloc_trim(0);
  impl->stats.prepare_ms = msSince(start);
  return std::shared_ptr<const HeatSolver>(new HeatSolver(std::move(impl)));
}

void HeatSolver::checkSources(std::span<const Source> sources) const {
  if (sources.empty()) throw Error(ErrorCode::kInvalidInput, "source set is empty");
  for (std::size_t s = 0; s < sources.size(); ++s) {
    const Source& src = sources[s];
    if (src.kind == Source::Kind::kVertex) {
      if (src.vertex >= impl_->num_vertices) {
        throw Error(ErrorCode::kOutOfRange, "source " + std::to_string(s) + ": vertex " +
                                                std::to_string(src.vertex) + " is out of range (" +
                                                std::to_string(impl_->num_vertices) + " vertices)");
      }
      continue;
    }
    if (src.point.face >= impl_->faces.size()) {
      throw Error(ErrorCode::kOutOfRange,
                  "source " + std::to_string(s) + ": face " + std::to_string(src.point.face) +
                      " is out of range (" + std::to_string(impl_->faces.size()) + " faces)");
    }
    double sum = 0;
    for (double b : src.point.bary) {
      if (!std::isfinite(b) || b < 0) {
        throw Error(
            ErrorCode::kInvalidInput,
            "source " + std::to_string(s) + ": barycentric weights must be finite and nonnegative");
      }
      sum += b;
    }
    if (!(sum > 0)) {
      throw Error(ErrorCode::kInvalidInput,
                  "source " + std::to_string(s) + ": barycentric weights sum to zero");
    }
  }
}

constexpr std::uint8_t kUntrusted = 255;

// -area · ∇u/|∇u| for one face's gradient (gx, gy), into (xx, xy); false
// where u is flat or not finite there (no direction: X = 0). Far from the
// source |∇u| can be ~1e-200 or less, where gx² + gy² underflows to 0 long
// before gx and gy do, and a full-range heat (see kHeatPeak) peaks near
// 1e290, where it overflows: such gradients are scaled before squaring
// (only those: the field pass is among a query's costliest steps). By a
// power of 2, 1 / 2^e for m's exponent e: exact, so the direction comes out
// bit for bit as from the gradient unscaled, and a heat scaled by a power
// of 2 (as scaleToPeak scales it) gives the same distances as one that is not.
inline bool areaWeightedDirection(double gx, double gy, double area, double& xx, double& xy) {
  const double m = std::max(std::abs(gx), std::abs(gy));
  if (!(m > 0) || !std::isfinite(m)) return false;
  if (m < 1e-140 || m > 1e140) {
    // Biased exponents: m's is e (0 if subnormal, at most 2046: m is
    // finite), 1 / 2^(e - 1023)'s is 2046 - e (at least 1: normal).
    const std::uint64_t e = std::bit_cast<std::uint64_t>(m) >> 52;
    const double f = std::bit_cast<double>((e == 2046 ? 1 : 2046 - e) << 52);
    gx *= f;
    gy *= f;
  }
  const double s = -area / std::sqrt(gx * gx + gy * gy);
  xx = gx * s;
  xy = gy * s;
  return true;
}

// A face's corners in the field step's vertex-major copies: each corner's
// kc values of u and of the divergence and, with far-field sets, its kc
// stages (null without).
struct FaceCorners {
  std::array<const double*, 3> u;
  std::array<double*, 3> d;
  std::array<const std::uint8_t*, 3> s{};
  FaceCorners(const Triangle& t, const double* ut, double* dt, const std::uint8_t* stages,
              std::size_t kc)
      : u{ut + t[0] * kc, ut + t[1] * kc, ut + t[2] * kc},
        d{dt + t[0] * kc, dt + t[1] * kc, dt + t[2] * kc} {
    if (stages != nullptr) s = {stages + t[0] * kc, stages + t[1] * kc, stages + t[2] * kc};
  }
};

// The field step's loads at a face's corners, asked for a few faces ahead:
// the faces come in about the order of their rows (sortFacesByRank), but
// not closely enough for the hardware to guess which rows are next, and
// the rows of a chunk's work vectors are one cache line each. Batches of
// 16, field step per set (medians of 7-15, alternating in one process):
// 104k vertices 0.66 -> 0.55 ms, 711k 4.94 -> 3.85 ms, 1.66M 12.7 -> 9.8
// ms; 44k the same (0.23 ms). 32 faces ahead did as well as 16 at 1.66M.
constexpr std::size_t kFieldPrefetch = 16;
inline void prefetchCorners(const Triangle& t, const double* ut, double* dt,
                            const std::uint8_t* stages, const double* ut_next, std::size_t kc) {
  for (std::uint32_t v : t) {
    __builtin_prefetch(ut + v * kc);
    __builtin_prefetch(dt + v * kc, 1);
    if (stages != nullptr) __builtin_prefetch(stages + v * kc);
    if (ut_next != nullptr) __builtin_prefetch(ut_next + v * kc);
  }
}

// Column j's values at face t's corners: for a far-field set, those of the
// field of the highest stage at its corners (false where that is
// untrusted). Column: HeatSolver::Impl::FieldColumn.
template <class Column>
inline bool cornerValues(const Triangle& t, const FaceCorners& fc, const Column& col, std::size_t j,
                         double& a, double& b, double& c) {
  a = fc.u[0][j], b = fc.u[1][j], c = fc.u[2][j];
  if (fc.s[0] == nullptr || col.stage == nullptr) return true;
  const std::uint8_t st = std::max({fc.s[0][j], fc.s[1][j], fc.s[2][j]});
  if (st == kUntrusted) return false;
  if (st > 0) {
    const double* field = (*col.fields)[st];
    const std::ptrdiff_t stride = (*col.strides)[st];
    a = field[t[0] * stride];
    b = field[t[1] * stride];
    c = field[t[2] * stride];
  }
  return true;
}

// Column j's share of face t in the divergence, as accumulateDivergence
// computes it (the field step's scalar loop). Frame: HeatSolver::Impl::FaceFrame.
template <class Frame, class Column>
inline void addFaceColumn(const Frame& g, const Triangle& t, const FaceCorners& fc,
                          const Column& col, std::size_t j) {
  double a, b, c;
  if (!cornerValues(t, fc, col, j, a, b, c)) return;
  const double gx = g.gradX(a, b, c);
  const double gy = g.gradY(a, b, c);
  double xx, xy;
  if (!areaWeightedDirection(gx, gy, g.area, xx, xy)) return;
  fc.d[0][j] += -g.gx1 * xx + g.gy[0] * xy;
  fc.d[1][j] += g.gx1 * xx + g.gy[1] * xy;
  fc.d[2][j] += -0.0 * xx + g.gy[2] * xy;
}

// The field step of several columns with AVX2 where the CPU has it (the library is built for
// x86-64's SSE2 baseline): four columns per instruction, the operations of areaWeightedDirection
// and of the scalar loop in accumulateDivergenceFused in the same order and without FMA, so that
// results are bit for bit the scalar ones (checked on elephant-s1, fandisk-s1, elephant-s3 and the
// 4000 x 4 strip, batches of 20). The rescaling of gradients outside [1e-140, 1e140] is vectorized
// too: with heat scaled to peak near 1e290 (kHeatPeak) that is most faces.
// 178k vertices, batches of 16, field step per set (means of 20 batches,
// alternating with the scalar loop): 2.97-3.14 -> 2.30-2.54 ms. `ut` and
// `dt` hold kc values per vertex (vertex-major). HEATGEO_NO_AVX2 in the
// environment keeps the scalar loop.
const bool kFieldAvx2 = std::getenv("HEATGEO_NO_AVX2") == nullptr && __builtin_cpu_supports("avx2");

// A face corner's values in four columns (see fieldsAvx2): `own` (its own
// stage's) where its stage `bytes` equals the face's `st`, those at `next`
// (the next stage's) where it is one below; lanes where it is neither are
// set in `far_below`.
__attribute__((target("avx2"))) inline __m256d cornerAtStage(__m128i bytes, __m256i st, __m256d own,
                                                             const double* next,
                                                             __m256i& far_below) {
  const __m256i s64 = _mm256_cvtepu8_epi64(bytes);
  const __m256i at = _mm256_cmpeq_epi64(s64, st);
  const __m256i below = _mm256_cmpeq_epi64(_mm256_add_epi64(s64, _mm256_set1_epi64x(1)), st);
  far_below = _mm256_or_si256(
      far_below, _mm256_andnot_si256(_mm256_or_si256(at, below), _mm256_set1_epi64x(-1)));
  if (_mm256_movemask_pd(_mm256_castsi256_pd(below)) == 0) return own;
  return _mm256_blendv_pd(_mm256_loadu_pd(next), own, _mm256_castsi256_pd(at));
}

// Far-field sets too: `stages` (null if none) holds kc stage bytes per
// vertex (0 for plain columns), column j's later fields are cols[j]'s,
// `ut` holds each vertex's value in the field of its own stage and `ut_next`
// in the next stage's. A face takes every column's values from the field of
// the highest stage at its corners (untrusted: no direction), as in the
// scalar loop: a corner at that stage reads ut, a corner one stage below it
// ut_next, and a group of four columns with a corner further below (rare)
// reads the fields themselves. Where all of a group's stages are 0 (most
// faces) it runs as a plain one. Bit for bit the scalar loop's results too
// (batches of 11 and 16 on a 41k sphere with m = 0.01, 16 on fandisk-s2 with
// m = 0.02, both with continuations). 1.66M vertices, a batch's chunk of 8
// with far fields: field step 250-320 -> 170-220 ms (with the stages'
// copies below, 100-120 ms).
// Frame: HeatSolver::Impl::FaceFrame; Column: HeatSolver::Impl::FieldColumn.
template <class Frame, class Column>
__attribute__((target("avx2"))) void fieldsAvx2(const std::vector<Triangle>& faces,
                                                const Frame* frames, std::size_t face_begin,
                                                std::size_t face_end, const double* ut, double* dt,
                                                std::size_t kc, const std::uint8_t* stages,
                                                const double* ut_next, const Column* cols) {
  const __m256d small = _mm256_set1_pd(1e-140), large = _mm256_set1_pd(1e140);
  const __m256d negative_zero = _mm256_set1_pd(-0.0), zero = _mm256_setzero_pd();
  const __m256d infinity = _mm256_set1_pd(std::numeric_limits<double>::infinity());
  const __m256i e2046 = _mm256_set1_epi64x(2046), one = _mm256_set1_epi64x(1);
  const std::size_t vector_cols = kc / 4 * 4;
  for (std::size_t f = face_begin; f < face_end; ++f) {
    const Triangle& t = faces[f];
    const Frame& g = frames[f];
    if (f + kFieldPrefetch < face_end) {
      prefetchCorners(faces[f + kFieldPrefetch], ut, dt, stages, ut_next, kc);
    }
    const FaceCorners fc(t, ut, dt, stages, kc);
    const double* n0 = stages ? ut_next + t[0] * kc : nullptr;
    const double* n1 = stages ? ut_next + t[1] * kc : nullptr;
    const double* n2 = stages ? ut_next + t[2] * kc : nullptr;
    const __m256d gx1 = _mm256_set1_pd(g.gx1), neg_gx1 = _mm256_set1_pd(-g.gx1);
    const __m256d gy0 = _mm256_set1_pd(g.gy[0]), gy1 = _mm256_set1_pd(g.gy[1]),
                  gy2 = _mm256_set1_pd(g.gy[2]);
    const __m256d neg_area = _mm256_set1_pd(-g.area);
    for (std::size_t j = 0; j < vector_cols; j += 4) {
      __m256d a = _mm256_loadu_pd(fc.u[0] + j), b = _mm256_loadu_pd(fc.u[1] + j),
              c = _mm256_loadu_pd(fc.u[2] + j);
      __m256d trusted = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
      if (stages != nullptr) {
        std::uint32_t w0, w1, w2;
        std::memcpy(&w0, fc.s[0] + j, 4);
        std::memcpy(&w1, fc.s[1] + j, 4);
        std::memcpy(&w2, fc.s[2] + j, 4);
        if ((w0 | w1 | w2) != 0) {
          const __m128i b0 = _mm_cvtsi32_si128(static_cast<int>(w0));
          const __m128i b1 = _mm_cvtsi32_si128(static_cast<int>(w1));
          const __m128i b2 = _mm_cvtsi32_si128(static_cast<int>(w2));
          const __m256i st = _mm256_cvtepu8_epi64(_mm_max_epu8(_mm_max_epu8(b0, b1), b2));
          trusted = _mm256_castsi256_pd(_mm256_xor_si256(
              _mm256_cmpeq_epi64(st, _mm256_set1_epi64x(kUntrusted)), _mm256_set1_epi64x(-1)));
          // Per corner: at the face's stage (ut), or one below it (ut_next).
          __m256i far_below = _mm256_setzero_si256();
          a = cornerAtStage(b0, st, a, n0 + j, far_below);
          b = cornerAtStage(b1, st, b, n1 + j, far_below);
          c = cornerAtStage(b2, st, c, n2 + j, far_below);
          if (_mm256_movemask_pd(_mm256_and_pd(trusted, _mm256_castsi256_pd(far_below))) != 0) {
            alignas(32) double av[4], bv[4], cv[4];
            for (std::size_t l = 0; l < 4; ++l) {
              cornerValues(t, fc, cols[j + l], j + l, av[l], bv[l], cv[l]);
            }
            a = _mm256_load_pd(av);
            b = _mm256_load_pd(bv);
            c = _mm256_load_pd(cv);
          }
        }
      }
      __m256d gx = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(neg_gx1, a), _mm256_mul_pd(gx1, b)),
                                 _mm256_mul_pd(negative_zero, c));
      __m256d gy = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(gy0, a), _mm256_mul_pd(gy1, b)),
                                 _mm256_mul_pd(gy2, c));
      // areaWeightedDirection, lane by lane: m = max(|gx|, |gy|); no
      // direction unless 0 < m < inf; outside [1e-140, 1e140] gx and gy
      // scaled by 1 / 2^(e - 1023), e m's biased exponent (m is normal here).
      const __m256d m =
          _mm256_max_pd(_mm256_andnot_pd(negative_zero, gx), _mm256_andnot_pd(negative_zero, gy));
      const __m256d valid =
          _mm256_and_pd(trusted, _mm256_and_pd(_mm256_cmp_pd(m, zero, _CMP_GT_OQ),
                                               _mm256_cmp_pd(m, infinity, _CMP_LT_OQ)));
      if (_mm256_movemask_pd(valid) == 0) continue;
      const __m256d ordinary =
          _mm256_and_pd(_mm256_cmp_pd(m, small, _CMP_GE_OQ), _mm256_cmp_pd(m, large, _CMP_LE_OQ));
      if (_mm256_movemask_pd(ordinary) != 0xf) {
        const __m256i e = _mm256_srli_epi64(_mm256_castpd_si256(m), 52);
        const __m256i top = _mm256_cmpeq_epi64(e, e2046);
        const __m256i scale_exponent = _mm256_blendv_epi8(_mm256_sub_epi64(e2046, e), one, top);
        const __m256d scale = _mm256_castsi256_pd(_mm256_slli_epi64(scale_exponent, 52));
        const __m256d rescale = _mm256_andnot_pd(ordinary, valid);
        gx = _mm256_blendv_pd(gx, _mm256_mul_pd(gx, scale), rescale);
        gy = _mm256_blendv_pd(gy, _mm256_mul_pd(gy, scale), rescale);
      }
      const __m256d s = _mm256_div_pd(
          neg_area, _mm256_sqrt_pd(_mm256_add_pd(_mm256_mul_pd(gx, gx), _mm256_mul_pd(gy, gy))));
      const __m256d xx = _mm256_mul_pd(gx, s), xy = _mm256_mul_pd(gy, s);
      // Faces without a direction add nothing (not even +0 to a -0).
      const __m256d add0 = _mm256_add_pd(_mm256_mul_pd(neg_gx1, xx), _mm256_mul_pd(gy0, xy));
      const __m256d add1 = _mm256_add_pd(_mm256_mul_pd(gx1, xx), _mm256_mul_pd(gy1, xy));
      const __m256d add2 = _mm256_add_pd(_mm256_mul_pd(negative_zero, xx), _mm256_mul_pd(gy2, xy));
      const __m256d old0 = _mm256_loadu_pd(fc.d[0] + j), old1 = _mm256_loadu_pd(fc.d[1] + j),
                    old2 = _mm256_loadu_pd(fc.d[2] + j);
      _mm256_storeu_pd(fc.d[0] + j, _mm256_blendv_pd(old0, _mm256_add_pd(old0, add0), valid));
      _mm256_storeu_pd(fc.d[1] + j, _mm256_blendv_pd(old1, _mm256_add_pd(old1, add1), valid));
      _mm256_storeu_pd(fc.d[2] + j, _mm256_blendv_pd(old2, _mm256_add_pd(old2, add2), valid));
    }
    for (std::size_t j = vector_cols; j < kc; ++j) addFaceColumn(g, t, fc, cols[j], j);
  }
}

bool HeatSolver::Impl::scaleToPeak(double* column, std::ptrdiff_t stride,
                                   std::span<const std::uint32_t> rows) const {
  if (!full_range) return false;
  double bound = 0;  // on u: max b_j / M_jj (see kHeatPeak)
  for (std::uint32_t v : rows) {
    const double b = column[v * stride];
    if (b == 0) continue;
    const double m = heat_mass[v];
    if (!(m > 0)) return false;  // an unreferenced vertex: no mass, no bound
    bound = std::max(bound, b / m);
  }
  if (!(bound > 0) || !std::isfinite(bound)) return false;
  // A power of 2: exact, so that where no heat underflows either way the
  // distances are bit for bit those of the unscaled heat (see
  // areaWeightedDirection).
  const double scale = std::exp2(std::floor(std::log2(kHeatPeak / (heat_headroom * bound))));
  if (!(scale >= 1) || !std::isfinite(scale)) return false;
  for (std::uint32_t v : rows) column[v * stride] *= scale;
  return true;
}

void HeatSolver::Impl::solveInQueryOrder(const CholeskyFactor& factor, const double* b, double* x,
                                         std::size_t ncols, const std::vector<char>* wanted) const {
  if (!rank.empty()) {
    factor.solveInFactorOrder(b, x, ncols, wanted, solveThreadsHere());
  } else if (wanted) {
    factor.solve(b, x, ncols, *wanted, solveThreadsHere());
  } else {
    factor.solve(b, x, ncols, solveThreadsHere());
  }
}

void HeatSolver::Impl::heatSolve(Eigen::Ref<const Eigen::MatrixXd> rhs,
                                 Eigen::Ref<Eigen::MatrixXd> u,
                                 const std::vector<char>* wanted) const {
  const Eigen::Index k = rhs.cols();
  auto solveWith = [&](const CholeskyFactor& factor, const double* b, double* x) {
    solveInQueryOrder(factor, b, x, static_cast<std::size_t>(k), wanted);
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
    solveWith(*heat_neumann, rhs.data(), u.data());
    return;
  }
  PooledMatrix rhs_d_buffer(rhs.rows(), k);
  WorkMatrix& rhs_d = *rhs_d_buffer;
  rhs_d = rhs;
  for (std::uint32_t v : boundary_list) rhs_d.row(v).setZero();
  PooledMatrix ud_buffer(rhs.rows(), k);
  WorkMatrix& ud = *ud_buffer;
  // The two heat solves are independent: on large meshes run them side by
  // side (each is memory-bound on its own factor).
  if (need_neumann && rhs.rows() >= kParallelSolveMin && parallel_solve &&
      !serialSolves()) {
    std::exception_ptr failure;
    std::thread neumann([&] {
      try {
        solveWith(*heat_neumann, rhs.data(), u.data());
      } catch (...) {
        failure = std::current_exception();
      }
    });
    solveWith(*heat_dirichlet, rhs_d.data(), ud.data());
    neumann.join();
    if (failure) std::rethrow_exception(failure);
  } else {
    if (need_neumann) solveWith(*heat_neumann, rhs.data(), u.data());
    solveWith(*heat_dirichlet, rhs_d.data(), ud.data());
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

void HeatSolver::Impl::accumulateDivergence(const std::vector<const double*>& fields,
                                            const std::vector<std::uint8_t>* stage, double* div,
                                            std::size_t face_begin, std::size_t face_end) const {
  const std::vector<Triangle>& op_faces = operatorFaces();
  for (std::size_t f = face_begin; f < face_end; ++f) {
    const Triangle& t = op_faces[f];
    const double* uc = fields[0];
    if (stage) {
      const std::uint8_t s = std::max({(*stage)[t[0]], (*stage)[t[1]], (*stage)[t[2]]});
      if (s == kUntrusted) continue;
      uc = fields[s];
    }
    const FaceFrame& fg = face_gradient[f];
    const double u0 = uc[t[0]], u1 = uc[t[1]], u2 = uc[t[2]];
    const double gx = fg.gradX(u0, u1, u2);
    const double gy = fg.gradY(u0, u1, u2);
    double xx, xy;  // area-weighted X
    if (!areaWeightedDirection(gx, gy, fg.area, xx, xy)) continue;
    div[t[0]] += -fg.gx1 * xx + fg.gy[0] * xy;
    div[t[1]] += fg.gx1 * xx + fg.gy[1] * xy;
    div[t[2]] += -0.0 * xx + fg.gy[2] * xy;
  }
}

void HeatSolver::Impl::accumulateDivergenceFused(Eigen::Ref<const Eigen::MatrixXd> u,
                                                 std::span<const FieldColumn> cols,
                                                 Eigen::Ref<Eigen::MatrixXd> div, bool two_threads,
                                                 double* u_rows, double* div_rows) const {
  // Vertex-major copies (one column of ut per vertex): a face's three
  // corners then read and write contiguous runs of kc values, and the face
  // data is read once for all columns. A far-field set's faces past its
  // first field read their later field in place. The arithmetic per column
  // is that of accumulateDivergence, in the same order, so results are
  // identical.
  const auto kc = static_cast<Eigen::Index>(cols.size());
  const auto n = static_cast<Eigen::Index>(num_operator_vertices);
  // With u_rows (and div_rows) the caller has them vertex-major already,
  // every column in order: no copies (far-field sets' values in u_rows are
  // overwritten: see ut_own below).
  std::optional<PooledMatrix> ut_buffer, dt_buffer, ut_next_buffer;
  if (u_rows == nullptr) ut_buffer.emplace(kc, n);
  if (div_rows == nullptr) dt_buffer.emplace(kc, n);
  const double* ut = u_rows ? u_rows : (*ut_buffer)->data();
  double* dt = div_rows ? div_rows : (*dt_buffer)->data();
  // The copies in and out go vertex by vertex, all columns at once: a
  // matrix row at a time wrote (or read) every cache line of ut (dt) kc
  // times, ~23 MB each time at 711k vertices (the field step of a batch of
  // 16 there, medians of 20 chunks, 14.1 -> 13.4 ms a set).
  std::vector<const double*> in(static_cast<std::size_t>(kc));
  std::vector<double*> out(static_cast<std::size_t>(kc));
  for (Eigen::Index j = 0; j < kc && u_rows == nullptr; ++j) {
    in[static_cast<std::size_t>(j)] = u.col(cols[static_cast<std::size_t>(j)].column).data();
  }
  for (Eigen::Index j = 0; j < kc && div_rows == nullptr; ++j) {
    out[static_cast<std::size_t>(j)] = div.col(cols[static_cast<std::size_t>(j)].column).data();
  }
  // On two threads (see FaceSplit) each takes half of the vertices to copy
  // and half of the faces, whose corners are its own vertices.
  const bool split = two_threads && face_split.valid;
  auto inBoth = [&](const auto& part) {  // part(v0, v1) over [0, n)
    if (!split) {
      part(Eigen::Index{0}, n);
      return;
    }
    std::thread second([&] { part(n / 2, n); });
    part(Eigen::Index{0}, n / 2);
    second.join();
  };
  const bool plain = std::none_of(cols.begin(), cols.end(),
                                  [](const FieldColumn& c) { return c.stage != nullptr; });
  // Far-field sets' stages vertex-major too (0 for plain sets): a face's
  // three corners then read kc bytes each in one place, where each set's
  // own vector cost three loads at random per set (1.66M vertices: most of
  // a batch's field step). And so are their values in the next stage's
  // field (ut_next; ut holds those in their own stage's: see fieldsAvx2).
  std::vector<std::uint8_t> stages;
  if (!plain) {
    resizeAdvised(stages, static_cast<std::size_t>(n * kc));
    ut_next_buffer.emplace(kc, n);
  }
  struct FarColumn {  // a far-field set's column, its stages and fields
    std::size_t j;
    const std::uint8_t* stage;
    const double* const* fields;
    const std::ptrdiff_t* strides;
    std::size_t count;
  };
  std::vector<FarColumn> far_columns;
  for (std::size_t j = 0; j < cols.size(); ++j) {
    if (cols[j].stage == nullptr) continue;
    far_columns.push_back({j, cols[j].stage->data(), cols[j].fields->data(),
                           cols[j].strides->data(), cols[j].fields->size()});
  }
  inBoth([&](Eigen::Index v0, Eigen::Index v1) {
    if (u_rows == nullptr) {
      double* ut_own = (*ut_buffer)->data();
      for (Eigen::Index v = v0; v < v1; ++v) {
        double* to = ut_own + v * kc;
        for (Eigen::Index j = 0; j < kc; ++j) to[j] = in[static_cast<std::size_t>(j)][v];
      }
    }
    std::fill(dt + v0 * kc, dt + v1 * kc, 0.0);
    if (plain) return;
    // A far-field set's stage (0 for the others, as `stages` starts), and
    // its values in its own stage's field and in the next one's (see
    // fieldsAvx2).
    double* const ut_own = u_rows ? u_rows : (*ut_buffer)->data();
    double* const next = (*ut_next_buffer)->data();
    for (Eigen::Index v = v0; v < v1; ++v) {
      std::uint8_t* to = stages.data() + v * kc;
      double* own = ut_own + v * kc;
      double* nx = next + v * kc;
      for (const FarColumn& fc : far_columns) {
        const std::uint8_t st = fc.stage[v];
        to[fc.j] = st;
        if (st == kUntrusted) {
          own[fc.j] = nx[fc.j] = 0.0;
          continue;
        }
        if (st != 0) own[fc.j] = fc.fields[st][v * fc.strides[st]];
        nx[fc.j] = st + 1u < fc.count ? fc.fields[st + 1u][v * fc.strides[st + 1u]] : 0.0;
      }
    }
  });
  const std::vector<Triangle>& op_faces = operatorFaces();
  auto faceRange = [&](std::size_t face_begin, std::size_t face_end) {
    if (kFieldAvx2 && kc >= 4) {
      fieldsAvx2(op_faces, face_gradient.data(), face_begin, face_end, ut, dt,
                 static_cast<std::size_t>(kc), plain ? nullptr : stages.data(),
                 plain ? nullptr : (*ut_next_buffer)->data(), cols.data());
      return;
    }
    for (std::size_t f = face_begin; f < face_end; ++f) {
      const Triangle& t = op_faces[f];
      if (f + kFieldPrefetch < face_end) {
        prefetchCorners(op_faces[f + kFieldPrefetch], ut, dt, plain ? nullptr : stages.data(),
                        nullptr, static_cast<std::size_t>(kc));
      }
      const FaceCorners fc(t, ut, dt, plain ? nullptr : stages.data(),
                           static_cast<std::size_t>(kc));
      for (std::size_t j = 0; j < cols.size(); ++j) {
        addFaceColumn(face_gradient[f], t, fc, cols[j], j);
      }
    }
  };
  if (split) {
    std::thread second([&] { faceRange(face_split.low_end, face_split.high_end); });
    faceRange(0, face_split.low_end);
    second.join();
    faceRange(face_split.high_end, op_faces.size());
  } else {
    faceRange(0, op_faces.size());
  }
  if (div_rows != nullptr) return;
  inBoth([&](Eigen::Index v0, Eigen::Index v1) {
    for (Eigen::Index v = v0; v < v1; ++v) {
      const double* from = dt + v * kc;
      for (Eigen::Index j = 0; j < kc; ++j) out[static_cast<std::size_t>(j)][v] += from[j];
    }
  });
}

int HeatSolver::Impl::continueFarField(
    std::span<FarField> sets, std::vector<std::unique_ptr<PooledMatrix>>* stage_rows) const {
  const auto n = static_cast<Eigen::Index>(num_operator_vertices);
  // The scans run on two threads on large meshes, each on half of the rows
  // or faces (at 1.66M vertices, on one they were a fifth of a far-field
  // chunk's time).
  const bool two = parallel_solve && n >= kParallelSolveMin && !serialSolves();
  const bool by_rows = stage_rows != nullptr;
  const auto kc = static_cast<Eigen::Index>(kBatchChunk);  // by rows: the chunk's columns
  // Per vertex, bit i for open set i (a chunk's sets, kBatchChunk at most):
  // its stage there is untrusted, or is this step's. Per thread, for its
  // half of the faces: the frontier's bits, and the rows wanted.
  static_assert(kBatchChunk <= 8, "a set's bit in a byte");
  const auto nv = static_cast<std::size_t>(n);
  std::vector<std::uint8_t> untrusted_bits(nv), stage_bits(nv);
  std::array<std::vector<std::uint8_t>, 2> front_bits;
  std::array<std::vector<char>, 2> wanted;
  std::vector<std::size_t> open(sets.size());
  for (std::size_t j = 0; j < sets.size(); ++j) {
    open[j] = j;
    sets[j].extra.reserve(kMaxContinuations);  // `fields` points into it
  }
  auto rowsOf = [n](std::size_t part, std::size_t parts) { return partOf(n, part, parts); };
  const std::vector<Triangle>& op_faces = operatorFaces();
  int solves = 0;
  for (int s = 0; s < kMaxContinuations && !open.empty(); ++s) {
    // Per set: the frontier, stage-s vertices sharing a face with an
    // untrusted one, carries its heat (scaled to peak 1) into the next solve.
    // Open set i's right-hand side is column i, or by rows the set's own
    // column of the chunk (row v's values at v kc).
    auto rhs_buffer = std::make_unique<PooledMatrix>(
        by_rows ? kc : n, by_rows ? n : static_cast<Eigen::Index>(open.size()));
    WorkMatrix& rhs = **rhs_buffer;
    rhs.setZero();
    const std::ptrdiff_t row_stride = by_rows ? kc : 1;
    auto columnOf = [&](std::size_t i) {
      return by_rows ? sets[open[i]].column : static_cast<Eigen::Index>(i);
    };
    auto rhsColumn = [&](Eigen::Index col) { return rhs.data() + (by_rows ? col : col * n); };
    // Each open set's stage and this step's field, and its field's stride.
    std::array<const std::uint8_t*, kBatchChunk> stage_of{};
    std::array<const double*, kBatchChunk> field_of{};
    std::array<std::ptrdiff_t, kBatchChunk> field_stride{};
    for (std::size_t i = 0; i < open.size(); ++i) {
      const FarField& ff = sets[open[i]];
      stage_of[i] = ff.stage.data();
      field_of[i] = ff.fields[static_cast<std::size_t>(s)];
      field_stride[i] = ff.strides[static_cast<std::size_t>(s)];
    }
    // The rows this solve must get right, for every set: the corners of
    // faces with an untrusted corner (the untrusted vertices, which it may
    // trust, and their neighbours, which faces newly trusted read). Nothing
    // else reads it, so its backward solve skips the rest of the factor.
    // Every set's scans in one pass over the vertices, one over the faces
    // (each thread on half of them) and one over the frontier, where a pass
    // per set had read the faces once for each (at 1.66M vertices, a
    // chunk's scans 36-58 ms a step).
    sharedOut(two, [&](std::size_t part, std::size_t parts) {
      const auto [v0, v1] = rowsOf(part, parts);
      for (Eigen::Index v = v0; v < v1; ++v) {
        unsigned untrusted = 0, at_stage = 0;
        for (std::size_t i = 0; i < open.size(); ++i) {
          const std::uint8_t st = stage_of[i][v];
          untrusted |= unsigned{st == kUntrusted} << i;
          at_stage |= unsigned{st == s} << i;
        }
        untrusted_bits[static_cast<std::size_t>(v)] = static_cast<std::uint8_t>(untrusted);
        stage_bits[static_cast<std::size_t>(v)] = static_cast<std::uint8_t>(at_stage);
      }
    });
    sharedOut(two, [&](std::size_t part, std::size_t parts) {
      std::vector<std::uint8_t>& front = front_bits[part];
      std::vector<char>& want = wanted[part];
      front.assign(nv, 0);
      want.assign(nv, 0);
      const auto [f0, f1] = partOf(op_faces.size(), part, parts);
      for (std::size_t f = f0; f < f1; ++f) {
        const Triangle& t = op_faces[f];
        const unsigned untrusted =
            untrusted_bits[t[0]] | untrusted_bits[t[1]] | untrusted_bits[t[2]];
        if (untrusted == 0) continue;
        for (std::uint32_t v : t) {
          want[v] = 1;
          front[v] |= static_cast<std::uint8_t>(untrusted & stage_bits[v]);
        }
      }
    });
    // The frontier's bits and the wanted rows merged into the first
    // thread's, and each set's peak on its frontier.
    std::array<std::array<double, kBatchChunk>, 2> front_peaks{};
    std::array<unsigned, 2> any{};
    sharedOut(two, [&](std::size_t part, std::size_t parts) {
      std::array<double, kBatchChunk>& peak = front_peaks[part];
      unsigned seen = 0;
      const auto [v0, v1] = rowsOf(part, parts);
      for (Eigen::Index v = v0; v < v1; ++v) {
        unsigned front = front_bits[0][static_cast<std::size_t>(v)];
        if (parts == 2) {
          front |= front_bits[1][static_cast<std::size_t>(v)];
          front_bits[0][static_cast<std::size_t>(v)] = static_cast<std::uint8_t>(front);
          wanted[0][static_cast<std::size_t>(v)] |= wanted[1][static_cast<std::size_t>(v)];
        }
        seen |= front;
        for (; front != 0; front &= front - 1) {
          const auto i = static_cast<std::size_t>(std::countr_zero(front));
          peak[i] = std::max(peak[i], field_of[i][v * field_stride[i]]);
        }
      }
      any[part] = seen;
    });
    // Sets with a frontier of positive heat solve; each one's right-hand
    // side is its frontier's heat over that peak (its rows listed per
    // thread, in order).
    std::vector<char> scaled(open.size(), 0);  // see kHeatPeak
    std::array<double, kBatchChunk> peak_of{};
    unsigned solving_bits = 0;  // bit i: open set i solves
    for (std::size_t i = 0; i < open.size(); ++i) {
      peak_of[i] = two ? std::max(front_peaks[0][i], front_peaks[1][i]) : front_peaks[0][i];
      if (((any[0] | any[1]) >> i & 1u) && peak_of[i] > 0) solving_bits |= 1u << i;
    }
    std::array<std::array<std::vector<std::uint32_t>, kBatchChunk>, 2> front_rows;
    sharedOut(two, [&](std::size_t part, std::size_t parts) {
      const auto [v0, v1] = rowsOf(part, parts);
      for (Eigen::Index v = v0; v < v1; ++v) {
        for (unsigned front = front_bits[0][static_cast<std::size_t>(v)] & solving_bits; front != 0;
             front &= front - 1) {
          const auto i = static_cast<std::size_t>(std::countr_zero(front));
          rhsColumn(columnOf(i))[v * row_stride] = field_of[i][v * field_stride[i]] / peak_of[i];
          front_rows[part][i].push_back(static_cast<std::uint32_t>(v));
        }
      }
    });
    for (std::size_t i = 0; i < open.size(); ++i) {
      if (!(solving_bits >> i & 1u)) continue;
      std::vector<std::uint32_t>& rows = front_rows[0][i];
      rows.insert(rows.end(), front_rows[1][i].begin(), front_rows[1][i].end());
      scaled[i] = scaleToPeak(rhsColumn(columnOf(i)), row_stride, rows);
    }
    // The solved sets (a set without a frontier left is done), and by
    // columns their columns first, in order.
    std::vector<std::size_t> solved;
    std::vector<Eigen::Index> solved_column;
    for (std::size_t i = 0; i < open.size(); ++i) {
      if (!(solving_bits >> i & 1u)) continue;
      Eigen::Index col = columnOf(i);
      if (!by_rows) {
        col = static_cast<Eigen::Index>(solved.size());
        if (col != static_cast<Eigen::Index>(i)) {
          rhs.col(col) = rhs.col(static_cast<Eigen::Index>(i));
        }
      }
      scaled[solved.size()] = scaled[i];
      solved.push_back(open[i]);
      solved_column.push_back(col);
    }
    if (solved.empty()) break;
    std::optional<PooledMatrix> w_buffer;  // by columns: the solution
    const double* w = nullptr;
    if (by_rows) {
      // In place: the chunk's other columns are zero (solving eight costs
      // what solving fewer does on compact factors: see solveSupernodal).
      heat_neumann->solveInterleavedInFactorOrder(rhs.data(), static_cast<std::size_t>(kc),
                                                  &wanted[0], solveThreadsHere());
      w = rhs.data();
    } else {
      const auto solved_count = static_cast<Eigen::Index>(solved.size());
      w_buffer.emplace(n, solved_count);
      heatSolve(rhs.leftCols(solved_count), **w_buffer, &wanted[0]);
      w = (*w_buffer)->data();
    }
    ++solves;
    // Each solved set's peak, then its untrusted vertices that this solve
    // trusts: both passes split the rows over the threads, each row's sets
    // together (by rows, one cache line; a pass per set had read every row
    // once for each).
    const std::ptrdiff_t w_row = by_rows ? kc : 1;
    auto wAt = [&](std::size_t i, Eigen::Index v) {
      return w[v * w_row + (by_rows ? solved_column[i] : solved_column[i] * n)];
    };
    std::vector<double> trust(solved.size());
    std::array<std::vector<double>, 2> peaks;
    sharedOut(two, [&](std::size_t part, std::size_t parts) {
      std::vector<double>& peak = peaks[part];
      peak.assign(solved.size(), -kInf);
      const auto [v0, v1] = rowsOf(part, parts);
      for (Eigen::Index v = v0; v < v1; ++v) {
        for (std::size_t i = 0; i < solved.size(); ++i) peak[i] = std::max(peak[i], wAt(i, v));
      }
    });
    for (std::size_t i = 0; i < solved.size(); ++i) {
      const double peak = two ? std::max(peaks[0][i], peaks[1][i]) : peaks[0][i];
      trust[i] = trustThreshold(peak, scaled[i] != 0);
    }
    std::array<std::uint8_t*, kBatchChunk> solved_stage{};
    for (std::size_t i = 0; i < solved.size(); ++i) solved_stage[i] = sets[solved[i]].stage.data();
    std::array<unsigned, 2> grew{}, left{};  // per thread: bit i, solved set i's
    sharedOut(two, [&](std::size_t part, std::size_t parts) {
      unsigned grown = 0, remaining = 0;
      const auto [v0, v1] = rowsOf(part, parts);
      for (Eigen::Index v = v0; v < v1; ++v) {
        for (std::size_t i = 0; i < solved.size(); ++i) {
          if (solved_stage[i][v] != kUntrusted) continue;
          if (wAt(i, v) > trust[i]) {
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
    if (!by_rows) {  // each solved set keeps its column of the solution
      sharedOut(two, [&](std::size_t part, std::size_t parts) {
        for (std::size_t i = part; i < solved.size(); i += parts) {
          FarField& ff = sets[solved[i]];
          ff.extra.emplace_back(n);
          adviseHugePages(ff.extra.back().data(), sizeof(double) * static_cast<std::size_t>(n));
          ff.extra.back() = (*w_buffer)->col(static_cast<Eigen::Index>(i));
          ff.fields.push_back(ff.extra.back().data());
          ff.strides.push_back(1);
        }
      });
    }
    open.clear();
    for (std::size_t i = 0; i < solved.size(); ++i) {
      FarField& ff = sets[solved[i]];
      if (by_rows) {
        ff.fields.push_back(w + solved_column[i]);
        ff.strides.push_back(kc);
      }
      const bool set_grew = ((grew[0] | grew[1]) >> i & 1u) != 0;
      const bool set_left = ((left[0] | left[1]) >> i & 1u) != 0;
      if (set_grew && set_left) open.push_back(solved[i]);
    }
    if (by_rows) stage_rows->push_back(std::move(rhs_buffer));
  }
  return solves;
}

void HeatSolver::Impl::solveBatch(std::span<const std::vector<Source>> sets,
                                  std::optional<PooledMatrix>& phi,
                                  std::optional<PooledMatrix>& phi_rows,
                                  QueryTiming& timing) const {
  const auto n = static_cast<Eigen::Index>(num_operator_vertices);
  const auto k = static_cast<Eigen::Index>(sets.size());

  // (1) Heat: unit heat at each source, split over a face's corners for points.
  // Each work matrix goes back to the pool as soon as its step is done, so
  // that the next step's one of the same size reuses its memory (the heat
  // right-hand side's becomes the divergence's, u's the Poisson solve's
  // buffer): a chunk then holds four n × k matrices at most rather than six
  // (a batch of 64 on 1.66M vertices: 3.96e9 rather than 4.12e9 bytes of
  // peak RSS).
  // A full chunk on a large mesh, in query order, with the heat system's
  // Neumann factor alone: its right-hand sides built interleaved and the
  // whole chunk kept so, the heat solved in place, the field step reading it
  // as its vertex-major copy and writing the divergence so, the Poisson
  // system solved in place, and φ read so by distanceBatch. Each step's
  // passes to columns and back (eight n × 8 passes, 45 MB each at 711k
  // vertices) are saved. Sets whose heat is not trusted everywhere (far
  // fields) continue from the rows, and their continuations' fields are
  // read from columns. (Sending such a chunk back to columns after its heat
  // solve, as before, cost 1.66M vertices, where most chunks have far
  // fields, about 120 ms of a chunk's 700 in passes between the layouts.)
  const bool by_rows = !rank.empty() && k == static_cast<Eigen::Index>(kBatchChunk) &&
                       n >= kParallelSolveMin && !log_direction &&
                       !(heat_dirichlet && boundary_condition != BoundaryCondition::kNeumann);
  // The right-hand sides: set c's row r at rhs_data[r * row_stride + c * col_stride].
  std::optional<PooledMatrix> rhs_buffer(std::in_place, by_rows ? k : n, by_rows ? n : k);
  (*rhs_buffer)->setZero();
  double* const rhs_data = (*rhs_buffer)->data();
  const std::ptrdiff_t row_stride = by_rows ? k : 1, col_stride = by_rows ? 1 : n;
  auto rhsAt = [&](std::uint32_t r, Eigen::Index c) -> double& {
    return rhs_data[r * row_stride + c * col_stride];
  };
  std::vector<std::vector<char>> reached(static_cast<std::size_t>(k));  // per component
  std::vector<char> scaled(static_cast<std::size_t>(k));                // see kHeatPeak
  std::vector<std::uint32_t> rows;                                      // the column's nonzeros
  for (Eigen::Index c = 0; c < k; ++c) {
    reached[c].assign(components.count, 0);
    rows.clear();
    for (const Source& src : sets[static_cast<std::size_t>(c)]) {
      if (src.kind == Source::Kind::kVertex) {
        const std::uint32_t r = rowOf(src.vertex);
        rhsAt(r, c) += 1.0;
        reached[c][components.label[r]] = 1;
        rows.push_back(r);
      } else {
        const auto& bary = src.point.bary;
        const double sum = bary[0] + bary[1] + bary[2];
        const Triangle& f = faces[src.point.face];
        for (int i = 0; i < 3; ++i) {
          const std::uint32_t r = rowOf(f[i]);
          rhsAt(r, c) += bary[i] / sum;
          rows.push_back(r);
        }
        reached[c][components.label[rowOf(f[0])]] = 1;
      }
    }
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
    scaled[static_cast<std::size_t>(c)] = scaleToPeak(rhs_data + c * col_stride, row_stride, rows);
  }
  const auto heat_start = Clock::now();
  std::optional<PooledMatrix> u_buffer;
  if (by_rows) {
    double* y = rhs_data;
    heat_neumann->solveInterleavedInFactorOrder(y, static_cast<std::size_t>(k), nullptr,
                                                solveThreadsHere());
    // The far-field test, on rows: each set's peak, then the vertices it
    // reaches below its trust threshold (untrusted: its far field).
    std::vector<FarField> far;
    std::vector<std::ptrdiff_t> far_of(static_cast<std::size_t>(k), -1);  // index in `far`
    if (far_field) {
      // Each pass on two threads, each on half of the rows.
      const bool two = parallel_solve && !serialSolves();
      auto rowsOf = [n](std::size_t part, std::size_t parts) { return partOf(n, part, parts); };
      // A row holds the chunk's kBatchChunk values, one cache line.
      constexpr std::size_t kc = kBatchChunk;
      std::array<std::array<double, kBatchChunk>, 2> peaks;
      sharedOut(two, [&](std::size_t part, std::size_t parts) {
        std::array<double, kBatchChunk>& peak = peaks[part];
        peak.fill(-kInf);
        const auto [r0, r1] = rowsOf(part, parts);
        for (Eigen::Index r = r0; r < r1; ++r) {
          const double* row = y + r * k;
          for (std::size_t c = 0; c < kc; ++c) peak[c] = std::max(peak[c], row[c]);
        }
      });
      std::array<double, kBatchChunk> trust{};
      for (std::size_t c = 0; c < kc; ++c) {
        const double peak = two ? std::max(peaks[0][c], peaks[1][c]) : peaks[0][c];
        trust[c] = trustThreshold(peak, scaled[c] != 0);
      }
      // Per component, bit c: set c has a source there. Then per row, bit c:
      // set c reaches it below its trust threshold (untrusted), in one pass
      // for every set; only sets with such a row (a far field) get stages,
      // written from those bits.
      static_assert(kBatchChunk <= 8, "a set's bit in a byte");
      std::vector<std::uint8_t> reached_bits(components.count, 0);
      for (std::size_t c = 0; c < kc; ++c) {
        for (std::size_t label = 0; label < components.count; ++label) {
          if (reached[c][label]) reached_bits[label] |= static_cast<std::uint8_t>(1u << c);
        }
      }
      std::vector<std::uint8_t> untrusted(num_operator_vertices);
      std::array<unsigned, 2> any{};
      sharedOut(two, [&](std::size_t part, std::size_t parts) {
        unsigned seen = 0;
        const auto [r0, r1] = rowsOf(part, parts);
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
      for (std::size_t c = 0; c < kc; ++c) {
        if (!((any[0] | any[1]) >> c & 1u)) continue;
        far_of[c] = static_cast<std::ptrdiff_t>(far.size());
        far.push_back({static_cast<Eigen::Index>(c), {}, {y + c}, {}, {k}});
        resizeAdvised(far.back().stage, num_operator_vertices);
      }
      if (!far.empty()) {
        sharedOut(two, [&](std::size_t part, std::size_t parts) {
          const auto [r0, r1] = rowsOf(part, parts);
          for (Eigen::Index r = r0; r < r1; ++r) {
            const unsigned bits = untrusted[static_cast<std::size_t>(r)];
            if (bits == 0) continue;
            for (FarField& ff : far) {
              if (bits >> ff.column & 1u) ff.stage[static_cast<std::size_t>(r)] = kUntrusted;
            }
          }
        });
      }
    }
    // Far fields continue from the rows (their first field read with stride
    // k), and the field step reads the rows, as for a chunk without any.
    std::vector<std::unique_ptr<PooledMatrix>> stage_rows;  // the continuations' fields
    if (!far.empty()) timing.continuation_solves += continueFarField(far, &stage_rows);
    timing.heat_ms = msSince(heat_start);
    const auto field_start = Clock::now();
    phi_rows.emplace(k, n);
    double* div = (*phi_rows)->data();
    std::vector<FieldColumn> columns;
    for (Eigen::Index c = 0; c < k; ++c) {
      const std::ptrdiff_t j = far_of[static_cast<std::size_t>(c)];
      if (j < 0) {
        columns.push_back({c, nullptr, nullptr});
      } else {
        const FarField& ff = far[static_cast<std::size_t>(j)];
        columns.push_back({c, &ff.fields, &ff.stage, &ff.strides});
      }
    }
    Eigen::MatrixXd unused;  // the columns' layout, not read with rows given
    accumulateDivergenceFused(unused, columns, unused, parallel_solve && !serialSolves(), y,
                              div);
    timing.field_ms = msSince(field_start);
    const auto poisson_start = Clock::now();
    for (std::uint32_t p : pinned) std::fill(div + p * k, div + (p + 1) * k, 0.0);
    poisson->solveInterleavedInFactorOrder(div, static_cast<std::size_t>(k), nullptr,
                                           solveThreadsHere());
    timing.poisson_ms = msSince(poisson_start);
    return;
  }
  u_buffer.emplace(n, k);
  heatSolve(**rhs_buffer, **u_buffer);
  rhs_buffer.reset();
  WorkMatrix& u = **u_buffer;
  timing.heat_ms = msSince(heat_start);

  // (2) X = -∇u/|∇u| per face, (3) b = div X, fused: one pass over the faces.
  // On large meshes it runs on two threads: a single field splits its faces
  // in alternating blocks (the second thread's sums into a buffer of its
  // own, since faces share vertices), a batch splits them at one row
  // (FaceSplit) or, without such a row, splits its columns.
  const auto field_start = Clock::now();
  phi.emplace(n, k);        // the divergence, then φ
  WorkMatrix& div = **phi;  // = -(paper's ∇·X), integrated
  div.setZero();
  const bool two_threads = parallel_solve && n >= kParallelSolveMin && !serialSolves();
  // Sets whose heat is not trusted everywhere first get their far-field
  // continuation, all of them together; then all sets share one pass over
  // the faces (accumulateDivergenceFused).
  std::vector<Eigen::Index> plain;
  std::vector<FarField> far;
  for (Eigen::Index c = 0; c < k; ++c) {
    std::vector<std::uint8_t> stage;
    bool untrusted = false;
    if (far_field) {
      const double trust =
          trustThreshold(u.col(c).maxCoeff(), scaled[static_cast<std::size_t>(c)] != 0);
      stage.assign(num_operator_vertices, 0);
      for (Eigen::Index v = 0; v < n; ++v) {
        if (reached[c][components.label[v]] && !(u(v, c) > trust)) {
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
  double continuation_ms = 0;
  if (!far.empty()) {
    const auto cont_start = Clock::now();
    timing.continuation_solves += continueFarField(far);
    continuation_ms = msSince(cont_start);
  }
  if (log_direction) {
    // Nonpositive heat (unreached, or cotan noise) has no log: its faces get
    // a non-finite gradient and no direction, as untrusted ones do.
    auto toLog = [](double* f, Eigen::Index count) {
      for (Eigen::Index v = 0; v < count; ++v) {
        f[v] = f[v] > 0 ? std::log(f[v]) : std::numeric_limits<double>::quiet_NaN();
      }
    };
    for (Eigen::Index c : plain) toLog(u.col(c).data(), n);
    for (FarField& ff : far) {
      toLog(u.col(ff.column).data(), n);
      for (Eigen::VectorXd& e : ff.extra) toLog(e.data(), n);
    }
  }
  const std::size_t nf = operatorFaces().size();
  // Every column in one pass over the faces (accumulateDivergenceFused),
  // far-field sets too: on their own (a pass each) they had made the field
  // step of a batch of 16 at 711k vertices cost as much per set as a single
  // query's.
  std::vector<FieldColumn> columns;
  for (Eigen::Index c : plain) columns.push_back({c, nullptr, nullptr});
  for (const FarField& ff : far) {
    columns.push_back({ff.column, &ff.fields, &ff.stage, &ff.strides});
  }
  auto fieldsOf = [&](std::span<const FieldColumn> cols, bool split) {
    if (cols.size() > 1) {
      accumulateDivergenceFused(u, cols, div, split);
    } else if (cols.size() == 1) {
      const std::vector<const double*> plain_fields{u.col(cols[0].column).data()};
      accumulateDivergence(cols[0].fields ? *cols[0].fields : plain_fields, cols[0].stage,
                           div.col(cols[0].column).data(), 0, nf);
    }
  };
  if (two_threads && k == 1) {
    const std::vector<const double*> plain_fields{u.col(0).data()};
    const auto& fields = far.empty() ? plain_fields : far[0].fields;
    const std::vector<std::uint8_t>* stage = far.empty() ? nullptr : &far[0].stage;
    // The faces in blocks, every other one to each thread: faces come in
    // about the order of their rows (sortFacesByRank), and halves of that
    // order would give one thread the source's neighbourhood, where heat
    // is ordinary, and the other the far field, much of it skipped (178k
    // vertices: field 3.6-3.7 ms with halves, 4.1-4.3 ms with halves of the
    // sorted order).
    auto blocks = [&](double* out, std::size_t first) {
      for (std::size_t b = first * kFieldBlock; b < nf; b += 2 * kFieldBlock) {
        accumulateDivergence(fields, stage, out, b, std::min(nf, b + kFieldBlock));
      }
    };
    std::vector<double> second_half(num_operator_vertices, 0.0);
    std::thread second([&] { blocks(second_half.data(), 1); });
    blocks(div.col(0).data(), 0);
    second.join();
    div.col(0) += Eigen::Map<const Eigen::VectorXd>(second_half.data(), n);
  } else if (two_threads && k > 1 && face_split.valid) {
    // Both threads on every column, each on its own faces (FaceSplit): each
    // then reads its faces' data once for all of a chunk's columns, and its
    // half of the rows. 178k vertices, batches of 16, field step per set
    // (means of 20, alternating with every other column to each thread):
    // 1.76-1.97 -> 1.58-1.66 ms. (A single query's split into those runs
    // was no faster than its blocks: 3.7-3.9 against 3.6-3.8 ms.)
    fieldsOf(columns, true);
  } else if (two_threads && k > 1) {
    // Each thread takes every other column: far-field sets, dearer per face
    // past their first field, are listed last and so shared out too.
    std::array<std::vector<FieldColumn>, 2> halves;
    for (std::size_t j = 0; j < columns.size(); ++j) halves[j % 2].push_back(columns[j]);
    std::exception_ptr failure;
    std::thread second([&] {
      try {
        fieldsOf(halves[1], false);
      } catch (...) {
        failure = std::current_exception();
      }
    });
    fieldsOf(halves[0], false);
    second.join();
    if (failure) std::rethrow_exception(failure);
  } else {
    fieldsOf(columns, false);
  }
  columns.clear();  // they point into `far`, whose fields point into u
  far.clear();
  u_buffer.reset();
  // Wall time: continuation solves count as heat, not as field work.
  timing.heat_ms += continuation_ms;
  timing.field_ms = msSince(field_start) - continuation_ms;

  // (4) L φ = div with one vertex per component fixed at 0.
  const auto poisson_start = Clock::now();
  for (std::uint32_t p : pinned) div.row(p).setZero();
  solveInQueryOrder(*poisson, div.data(), div.data(), static_cast<std::size_t>(k));
  timing.poisson_ms = msSince(poisson_start);
}

std::vector<std::vector<double>> HeatSolver::distanceBatch(
    std::span<const std::vector<Source>> sets, QueryTiming* timing) const {
  const auto start = Clock::now();
  const FlushSubnormals flush;
  for (const auto& set : sets) checkSources(set);
  std::vector<std::vector<double>> out(sets.size());
  if (sets.empty()) return out;
  const Components& comps = impl_->components;
  // Large batches run in chunks: each chunk holds about five n × chunk work
  // matrices at once (see solveBatch), which for 64 sets on a 1.66M-vertex
  // mesh would be 4 GB. 8 columns keep the BLAS-3 gains, and the chunk's work matrices
  // stay closer to the caches: per set at k = 16, 104k vertices, chunks of
  // 8 took 9.4 ms against 12.1 ms for one chunk of 16 (the field step alone
  // 30 against 64 ms), 178k 16.3 against 24.2 ms.
  auto solveChunks = [&](std::size_t first_chunk, std::size_t stride, QueryTiming& timing_out) {
    std::optional<PooledMatrix> phi_buffer, phi_rows_buffer;
    // Row r of φ is operator vertex order[r] (query order, see Impl::rank).
    const int* order = impl_->rank.empty() ? nullptr : impl_->poisson->supernodalOrder();
    std::vector<std::vector<double>> shift;
    std::vector<std::vector<std::uint32_t>> count;
    for (std::size_t first = first_chunk * kBatchChunk; first < sets.size();
         first += stride * kBatchChunk) {
      const std::size_t chunk = std::min(kBatchChunk, sets.size() - first);
      QueryTiming part;
      impl_->solveBatch(sets.subspan(first, chunk), phi_buffer, phi_rows_buffer, part);
      timing_out.heat_ms += part.heat_ms;
      timing_out.field_ms += part.field_ms;
      timing_out.poisson_ms += part.poisson_ms;
      timing_out.continuation_solves += part.continuation_solves;
      // φ(r, c), set first + c's value at row r, from either layout.
      const bool by_rows = phi_rows_buffer.has_value();
      const double* phi_data = by_rows ? (*phi_rows_buffer)->data() : (*phi_buffer)->data();
      const std::size_t n_rows = impl_->num_operator_vertices;
      auto phiAt = [&](std::size_t r, std::size_t c) {
        return by_rows ? phi_data[r * chunk + c] : phi_data[c * n_rows + r];
      };
      shift.assign(chunk, std::vector<double>(comps.count, 0.0));
      count.assign(chunk, std::vector<std::uint32_t>(comps.count, 0u));
      for (std::size_t c = 0; c < chunk; ++c) {
        // Shift each component so that its sources sit at 0 (the mean over its
        // sources: with several, the heat method's φ is only approximately equal
        // at all of them).
        for (const Source& src : sets[first + c]) {
          std::uint32_t row;  // the source's (a point's first corner's), for its component
          double value;
          if (src.kind == Source::Kind::kVertex) {
            row = impl_->rowOf(src.vertex);
            value = phiAt(row, c);
          } else {
            const Triangle& f = impl_->faces[src.point.face];
            const auto& b = src.point.bary;
            const double sum = b[0] + b[1] + b[2];
            const std::uint32_t r0 = impl_->rowOf(f[0]), r1 = impl_->rowOf(f[1]),
                                r2 = impl_->rowOf(f[2]);
            row = r0;
            value = (b[0] * phiAt(r0, c) + b[1] * phiAt(r1, c) + b[2] * phiAt(r2, c)) / sum;
          }
          shift[c][comps.label[row]] += value;
          ++count[c][comps.label[row]];
        }
      }
      // One distance: set c's φ at row r, at a vertex of component `label`.
      auto distanceOf = [&](std::size_t c, double phi_value, std::uint32_t label, std::size_t v) {
        if (count[c][label] == 0) return kInf;
        const double value = phi_value - shift[c][label] / count[c][label];
        if (!std::isfinite(value)) {
          throw Error(ErrorCode::kSolverFailure,
                      "non-finite distance at vertex " + std::to_string(v));
        }
        // Discretization error can leave values just below the sources' level.
        return std::max(value, 0.0);
      };
      // The distances zeroed on both threads on large meshes (unless this
      // chunk runs beside another), half of the sets each: the zeroing is
      // their first touch, and where fresh pages are dear (a VM's 2 MiB
      // faults took 0.5-1 ms each) that alone was the costliest step after
      // the solves and the field step. 1.66M vertices, per chunk of 8 sets
      // (13 MB each), on one thread 20-226 ms, on two 11-112 ms.
      const std::size_t nv = impl_->num_vertices;
      const bool two = impl_->parallel_solve && !serialSolves() &&
                       nv >= static_cast<std::size_t>(kParallelSolveMin);
      for (std::size_t c = 0; c < chunk; ++c) reserveAdvised(out[first + c], nv);
      sharedOut(two, [&](std::size_t half, std::size_t halves) {
        for (std::size_t c = half; c < chunk; c += halves) out[first + c].resize(nv);
      });
      if (by_rows) {
        // Vertex by vertex: each reads its row of every set's φ (one cache
        // line for eight sets) and writes each set's distances in order,
        // where going row by row wrote every set's at random. Per component
        // and set, the shift to subtract, and whether a source reached it.
        std::vector<double> offset(comps.count * chunk, 0.0);
        std::vector<char> reached(comps.count * chunk, 0);
        for (std::size_t label = 0; label < comps.count; ++label) {
          for (std::size_t c = 0; c < chunk; ++c) {
            if (count[c][label] == 0) continue;
            offset[label * chunk + c] = shift[c][label] / count[c][label];
            reached[label * chunk + c] = 1;
          }
        }
        std::array<double*, kBatchChunk> d{};
        for (std::size_t c = 0; c < chunk; ++c) d[c] = out[first + c].data();
        // On both threads, each on half of the vertices, as above.
        std::array<char, 2> all_finite{1, 1};
        sharedOut(two, [&](std::size_t half, std::size_t halves) {
          const auto [v0, v1] = partOf(nv, half, halves);
          bool finite = true;
          for (std::size_t v = v0; v < v1; ++v) {
            // The rows are read at random: ask for the ones a few vertices on.
            if (v + kOutputPrefetch < v1) {
              const std::uint32_t ahead = impl_->rank[v + kOutputPrefetch];
              __builtin_prefetch(phi_data + static_cast<std::size_t>(ahead) * chunk);
              __builtin_prefetch(comps.label.data() + ahead);
            }
            const std::uint32_t r = impl_->rank[v];
            const std::size_t base = std::size_t{comps.label[r]} * chunk;
            const double* row = phi_data + static_cast<std::size_t>(r) * chunk;
            for (std::size_t c = 0; c < chunk; ++c) {
              const double value = row[c] - offset[base + c];
              finite &= !reached[base + c] || std::isfinite(value);
              // Discretization error can leave values just below the sources' level.
              d[c][v] = reached[base + c] ? std::max(value, 0.0) : kInf;
            }
          }
          all_finite[half] = finite;
        });
        const bool finite = all_finite[0] && all_finite[1];
        if (!finite) {  // name the first vertex, as distanceOf does
          for (std::size_t v = 0; v < impl_->num_vertices; ++v) {
            const std::uint32_t r = impl_->rank[v];
            for (std::size_t c = 0; c < chunk; ++c) {
              distanceOf(c, phi_data[static_cast<std::size_t>(r) * chunk + c], comps.label[r], v);
            }
          }
        }
      } else {
        // Rows in order (φ and the labels read in sequence, the distances
        // written at their vertices), the refinement's vertices skipped.
        for (std::size_t c = 0; c < chunk; ++c) {
          std::vector<double>& d = out[first + c];
          const double* col = phi_data + c * n_rows;
          for (std::size_t r = 0; r < n_rows; ++r) {
            const auto v = static_cast<std::size_t>(order ? order[r] : r);
            if (v >= impl_->num_vertices) continue;
            d[v] = distanceOf(c, col[r], comps.label[r], v);
          }
        }
      }
      phi_buffer.reset();  // back to the pool before the next chunk's heat step
      phi_rows_buffer.reset();
    }
  };
  // Two chunks or more run side by side, each on one thread (its solves and
  // field step in a SerialSolveScope), rather than one after the other,
  // each split over both: batches of 16, per set, against that (means of
  // 60, 7 at 414k and above): 26k vertices 0.62-0.66 -> 0.35-0.39 ms, 44k
  // 1.15-1.21 -> 0.80, 104k 3.4 -> 2.3-2.5, 178k 5.4 -> 4.1-4.4, 414k 16.9
  // -> 11.2, 711k 24.5 -> 17.4 ms. Two chunks' work matrices are then held
  // at once (at 711k vertices about 180 MB more), so from
  // kSideBySideMaxVertices on chunks still run one after the other.
  QueryTiming local;
  if (impl_->parallel_solve && sets.size() > kBatchChunk &&
      impl_->num_operator_vertices < kSideBySideMaxVertices) {
    QueryTiming second_timing;
    std::exception_ptr failure;
    std::thread second([&] {
      try {
        const SerialSolveScope serial;
        solveChunks(1, 2, second_timing);
      } catch (...) {
        failure = std::current_exception();
      }
    });
    std::exception_ptr first_failure;
    try {
      const SerialSolveScope serial;
      solveChunks(0, 2, local);
    } catch (...) {
      first_failure = std::current_exception();  // rethrown once the second thread is joined
    }
    second.join();
    if (first_failure) std::rethrow_exception(first_failure);
    if (failure) std::rethrow_exception(failure);
    // Each thread's phases ran one after another: the longer thread's sums
    // are the wall time.
    local.heat_ms = std::max(local.heat_ms, second_timing.heat_ms);
    local.field_ms = std::max(local.field_ms, second_timing.field_ms);
    local.poisson_ms = std::max(local.poisson_ms, second_timing.poisson_ms);
    local.continuation_solves += second_timing.continuation_solves;
  } else {
    solveChunks(0, 1, local);
  }
  local.total_ms = msSince(start);
  if (timing) *timing = local;
  return out;
}

std::vector<double> HeatSolver::distance(std::span<const Source> sources,
                                         QueryTiming* timing) const {
  std::vector<std::vector<Source>> one(1, std::vector<Source>(sources.begin(), sources.end()));
  return std::move(distanceBatch(one, timing)[0]);
}

// The thread budget is not wired through the query passes yet: every
// budget gives the default schedule's results.
std::vector<double> HeatSolver::distance(std::span<const Source> sources,
                                         const QueryOptions& /*options*/,
                                         QueryTiming* timing) const {
  return distance(sources, timing);
}

std::vector<std::vector<double>> HeatSolver::distanceBatch(
    std::span<const std::vector<Source>> sets, const QueryOptions& /*options*/,
    QueryTiming* timing) const {
  return distanceBatch(sets, timing);
}

double HeatSolver::evaluate(std::span<const double> field, const SurfacePoint& point) const {
  if (field.size() != impl_->num_vertices) {
    throw Error(ErrorCode::kInvalidInput, "field has the wrong length");
  }
  checkSources(std::span<const Source>{std::array{Source{Source::Kind::kPoint, 0, point}}});
  const Triangle& f = impl_->faces[point.face];
  const auto& b = point.bary;
  const double sum = b[0] + b[1] + b[2];
  double value = 0;
  for (int i = 0; i < 3; ++i) {
    if (b[i] == 0) continue;
    if (std::isinf(field[f[i]])) return kInf;
    value += b[i] * field[f[i]];
  }
  return value / sum;
}

std::size_t HeatSolver::numVertices() const {
  return impl_->num_vertices;
}
std::size_t HeatSolver::numFaces() const {
  return impl_->faces.size();
}
std::size_t workPoolIdleBytes() {
  return WorkPool::instance().idleBytes();
}

std::size_t HeatSolver::bytesHeld() const {
  return impl_->bytes;
}
const PrepareStats& HeatSolver::stats() const {
  return impl_->stats;
}

}  // namespace heatgeo::core
