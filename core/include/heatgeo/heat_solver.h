// The heat method for geodesic distance (Crane, Weischedel, Wardetzky,
// "Geodesics in Heat", ACM TOG 2013; "The Heat Method for Distance
// Computation", CACM 2017), with every mesh-only quantity prepared once:
//
//   (1) (M + t L) u = δ_S         heat flow for time t = m h²   (L = -Lc, PSD)
//   (2) X = -∇u / |∇u|             per face
//   (3) b = ∇·X                    per vertex
//   (4) L φ = -b                   Poisson; φ shifted so the sources are 0
//
// With several sources in one component φ is only approximately equal at
// all of them; the shift subtracts their mean, so each source is within the
// discretization error of 0 (a fraction of an edge length), and values just
// below 0 are clamped to 0. A single source is exactly 0.
//
// prepare() factors both systems with CHOLMOD; a query is then triangular
// solves plus O(F) sparse products. A prepared HeatSolver is immutable: every
// query method is const and safe to call from many threads at once (each call
// uses its own workspace; no lock is held during a solve).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "heatgeo/mesh.h"
#include "heatgeo/surface_locator.h"
#include "heatgeo/surface_point.h"

namespace heatgeo::core {

struct CloudTriangulation;  // point_cloud.h
class PathTracer;           // geodesic_path.h

enum class BoundaryCondition {
  kNeumann,    // zero normal derivative; the default of the plain method
  kDirichlet,  // u = 0 on the boundary (a source set with weight on a boundary
               // vertex, which this would zero out, falls back to Neumann)
  kAverage,    // the mean of both solutions (CACM 2017, Sec. 3.3): needs both factors
};

enum class FactorMethod { kAuto, kSimplicial, kSupernodal };

enum class LaplacianKind {
  kCotan,              // the input triangulation's cotan Laplacian
  kIntrinsicDelaunay,  // the cotan Laplacian of its intrinsic Delaunay triangulation (intrinsic.h)
  // ... refined by inserting vertices intrinsically until no angle is below
  // PrepareOptions::refine_min_angle (intrinsicDelaunayRefined); results are
  // still reported at the input's vertices only.
  kIntrinsicDelaunayRefined,
  // kIntrinsicDelaunayRefined on every mesh of 1k to 50k vertices
  // (tuning::kRefineAlwaysMin, kRefineAlwaysMax: the flips alone miss 1% on
  // most real meshes there), and on others where more than
  // refine_auto_fraction of the flipped faces have an angle under
  // refine_min_angle; else kIntrinsicDelaunay: the flips alone on
  // Delaunay-quality meshes outside that range (docs/accuracy.md).
  kAuto,
  // The intrinsic Delaunay triangulation of the mesh's tufted cover
  // (tufted.h): for nonmanifold meshes and soups. kAuto takes it wherever
  // an edge has three or more faces or two inconsistently oriented ones.
  kTufted,
};
enum class Ordering { kAuto, kAmd, kMetis };

// The steps of HeatSolver::prepare, in the order they run (kIntrinsic only
// for a Laplacian other than kCotan).
enum class PreparePhase {
  kOperators,  // edge lengths and the input's edges
  kIntrinsic,  // intrinsic Delaunay flips (and refinement)
  kAnalyze,    // the systems' assembly and the fill-reducing ordering
  kFactor,     // the Cholesky factorizations
  kDone,
};
// "operators", "intrinsic_triangulation", "analysis", "factorization", "done".
const char* preparePhaseName(PreparePhase phase);

// Progress of a preparation: the phase just entered (or still running) and
// the estimated share of the whole preparation done, in [0, 1],
// nondecreasing, 1 with kDone. Called on the thread that called prepare(),
// never concurrently, at each phase's start and between the factorizations;
// exceptions it throws are ignored. The estimate's phase weights are
// tuning::kProgress* (core/src/tuning.h).
using PrepareProgress = std::function<void(PreparePhase phase, double fraction)>;

struct PrepareOptions {
  // Threads prepare may use (its two factorizations side by side from 2),
  // the most a solve's schedule is built for, and the default budget of
  // this solver's queries (QueryOptions::threads). 0: every core the
  // hardware has. Results agree to round-off whatever the count.
  unsigned threads = 0;
  double time_factor = 1.0;  // m in t = m h², h the mean edge length; must be > 0
  BoundaryCondition boundary = BoundaryCondition::kAverage;
  // kAuto by default: intrinsic Delaunay flips match cotan on Delaunay
  // meshes (no flips) and are far closer to exact on meshes with obtuse
  // triangles; refinement on top pays on sliver-heavy meshes, at 2-3x the
  // vertices, so only where many faces are bad (docs/accuracy.md).
  LaplacianKind laplacian = LaplacianKind::kAuto;
  FactorMethod method = FactorMethod::kAuto;  // kAuto: chosen by size (core/src/tuning.h)
  Ordering ordering = Ordering::kAuto;
  // Far-field continuation (docs/algorithm.md): where the heat solution
  // underflows, continue it with further heat solves from the trusted
  // frontier. Costs nothing on meshes where it is not needed.
  bool far_field = true;
  // Supernodal factors keep nearly all of their entries in 32 bits
  // (FactorOptions::compact in cholmod_solver.h): about half the memory
  // held and faster single queries, for distances that move by at most a
  // few 1e-6 of the largest (docs/accuracy.md).
  bool compact_factors = true;
  // kIntrinsicDelaunayRefined only (RefineOptions in intrinsic.h): faces
  // with an angle below refine_min_angle degrees or a circumradius above
  // refine_size × h are refined, inserting at most refine_budget × (input
  // vertices) vertices; a mesh of under 50k vertices is refined further, to
  // about 100k (tuning::kRefineMinVertices), with the budget and size floor
  // raised to match. With a size bound (refine_size > 0) h in t is the
  // refined triangulation's mean edge length: a finer mesh is only more
  // accurate with a proportionally smaller t. On an input of under 50k
  // vertices t is further scaled by tuning::kRefinedTimeScale and X taken
  // from the gradient of log u, whose direction lets t go smaller still
  // (docs/algorithm.md, docs/accuracy.md).
  double refine_min_angle = 25.0;
  double refine_size = 0.5;
  double refine_budget = 4.0;
  // kAuto, outside the range it always refines: the share of bad faces
  // (after the flips) above which it refines (the benchmark meshes' shares:
  // docs/performance-solver.md#refinement).
  double refine_auto_fraction = 0.1;
  // Measure the heat method against exact geodesics at the end of prepare
  // (stats().accuracy) on a triangle mesh of tuning::kAccuracyCheckMinVertices
  // to kAccuracyCheckMaxVertices vertices with laplacian kAuto: a few heat
  // queries and exact runs (exact_geodesics.h), so that a caller can tell
  // whether this mesh's heat distances are within 1% and answer exactly where
  // they are not, as the server's method "auto" does (docs/accuracy.md).
  bool check_accuracy = false;
  // Told of each phase as it starts (PrepareProgress); unset: no calls, no
  // cost. Results do not depend on it.
  PrepareProgress progress;
  // A point cloud's triangulateCloud() result (point_cloud.h) when the
  // caller has it already, as an upload that reported on the cloud does:
  // prepare then skips that step. It must be this cloud's (its points
  // equal, else Error(kInvalidInput)); ignored for a mesh. Unset: prepare
  // triangulates the cloud itself.
  std::shared_ptr<const CloudTriangulation> cloud;
};

// A source is a vertex, a surface point, or a position in space that
// stands for the surface point closest to it (SurfaceLocator::closest).
struct Source {
  enum class Kind { kVertex, kPoint, kPosition };
  Kind kind = Kind::kVertex;
  std::uint32_t vertex = 0;
  SurfacePoint point;
  Vec3 position{0, 0, 0};  // kPosition only

  static Source atVertex(std::uint32_t v) { return Source{Kind::kVertex, v, {}, {}}; }
  static Source atPoint(std::uint32_t face, std::array<double, 3> bary) {
    return Source{Kind::kPoint, 0, SurfacePoint{face, bary}, {}};
  }
  static Source atPosition(const Vec3& xyz) { return Source{Kind::kPosition, 0, {}, xyz}; }
};

// PrepareOptions::check_accuracy's measurement: heat distances against exact
// ones from tuning::kAccuracyCheckSources vertices spread over those the heat
// method answers (none on a component answered exactly; no source when
// every component is), as bench/accuracy.sh measures: mean relative error
// over the vertices the source reaches, averaged over the sources; the
// largest absolute error over the largest exact distance, both over all
// the sources.
struct AccuracyCheck {
  bool checked = false;  // the mesh was in the check's range and it ran
  std::size_t sources = 0;
  double mean_relative_error = 0;
  double max_error = 0;
  // Mean and max under tuning::kAccuracyCheckMeanBound and MaxBound, and the
  // same vertices reachable: the heat method is trusted on this mesh.
  bool within_bounds = true;
  double ms = 0;  // the check's share of prepare_ms
};

struct PrepareStats {
  double time_step = 0;         // t actually used
  double mean_edge_length = 0;  // h
  std::size_t components = 0;
  std::size_t boundary_vertices = 0;
  double mollify_delta = 0;                         // length added to every edge (see operators.h)
  LaplacianKind laplacian = LaplacianKind::kCotan;  // the one used (kAuto resolved)
  std::size_t flips = 0;                            // intrinsic Delaunay edge flips
  std::size_t non_delaunay_edges = 0;               // left after flipping (see intrinsic.h)
  double intrinsic_ms = 0;                          // time spent flipping (and refining)
  // Refinement (kIntrinsicDelaunayRefined): vertices inserted, faces left
  // below the angle bound by its guards, and its share of intrinsic_ms.
  std::size_t inserted_vertices = 0;
  std::size_t refine_left_faces = 0;
  double refine_ms = 0;
  bool supernodal = false;
  bool metis = false;
  unsigned threads = 1;        // the thread budget prepare resolved (PrepareOptions::threads)
  unsigned solve_threads = 1;  // threads the Poisson solve's schedule splits into
  double analyze_ms = 0;
  double factor_ms = 0;
  bool far_field = true;
  // Far-field trust by an absolute floor rather than relative to the peak
  // (the heat factors passed their range check; docs/algorithm.md).
  bool full_range_heat = false;
  // The tufted Laplacian (clouds, soups): congruent copies of the cover's
  // faces merged into one for the queries.
  std::size_t merged_faces = 0;
  AccuracyCheck accuracy;  // PrepareOptions::check_accuracy
  double prepare_ms = 0;   // total, operators included
  double locator_ms = 0;  // building the closest-point index (SurfaceLocator)
};

// Where a query's time went, in milliseconds of wall time.
struct QueryTiming {
  double heat_ms = 0;           // step 1: the heat solve(s)
  double field_ms = 0;          // steps 2-3: normalized gradient and its divergence
  double poisson_ms = 0;        // step 4: the Poisson solve
  int continuation_solves = 0;  // extra heat solves of the far-field continuation
  double total_ms = 0;          // all of the above plus setup and the final shift
};

// Per-query settings.
struct QueryOptions {
  // Threads this query may use (its solves, field steps and batch chunks).
  // 0: the budget the solver was prepared with (PrepareOptions::threads).
  // Results agree to round-off whatever the count; a solve splits into at
  // most the threads its schedule was built for at prepare.
  unsigned threads = 0;
};

class HeatSolver {
 public:
  // Prepares the solver for `mesh` (which must pass validateMesh), or for a
  // point cloud: a Mesh with no faces (which must pass validatePointCloud,
  // point_cloud.h), on the tufted Laplacian of its local triangulations,
  // with no boundary: refined as a small mesh is under
  // tuning::kCloudRefineVertices points with laplacian kAuto or
  // kIntrinsicDelaunayRefined, the flips alone otherwise, h in t then the
  // local triangles' mean edge length, about the mean spacing. Throws
  // Error(kInvalidMesh) for an invalid mesh or options and
  // Error(kSolverFailure) when a factorization fails.
  static std::shared_ptr<const HeatSolver> prepare(const Mesh& mesh,
                                                   const PrepareOptions& options = {});

  ~HeatSolver();
  HeatSolver(const HeatSolver&) = delete;
  HeatSolver& operator=(const HeatSolver&) = delete;

  // Geodesic distance from the nearest of `sources` to every vertex, in the
  // mesh's vertex order; +infinity for vertices no source reaches (other
  // components). Never NaN. Throws Error(kOutOfRange) for an index outside
  // the mesh, Error(kInvalidInput) for an empty set or bad barycentric weights.
  std::vector<double> distance(std::span<const Source> sources,
                               QueryTiming* timing = nullptr) const;
  std::vector<double> distance(std::span<const Source> sources, const QueryOptions& options,
                               QueryTiming* timing = nullptr) const;

  // Several source sets in one multi-right-hand-side solve: cheaper per set
  // than separate calls. Result[k] is distance(sets[k]).
  std::vector<std::vector<double>> distanceBatch(std::span<const std::vector<Source>> sets,
                                                 QueryTiming* timing = nullptr) const;
  std::vector<std::vector<double>> distanceBatch(std::span<const std::vector<Source>> sets,
                                                 const QueryOptions& options,
                                                 QueryTiming* timing = nullptr) const;

  // Row k: distance(sets[k]) read at each of `targets` (a vertex's value, a
  // surface point's as evaluate() gives it, a position's at the point it
  // snaps to), row-major, sets.size() × targets.size(); +inf: unreachable.
  // The same values as distanceBatch read off, without writing any set's
  // field at every vertex: a table's cost is its solves.
  std::vector<double> distanceTable(std::span<const std::vector<Source>> sets,
                                    std::span<const Source> targets,
                                    const QueryOptions& options = {},
                                    QueryTiming* timing = nullptr) const;

  // Throws as distance() would for these sources; does no work otherwise.
  // A position must have finite coordinates (Error(kInvalidInput)).
  void checkSources(std::span<const Source> sources) const;

  // `sources` with every position (Source::kPosition) replaced by its
  // closest surface point (on a point cloud: its nearest point, as a vertex
  // source), the others as given: the form algorithms other than this
  // solver's queries (paths, exact distances) take. Checks as checkSources
  // does.
  std::vector<Source> resolve(std::span<const Source> sources) const;

  // The closest surface point to each of `points`, exactly (to round-off;
  // see surface_locator.h), on up to `threads` threads (0: the solver's
  // budget). On a point cloud, which has no surface: the nearest cloud point
  // (ClosestPoint::vertex, lowest index among ties), from a k-d tree. Throws
  // Error(kInvalidInput) for a coordinate not finite or beyond
  // SurfaceLocator::kMaxCoordinate in magnitude.
  std::vector<ClosestPoint> nearest(std::span<const Vec3> points, unsigned threads = 0) const;

  // The value of a per-vertex field at a surface point (barycentric
  // interpolation; +inf if any corner is +inf).
  double evaluate(std::span<const double> field, const SurfacePoint& point) const;

  // The input's vertex count: results cover these (a refined triangulation
  // solves on more, internally).
  std::size_t numVertices() const;
  std::size_t numFaces() const;
  // The input mesh as prepared (positions and faces, in the caller's order).
  const Mesh& mesh() const;
  // Bytes held by factors, operators and the mesh copy (inserted vertices
  // included): what a cache budgets.
  std::size_t bytesHeld() const;
  const PrepareStats& stats() const;

  // The tracer of geodesic paths on the input mesh (geodesic_path.h): built
  // by the first call, once, also when threads call at the same time, then
  // kept for every later path query and counted in bytesHeld(). Throws
  // Error(kInvalidInput) on a point cloud (paths run on faces).
  const PathTracer& pathTracer() const;

  struct Impl;

 private:
  explicit HeatSolver(std::unique_ptr<Impl> impl);
  static std::shared_ptr<HeatSolver> prepareOn(const Mesh& input, const Mesh& mesh,
                                               const PrepareOptions& options);
  std::unique_ptr<Impl> impl_;
};

// Bytes of idle query work matrices this process keeps for reuse (at most
// 512 MiB, in matrices of 32 MiB or more, left by batches on large meshes;
// see core/src/work_pool.h). They belong to no solver, so no bytesHeld()
// counts them.
std::size_t workPoolIdleBytes();

}  // namespace heatgeo::core
