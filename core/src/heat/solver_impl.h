// The prepared state of a HeatSolver and the pieces its query passes share.
// Private to core/src/heat/: prepare.cpp builds an Impl, the query files
// (batch.cpp, query.cpp, far_field.cpp, field_step.cpp) only read it.
// docs/performance-solver.md explains the choices behind the layouts here.
#pragma once

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "cholmod_solver.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/operators.h"
#include "heatgeo/surface_locator.h"
#include "../pointcloud/point_index.h"
#include "tiny_components.h"
#include "heatgeo/topology.h"
#include "tuning.h"
#include "work_pool.h"

namespace heatgeo::core {

namespace heat {

using Clock = std::chrono::steady_clock;
inline double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

constexpr double kInf = std::numeric_limits<double>::infinity();
// A vertex's far-field stage where no field is trusted yet.
constexpr std::uint8_t kUntrusted = 255;

// Heat above this is trusted: relative to its peak, or, with full-range
// heat (scaleToPeak scaled its right-hand side), down to an absolute floor.
double trustThreshold(double peak, bool full_range);

// Flush-to-zero and denormals-are-zero for the duration of a query, on this
// thread and the threads it starts (they inherit the floating-point
// environment). Subnormal heat lies far below every trust threshold, and
// arithmetic on it is slow (docs/performance-solver.md#flush-to-zero).
class FlushSubnormals {
 public:
#if defined(__SSE2__)
  FlushSubnormals() : saved_(_mm_getcsr()) {
    _mm_setcsr(saved_ | kFlushToZero | kDenormalsAreZero);
  }
  ~FlushSubnormals() {
    _mm_setcsr(saved_);
  }
  FlushSubnormals(const FlushSubnormals&) = delete;
  FlushSubnormals& operator=(const FlushSubnormals&) = delete;

 private:
  static constexpr unsigned kFlushToZero = 0x8000;
  static constexpr unsigned kDenormalsAreZero = 0x0040;
  unsigned saved_;
#endif
};

// The threads each of two independent solves run side by side may use,
// out of a budget of `threads` (at least 2).
unsigned sideBySideShare(unsigned threads);

// The parts a pass over `rows` rows (or their faces) splits into on a
// budget of `threads`: below tuning::kParallelSolveMin rows, one.
inline std::size_t partsFor(unsigned threads, std::size_t rows) {
  return rows >= static_cast<std::size_t>(tuning::kParallelSolveMin) ? threads : 1;
}

}  // namespace heat

struct HeatSolver::Impl {
  // The input mesh, positions and faces: surface points refer to its faces,
  // and paths, closest points and exact distances read its geometry.
  Mesh input;
  // Closest surface points on `input` (Source::kPosition, nearest()); on a
  // point cloud instead, its nearest point (positions snap to it).
  std::unique_ptr<SurfaceLocator> locator;
  std::unique_ptr<detail::PointIndex> cloud_index;
  // Components answered exactly (tiny_components.h); null when none.
  std::unique_ptr<heat::TinyComponents> tiny;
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
  // normalization, divergence). In the face's frame (corner 1 on the x
  // axis) the x components are always (-a, a, -0) bit for bit, so only a is
  // kept: 40 bytes a face rather than 56.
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

  // Full-range heat (see tuning::kHeatPeak): on, the heat system's mass
  // diagonal (lumped mass / mean mass, in query order) and the headroom
  // its scale leaves.
  bool full_range = false;
  std::vector<double> heat_mass;
  double heat_headroom = 1;

  std::unique_ptr<detail::CholeskyFactor> heat_neumann;
  std::unique_ptr<detail::CholeskyFactor> heat_dirichlet;  // meshes with boundary, when asked
  std::unique_ptr<detail::CholeskyFactor> poisson;
  BoundaryCondition boundary_condition = BoundaryCondition::kAverage;
  PrepareStats stats;
  std::size_t bytes = 0;
  // The path tracer's topology, built by the first pathTracer() call
  // (core/src/path/geodesic_path.cpp); its bytes join bytesHeld() then.
  std::once_flag path_tracer_once;
  std::shared_ptr<const PathTracer> path_tracer;
  std::atomic<std::size_t> path_tracer_bytes{0};

  std::vector<std::uint32_t> boundary_list;  // vertices on an edge with one face
  bool far_field = true;
  bool log_direction = false;    // X from the gradient of log u (small refined meshes)
  unsigned default_threads = 1;  // the budget of queries that do not set their own

  // Query order. With supernodal factors, a query's work vectors hold
  // operator vertex v at row rank[v], the factors' own row order: then no
  // solve permutes its right-hand sides and results, and a query maps rows
  // to vertices once, at its sources and its output. operatorFaces(),
  // components.label, pinned, boundary_list and heat_mass are in query
  // order; `faces` stays the input's. Empty rank: query order is the
  // operators' own.
  std::vector<std::uint32_t> rank;
  std::uint32_t rowOf(std::uint32_t v) const { return rank.empty() ? v : rank[v]; }

  // The faces the operators (and face_gradient) are built on, in query order.
  const std::vector<Triangle>& operatorFaces() const {
    return intrinsic_faces.empty() ? input.faces : intrinsic_faces;
  }

  // The operators' faces as nested runs on disjoint rows (see splitFaces
  // in face_order.cpp). A node covers faces [begin, end); with children,
  // [begin, low's end) is its low child (every corner below some row),
  // [high's begin, straddle) its high child (every corner at or above it)
  // and [straddle, end) the few faces with corners on both sides. Threads
  // run the two children side by side, writing the same vectors at rows of
  // their own, then the straddling faces. nodes[0] is the root; empty: no
  // useful split.
  struct FaceRuns {
    struct Node {
      std::size_t begin = 0, end = 0, straddle = 0;
      int low = -1, high = -1;  // children, or -1 for a leaf
    };
    std::vector<Node> nodes;
    bool split() const { return !nodes.empty() && nodes[0].low >= 0; }
  };
  FaceRuns face_runs;

  // --- Queries (every `threads` below is the budget of that call, >= 1) ---

  // Scales a heat right-hand side (row v at column[v * stride], >= 0,
  // nonzero only on `rows`, each listed once) so that its heat peaks at most
  // at tuning::kHeatPeak; false (column unchanged) where it may not be.
  bool scaleToPeak(double* column, std::ptrdiff_t stride,
                   std::span<const std::uint32_t> rows) const;

  // A factor's solve with right-hand sides and results in query order.
  void solveInQueryOrder(const detail::CholeskyFactor& factor, const double* b, double* x,
                         std::size_t ncols, unsigned threads,
                         const std::vector<char>* wanted = nullptr) const;

  // The heat step for k right-hand sides under the configured boundary
  // condition; columns with heat on a boundary vertex use Neumann alone.
  // `wanted`, if given: only those rows of u are needed (the others come out 0).
  void heatSolve(Eigen::Ref<const Eigen::MatrixXd> rhs, Eigen::Ref<Eigen::MatrixXd> u,
                 unsigned threads, const std::vector<char>* wanted = nullptr) const;

  // φ of each set into `phi` (n × sets, from the pool), or, for a full
  // chunk of plain sets on large meshes, into `phi_rows` (sets × n: row r of
  // every set's φ in column r), as the supernodal solves leave it.
  void solveBatch(std::span<const std::vector<Source>> sets,
                  std::optional<detail::PooledMatrix>& phi,
                  std::optional<detail::PooledMatrix>& phi_rows, QueryTiming& timing,
                  unsigned threads) const;

  // Accumulates the integrated divergence of X = -∇u/|∇u| into `div`, taking
  // each face's u from fields[max stage of its corners]; faces with an
  // untrusted corner contribute nothing. Faces [face_begin, face_end) only.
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
  // With u_rows (and div_rows) the caller holds u (the divergence)
  // vertex-major already, every column in order, and no copies are made.
  void accumulateDivergenceFused(Eigen::Ref<const Eigen::MatrixXd> u,
                                 std::span<const FieldColumn> cols, Eigen::Ref<Eigen::MatrixXd> div,
                                 unsigned threads, double* u_rows = nullptr,
                                 double* div_rows = nullptr) const;

  // range(begin, end) over node `node` of face_runs and its children, the
  // children side by side on up to `threads`, then the straddling faces.
  void runFaceRuns(std::size_t node, unsigned threads,
                   const std::function<void(std::size_t, std::size_t)>& range) const;

  // The field step of a batch's columns of u (a set's far field as its
  // FieldColumn says) into the same columns of `div`, on up to `threads`.
  void fieldStep(Eigen::Ref<const Eigen::MatrixXd> u, std::span<const FieldColumn> cols,
                 Eigen::Ref<Eigen::MatrixXd> div, unsigned threads) const;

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
  // Extends every set's fields and stages past its trusted region, all open
  // sets' frontiers in one multi-column heat solve a step. With
  // `stage_rows`, the sets are an interleaved chunk's (their columns its
  // columns, tuning::kBatchChunk of them, Neumann heat): each step's
  // right-hand sides and fields are kept as rows, one matrix a step
  // appended there. Returns the number of steps (solves) taken.
  int continueFarField(
      std::span<FarField> sets, unsigned threads,
      std::vector<std::unique_ptr<detail::PooledMatrix>>* stage_rows = nullptr) const;
};

namespace heat {

// Face orders of prepare (face_order.cpp). Faces (and their frames, kept
// beside them) sorted by the sum of their corners' rows.
void sortFacesByRank(std::vector<Triangle>& faces, std::vector<HeatSolver::Impl::FaceFrame>& frames,
                     std::size_t n);
// Nested splits of the faces, `levels` deep (see Impl::FaceRuns); faces and
// frames are reordered into their runs.
HeatSolver::Impl::FaceRuns splitFaces(std::vector<Triangle>& faces,
                                      std::vector<HeatSolver::Impl::FaceFrame>& frames,
                                      std::size_t n, int levels);

// Merges congruent copies of a face (the same three vertices, the same
// three edge lengths) into the first, its frame's area the copies' sum:
// the field step then does for one what it did for each (to round-off).
// A point cloud's soup holds most triangles once from each corner that
// finds them, and its tufted cover doubles them. `lengths` are the faces'
// (EdgeLengths order), `n` the vertex count. Returns the faces removed.
std::size_t mergeCongruentFaces(const EdgeLengths& lengths, std::size_t n,
                                std::vector<Triangle>& faces,
                                std::vector<HeatSolver::Impl::FaceFrame>& frames);

// PrepareOptions::check_accuracy's measurement on a prepared solver
// (accuracy_check.cpp).
AccuracyCheck checkAccuracy(const HeatSolver& solver, const TinyComponents* tiny);

}  // namespace heat

}  // namespace heatgeo::core
