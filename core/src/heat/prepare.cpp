// HeatSolver::prepare: the operators, the systems and their factors, and the
// query order (docs/performance-solver.md#prepare-policy).
#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <latch>
#include <memory>
#include <thread>
#include <vector>

#include "heat/solver_impl.h"
#include "heatgeo/error.h"
#include "heatgeo/intrinsic.h"
#include "heatgeo/point_cloud.h"
#include "heatgeo/tufted.h"
#include "parallel.h"
#include "tuning.h"

namespace heatgeo::core {
namespace {

using detail::CholeskyConfig;
using detail::CholeskyFactor;
using detail::CholeskySymbolic;
using detail::FactorOptions;
using heat::Clock;
using heat::msSince;
using Impl = HeatSolver::Impl;

// Calls PrepareOptions::progress, when set, with the share of the whole
// preparation done: the weights of the phases before `phase` plus `within`
// of its own (tuning::kProgress*), over the phases that run.
class ProgressReporter {
 public:
  ProgressReporter(const PrepareProgress& callback, bool intrinsic)
      : callback_(callback), intrinsic_(intrinsic) {}

  void operator()(PreparePhase phase, double within = 0) const {
    if (!callback_) return;
    const double ops = tuning::kProgressOperators;
    const double idt = intrinsic_ ? tuning::kProgressIntrinsic : 0.0;
    const double analyze = tuning::kProgressAnalyze;
    const double factor = tuning::kProgressFactor;
    double done = ops + idt + analyze + factor;  // kDone
    switch (phase) {
      case PreparePhase::kOperators:
        done = within * ops;
        break;
      case PreparePhase::kIntrinsic:
        done = ops + within * idt;
        break;
      case PreparePhase::kAnalyze:
        done = ops + idt + within * analyze;
        break;
      case PreparePhase::kFactor:
        done = ops + idt + analyze + within * factor;
        break;
      case PreparePhase::kDone:
        break;
    }
    try {
      callback_(phase, std::clamp(done / (ops + idt + analyze + factor), 0.0, 1.0));
    } catch (...) {
      // A progress display must not abort a preparation (heat_solver.h).
    }
  }

 private:
  const PrepareProgress& callback_;
  bool intrinsic_;
};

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

// Whether the full-range check pays: on large meshes, and on smaller ones
// whose extent reaches kFullRangeCheckReach √t (a geodesic is at least as
// long as the segment between its ends).
bool worthFullRange(const Mesh& mesh, std::size_t n_op, double t) {
  if (n_op >= tuning::kFullRangeCheckMin) return true;
  const BoundingBox box = boundingBox(mesh);
  const double diagonal =
      std::hypot(box.max[0] - box.min[0], box.max[1] - box.min[1], box.max[2] - box.min[2]);
  return diagonal >= tuning::kFullRangeCheckReach * std::sqrt(t);
}

// The factors' kind and ordering for n_op operator vertices. kAuto: a
// supernodal factorization, kept supernodal for the solves from
// kSupernodalThreshold vertices and converted to simplicial below it; below
// kSimplicialFactorMax, simplicial throughout.
CholeskyConfig factorConfig(const PrepareOptions& options, std::size_t n_op, unsigned threads) {
  CholeskyConfig config;
  config.supernodal =
      options.method == FactorMethod::kSupernodal ||
      (options.method == FactorMethod::kAuto && n_op >= tuning::kSimplicialFactorMax);
  config.simplicial_solves =
      options.method == FactorMethod::kAuto && n_op < tuning::kSupernodalThreshold;
  config.solve_threads = threads;
  config.metis = options.ordering == Ordering::kAuto ? n_op >= tuning::kMetisThreshold
                                                     : options.ordering == Ordering::kMetis;
  return config;
}

// The refinement options asked for, checked; `small_mesh` is set where a
// mesh of under kRefineAlwaysMax vertices is refined to about `min_vertices`.
RefineOptions refineOptions(const PrepareOptions& options, std::size_t n,
                            const EdgeLengths& lengths, double h, bool& small_mesh,
                            double min_vertices = tuning::kRefineMinVertices) {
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
    // Meshes in this range are refined whatever their quality: on good ones
    // the flips' error at t = h² is the method's smoothing, which only a finer
    // triangulation and a smaller t remove (docs/accuracy.md).
    if (n >= tuning::kRefineAlwaysMin && n < tuning::kRefineAlwaysMax) refine.min_bad_fraction = 0;
  }
  // Chew's algorithm cannot reach angles above 30° in general (it would stop
  // only at the budget); a size bound under the size floor
  // (RefineOptions::min_circumradius) would refine everything.
  if (!(refine.min_angle_degrees >= 0 && refine.min_angle_degrees <= 30) ||
      !(refine.budget >= 0 && refine.budget <= 100) ||
      !(refine.max_circumradius == 0 ||
        (refine.max_circumradius >= 0.1 && refine.max_circumradius <= 1e6))) {
    throw Error(ErrorCode::kInvalidInput,
                "refinement needs an angle bound in [0, 30] degrees, a budget in [0, 100] and "
                "a size bound of 0 or in [0.1, 1e6]");
  }
  // From kRefineAlwaysMax vertices a refinement keeps its size bound, t and ∇u
  // (their preparation and results stay where they were).
  small_mesh = refine.max_circumradius > 0 && static_cast<double>(n) < min_vertices &&
               n < tuning::kRefineAlwaysMax;
  if (small_mesh) {
    const double area = faceAreas(lengths).sum();
    // Equilateral faces of side e and circumradius e / √3 would give about
    // area / (0.866 e²) vertices; Chew's refinement stops with faces under
    // the bound, about twice as many (measured), hence 0.45.
    const double side = std::sqrt(area / (0.45 * min_vertices));
    const double size = side / std::sqrt(3.0) / h;
    if (size > 0 && size < refine.max_circumradius) {
      refine.max_circumradius = size;
      refine.min_circumradius = std::min(refine.min_circumradius, 0.25 * size);
      refine.budget = std::max(refine.budget, 2.0 * min_vertices / static_cast<double>(n));
    }
  }
  return refine;
}

// Whether a cloud of `points` points has its cover refined: under
// kCloudRefineVertices, with a Laplacian that asks for refinement.
bool refinesCloud(const PrepareOptions& options, std::size_t points) {
  return points < tuning::kCloudRefineVertices &&
         (options.laplacian == LaplacianKind::kAuto ||
          options.laplacian == LaplacianKind::kIntrinsicDelaunayRefined);
}

// The triangulation the operators live on: the input's, or its intrinsic
// Delaunay triangulation over the same vertices (so results still come out
// at the input's vertices, in its order), possibly refined with vertices
// n..n_op-1 appended (computed on, never reported).
struct OperatorMesh {
  Mesh intrinsic;                                   // unused for cotan
  const Mesh* mesh = nullptr;                       // the input or `intrinsic`
  EdgeLengths lengths;                              // of *mesh's faces
  double t = 0;                                     // the time step
  std::vector<std::uint32_t> inserted_on_boundary;  // by a refinement
  std::vector<std::uint64_t> intrinsic_edges;       // IntrinsicTriangulation::edges
};

// Flips (and refines) the input's triangulation as options.laplacian asks,
// into `op`; records the flips' statistics and whether X takes ∇(log u).
void intrinsicStep(const Mesh& mesh, const PrepareOptions& options, bool tufted, bool cloud,
                   SortedHalfedges& halfedges, double h, OperatorMesh& op, Impl& impl) {
  const auto idt_start = Clock::now();
  const std::size_t n = mesh.vertices.size();
  IntrinsicTriangulation idt;
  bool small_mesh = false;  // under kRefineAlwaysMax vertices, with a size bound
  if (tufted) {
    // A cloud's soup repeats no triangle: unrefined, its loop flips close
    // the pockets at its boundary edges (intrinsicDelaunayGlued). A small
    // cloud is refined as a small mesh is (to about kCloudRefineVertices, on
    // the cover's two sheets), and then without loops: Chew's refinement
    // assumes faces with three distinct corners.
    const bool refine_cloud = cloud && refinesCloud(options, n);
    RefineOptions refine;
    if (refine_cloud) {
      refine = refineOptions(options, n, op.lengths, h, small_mesh, tuning::kCloudRefineVertices);
      refine.budget *= 2;  // each sheet of the cover takes its own vertices
    }
    idt = tuftedDelaunay(mesh, op.lengths, &halfedges, /*allow_loops=*/cloud && !refine_cloud,
                         refine_cloud ? &refine : nullptr);
    impl.stats.refine_ms = idt.refine_ms;
    impl.stats.laplacian = LaplacianKind::kTufted;
  } else if (options.laplacian == LaplacianKind::kIntrinsicDelaunayRefined ||
             options.laplacian == LaplacianKind::kAuto) {
    const RefineOptions refine = refineOptions(options, n, op.lengths, h, small_mesh);
    idt = intrinsicDelaunayRefined(mesh, op.lengths, refine, &halfedges);
    impl.stats.refine_ms = idt.refine_ms;
    impl.stats.laplacian =
        idt.refined ? LaplacianKind::kIntrinsicDelaunayRefined : LaplacianKind::kIntrinsicDelaunay;
  } else {
    idt = intrinsicDelaunay(mesh, op.lengths, &halfedges);
  }
  // Only the flips needed the slots; the keys serve on.
  std::vector<std::uint32_t>().swap(halfedges.slots);
  impl.stats.flips = idt.flips;
  impl.stats.non_delaunay_edges = idt.non_delaunay_edges;
  impl.stats.inserted_vertices = idt.inserted;
  impl.stats.refine_left_faces =
      idt.left_small_cone + idt.left_small + idt.left_trace + idt.left_budget;
  if (idt.refined && options.refine_size > 0) {
    // A size-bounded refinement takes t from its own mean edge length: the
    // mean over face sides (an interior edge counts twice, a boundary edge
    // once), close to the mean over edges, and cheap.
    double sum = 0;
    for (const auto& l : idt.lengths.lengths) sum += l[0] + l[1] + l[2];
    const double h_refined = sum / (3.0 * static_cast<double>(idt.lengths.lengths.size()));
    if (h_refined > 0) op.t = options.time_factor * h_refined * h_refined;
    if (h_refined > 0 && small_mesh) {
      op.t *= tuning::kRefinedTimeScale;
      impl.log_direction = true;
    }
  }
  op.lengths = std::move(idt.lengths);
  // The operators need only the vertex count: they are built from the
  // intrinsic lengths, and inserted vertices have no position in space.
  op.intrinsic.vertices = mesh.vertices;
  op.intrinsic.vertices.resize(idt.num_vertices, Vec3{0, 0, 0});
  op.intrinsic.faces = std::move(idt.faces);
  op.intrinsic_edges = std::move(idt.edges);
  op.mesh = &op.intrinsic;
  op.inserted_on_boundary = std::move(idt.inserted_on_boundary);
  impl.stats.intrinsic_ms = msSince(idt_start);
}

// The systems to factor: lower triangles, all on the pattern of L (which
// stores every diagonal entry); heat_dirichlet only where wanted.
struct Systems {
  SparseMatrix heat, poisson, heat_dirichlet;
  bool has_boundary = false;
  bool want_dirichlet = false;
};

// M + tL divided by the mean lumped mass: its diagonal is then of order 1
// and so are its factor and the peak of u whatever the mesh's units, which
// the far-field trust threshold relies on (u matters only up to a factor).
// With full-range heat, also the mass diagonal and headroom scaleToPeak needs.
SparseMatrix heatSystem(const SparseMatrix& lower, const Eigen::VectorXd& mass, double t,
                        bool check_range, Impl& impl) {
  const std::size_t n_op = impl.num_operator_vertices;
  const double mean_mass = mass.sum() / static_cast<double>(std::max<std::size_t>(n_op, 1));
  const double heat_scale = mean_mass > 0 && std::isfinite(mean_mass) ? 1.0 / mean_mass : 1.0;
  SparseMatrix heat = lower * (t * heat_scale);
  for (int col = 0; col < heat.outerSize(); ++col) {
    for (SparseMatrix::InnerIterator it(heat, col); it; ++it) {
      if (it.row() == col) it.valueRef() += mass[col] * heat_scale;
    }
  }
  if (check_range) {
    impl.heat_mass.resize(n_op);
    for (std::size_t v = 0; v < n_op; ++v) impl.heat_mass[v] = mass[v] * heat_scale;
    // The bound on every partial sum of the solves and on a face's gradient,
    // relative to the bound on u (see tuning::kHeatPeak).
    double headroom = std::max(1.0, std::sqrt(heat.diagonal().maxCoeff()));
    for (const Impl::FaceFrame& g : impl.face_gradient) {
      headroom = std::max({headroom, 3 * std::abs(g.gx1), 3 * std::abs(g.gy[0]),
                           3 * std::abs(g.gy[1]), 3 * std::abs(g.gy[2])});
    }
    impl.heat_headroom = headroom;
  }
  return heat;
}

// The operators, then the three systems; fills the Impl's components,
// boundary, pinned vertices and face gradients.
Systems assembleSystems(const OperatorMesh& op, const std::vector<std::uint64_t>& input_edges,
                        std::size_t n, bool check_range, BoundaryCondition boundary, Impl& impl) {
  Systems out;
  const std::size_t n_op = impl.num_operator_vertices;
  impl.components = connectedComponents(n_op, op.mesh->faces);
  std::vector<char> boundary_op = boundaryVertices(n, input_edges);  // of the operators' vertices
  for (std::uint32_t v = 0; v < n; ++v) {
    if (boundary_op[v]) impl.boundary_list.push_back(v);
  }
  boundary_op.resize(n_op, 0);
  for (std::uint32_t v : op.inserted_on_boundary) {
    boundary_op[v] = 1;
    impl.boundary_list.push_back(v);
  }
  out.has_boundary = !impl.boundary_list.empty();

  const SparseMatrix laplacian = cotanLaplacian(*op.mesh, op.lengths);
  const Eigen::VectorXd mass = lumpedMass(*op.mesh, op.lengths);
  {
    const std::vector<FaceGradient> full = faceGradients(op.lengths);
    impl.face_gradient.reserve(full.size());
    for (const FaceGradient& g : full) impl.face_gradient.emplace_back(g);
  }
  const SparseMatrix lower = laplacian.triangularView<Eigen::Lower>();
  std::vector<char> isolated(n_op, 0);
  {
    std::vector<char> referenced(n_op, 0);
    for (const Triangle& f : op.mesh->faces) {
      for (std::uint32_t v : f) referenced[v] = 1;
    }
    for (std::size_t v = 0; v < n_op; ++v) isolated[v] = !referenced[v];
  }
  SparseMatrix heat = heatSystem(lower, mass, op.t, check_range, impl);
  // M + tL has an empty row at an unreferenced vertex. Most meshes have
  // none, and then the copy constrain() makes is skipped.
  const bool any_isolated = std::find(isolated.begin(), isolated.end(), 1) != isolated.end();
  out.heat = any_isolated ? constrain(heat, isolated) : std::move(heat);

  // L is singular once per connected component (its null space is the
  // constants on each). Fixing one vertex per component to 0 removes exactly
  // that null space; since the discrete divergence of any field sums to 0 on
  // each component, the remaining system is consistent and its solution is
  // the exact minimizer up to the per-component constant that the final
  // shift removes anyway.
  std::vector<char> fixed = isolated;
  impl.pinned.assign(impl.components.count, UINT32_MAX);
  for (std::uint32_t v = 0; v < n_op; ++v) {
    std::uint32_t& p = impl.pinned[impl.components.label[v]];
    if (p == UINT32_MAX) {
      p = v;
      fixed[v] = 1;
    }
  }
  out.poisson = constrain(lower, fixed);

  out.want_dirichlet = out.has_boundary && boundary != BoundaryCondition::kNeumann;
  if (out.want_dirichlet) {
    std::vector<char> clamp = isolated;
    for (std::size_t v = 0; v < n_op; ++v) clamp[v] = clamp[v] || boundary_op[v];
    out.heat_dirichlet = constrain(out.heat, clamp);
  }
  return out;
}

// The fill-reducing ordering and symbolic analysis of the operators' own
// pattern (an ordering of the input's edges, before the flips, leaves much
// larger factors).
std::unique_ptr<const CholeskySymbolic> analyze(const OperatorMesh& op,
                                                const std::vector<std::uint64_t>& input_edges,
                                                std::size_t n_op, const CholeskyConfig& config) {
  const SparseMatrix pattern =
      op.intrinsic_edges.empty() ? edgePattern(n_op, input_edges)
                                 : edgePattern(n_op, keySorted(op.intrinsic_edges, n_op,
                                                               [](std::uint64_t k) { return k; }));
  return std::make_unique<const CholeskySymbolic>(pattern, config);
}

// What the factorization step needs; `assemble` and `analyze` build the
// systems and the symbolic analysis.
struct FactorJob {
  std::function<Systems()> assemble;
  std::function<std::unique_ptr<const CholeskySymbolic>()> analyze;
  FactorOptions heat, poisson;
  const ProgressReporter* progress = nullptr;  // called on the preparing thread only
};

// Serial: assemble, analyze, factor the heat system(s), then the Poisson one.
Systems factorSerial(const FactorJob& job, Impl& impl) {
  const auto analyze_start = Clock::now();
  (*job.progress)(PreparePhase::kAnalyze);
  Systems systems = job.assemble();
  const std::unique_ptr<const CholeskySymbolic> symbolic = job.analyze();
  impl.stats.analyze_ms = msSince(analyze_start);
  const auto factor_start = Clock::now();
  (*job.progress)(PreparePhase::kFactor);
  impl.heat_neumann = std::make_unique<CholeskyFactor>(*symbolic, systems.heat, job.heat);
  if (systems.want_dirichlet) {
    impl.heat_dirichlet =
        std::make_unique<CholeskyFactor>(*symbolic, systems.heat_dirichlet, job.heat);
  }
  (*job.progress)(PreparePhase::kFactor, 0.5);
  impl.poisson = std::make_unique<CholeskyFactor>(*symbolic, systems.poisson, job.poisson);
  impl.stats.factor_ms = msSince(factor_start);
  return systems;
}

// On two threads: this one orders and analyzes the pattern (the longer
// chain), then factors the heat system(s); a worker meanwhile assembles the
// operators and the systems, then factors the Poisson system. The chain
// stays on the thread already running: a new one may wait for a core
// (docs/performance-solver.md#threads).
Systems factorSideBySide(const FactorJob& job, Impl& impl) {
  Systems systems;
  std::unique_ptr<const CholeskySymbolic> symbolic;
  std::exception_ptr analyze_failure, failure, worker_failure;
  const auto analyze_start = Clock::now();
  (*job.progress)(PreparePhase::kAnalyze);
  std::latch assembled(1), analyzed(1);
  std::thread worker([&] {
    try {
      systems = job.assemble();
    } catch (...) {
      worker_failure = std::current_exception();
    }
    assembled.count_down();
    analyzed.wait();
    if (worker_failure || !symbolic) return;
    try {
      impl.poisson = std::make_unique<CholeskyFactor>(*symbolic, systems.poisson, job.poisson);
    } catch (...) {
      worker_failure = std::current_exception();
    }
  });
  try {
    symbolic = job.analyze();
  } catch (...) {
    analyze_failure = std::current_exception();
  }
  impl.stats.analyze_ms = msSince(analyze_start);
  analyzed.count_down();
  assembled.wait();
  const auto factor_start = Clock::now();
  if (symbolic && !worker_failure) {
    (*job.progress)(PreparePhase::kFactor);
    try {
      impl.heat_neumann = std::make_unique<CholeskyFactor>(*symbolic, systems.heat, job.heat);
      if (systems.want_dirichlet) {
        impl.heat_dirichlet =
            std::make_unique<CholeskyFactor>(*symbolic, systems.heat_dirichlet, job.heat);
      }
    } catch (...) {
      failure = std::current_exception();
    }
    (*job.progress)(PreparePhase::kFactor, 0.5);
  }
  worker.join();
  impl.stats.factor_ms = msSince(factor_start);
  for (const std::exception_ptr& e : {analyze_failure, worker_failure, failure}) {
    if (e) std::rethrow_exception(e);
  }
  return systems;
}

// Levels of nested face splits for a budget: one for two threads (and for
// one, so that both keep one face order), one more per doubling.
int faceSplitLevels(unsigned threads) {
  int levels = 1;
  while (levels < tuning::kMaxFaceSplitLevels && (1u << levels) < threads) ++levels;
  return levels;
}

// Query order (see Impl::rank): every factor comes from one symbolic
// analysis, so they share the row order (checked: a solve in query order
// with another factor's order would be wrong, not slow).
void setQueryOrder(Impl& impl) {
  const std::size_t n_op = impl.num_operator_vertices;
  const int* order = impl.poisson->supernodalOrder();
  auto sharesOrder = [&](const std::unique_ptr<CholeskyFactor>& factor) {
    const int* other = factor ? factor->supernodalOrder() : order;
    return other != nullptr && std::equal(order, order + n_op, other);
  };
  if (order == nullptr || !sharesOrder(impl.heat_neumann) || !sharesOrder(impl.heat_dirichlet)) {
    return;
  }
  std::vector<std::uint32_t> rank(n_op);
  for (std::size_t i = 0; i < n_op; ++i) {
    rank[static_cast<std::size_t>(order[i])] = static_cast<std::uint32_t>(i);
  }
  if (impl.intrinsic_faces.empty()) impl.intrinsic_faces = impl.input.faces;
  for (Triangle& f : impl.intrinsic_faces) {
    for (std::uint32_t& v : f) v = rank[v];
  }
  heat::sortFacesByRank(impl.intrinsic_faces, impl.face_gradient, n_op);
  impl.face_runs = heat::splitFaces(impl.intrinsic_faces, impl.face_gradient, n_op,
                                    faceSplitLevels(impl.default_threads));
  std::vector<std::uint32_t> label(n_op);
  for (std::size_t v = 0; v < n_op; ++v) label[rank[v]] = impl.components.label[v];
  impl.components.label = std::move(label);
  for (std::uint32_t& p : impl.pinned) p = rank[p];
  for (std::uint32_t& v : impl.boundary_list) v = rank[v];
  if (!impl.heat_mass.empty()) {
    std::vector<double> mass(n_op);
    for (std::size_t v = 0; v < n_op; ++v) mass[rank[v]] = impl.heat_mass[v];
    impl.heat_mass = std::move(mass);
  }
  impl.rank = std::move(rank);
}

// Bytes held by factors, operators and the mesh copies.
std::size_t countBytes(const Impl& impl) {
  std::size_t bytes = impl.heat_neumann->bytes() + impl.poisson->bytes();
  if (impl.heat_dirichlet) bytes += impl.heat_dirichlet->bytes();
  bytes += impl.face_gradient.size() * sizeof(Impl::FaceFrame);
  bytes += (impl.input.faces.size() + impl.intrinsic_faces.size()) * sizeof(Triangle);
  bytes += impl.input.vertices.size() * sizeof(Vec3);
  bytes += impl.num_operator_vertices * sizeof(std::uint32_t);  // component labels
  bytes += impl.boundary_list.size() * sizeof(std::uint32_t);
  bytes += impl.pinned.size() * sizeof(std::uint32_t);
  bytes += impl.heat_mass.size() * sizeof(double);
  bytes += impl.rank.size() * sizeof(std::uint32_t);
  bytes += impl.locator ? impl.locator->bytesHeld() : impl.cloud_index->bytesHeld();
  if (impl.tiny) bytes += impl.tiny->bytesHeld();
  return bytes + sizeof(Impl);
}

// The statistics and settings fixed once the factors exist.
void finish(const PrepareOptions& options, const Systems& systems, const OperatorMesh& op, double h,
            const CholeskyConfig& config, Impl& impl) {
  impl.boundary_condition = systems.has_boundary ? options.boundary : BoundaryCondition::kNeumann;
  impl.stats.time_step = op.t;
  impl.stats.mean_edge_length = h;
  impl.stats.components = impl.components.count;
  impl.far_field = options.far_field;
  impl.stats.far_field = options.far_field;
  impl.full_range = options.far_field && impl.heat_neumann->fullRange() &&
                    (!impl.heat_dirichlet || impl.heat_dirichlet->fullRange());
  impl.stats.full_range_heat = impl.full_range;
  if (!impl.full_range) impl.heat_mass = {};
  impl.stats.boundary_vertices = impl.boundary_list.size();
  impl.stats.mollify_delta = op.lengths.mollify_delta;
  impl.stats.supernodal = config.supernodal && !config.simplicial_solves;
  impl.stats.metis = config.metis;
  impl.stats.threads = impl.default_threads;
  impl.stats.solve_threads = impl.poisson->solveThreads();
}

}  // namespace

const char* preparePhaseName(PreparePhase phase) {
  switch (phase) {
    case PreparePhase::kOperators:
      return "operators";
    case PreparePhase::kIntrinsic:
      return "intrinsic_triangulation";
    case PreparePhase::kAnalyze:
      return "analysis";
    case PreparePhase::kFactor:
      return "factorization";
    case PreparePhase::kDone:
      return "done";
  }
  return "unknown";
}

HeatSolver::HeatSolver(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
HeatSolver::~HeatSolver() = default;

std::shared_ptr<const HeatSolver> HeatSolver::prepare(const Mesh& mesh,
                                                      const PrepareOptions& options) {
  if (!mesh.faces.empty()) return prepareOn(mesh, mesh, options);
  // A point cloud: the tufted Laplacian of its local triangulations.
  const auto start = Clock::now();
  std::shared_ptr<const CloudTriangulation> cloud = options.cloud;
  if (!cloud) {
    cloud = triangulateCloud(mesh, detail::resolveThreads(options.threads));
  } else {
    validatePointCloud(mesh);
    if (!cloud->isOf(mesh.vertices)) {
      throw Error(ErrorCode::kInvalidInput,
                  "PrepareOptions::cloud is the triangulation of another cloud");
    }
  }
  const Mesh& soup = cloud->soup;
  if (soup.faces.empty()) {
    throw Error(ErrorCode::kInvalidMesh,
                "point cloud spans no surface (its points are collinear or coincident)");
  }
  std::shared_ptr<HeatSolver> solver;
  try {
    solver = prepareOn(mesh, soup, options);
  } catch (const Error& e) {
    // A refined cover whose systems do not factor (its refinement left
    // negative weights) falls back to the flips alone, which always factor.
    if (e.code() != ErrorCode::kSolverFailure || !refinesCloud(options, mesh.vertices.size())) {
      throw;
    }
    PrepareOptions flips = options;
    flips.laplacian = LaplacianKind::kTufted;
    solver = prepareOn(mesh, soup, flips);
  }
  solver->impl_->stats.prepare_ms = msSince(start);
  return solver;
}

// `mesh`: what the operators are built on; `input`: what the caller gave
// (a point cloud's points, or `mesh` itself).
std::shared_ptr<HeatSolver> HeatSolver::prepareOn(const Mesh& input, const Mesh& mesh,
                                                  const PrepareOptions& options) {
  const bool cloud = input.faces.empty();
  const auto start = Clock::now();
  validateMesh(mesh);
  if (!(options.time_factor > 0) || !std::isfinite(options.time_factor)) {
    throw Error(ErrorCode::kInvalidInput, "time factor must be a finite positive number");
  }
  const ProgressReporter progress(options.progress,
                                  cloud || options.laplacian != LaplacianKind::kCotan);
  progress(PreparePhase::kOperators);
  auto impl = std::make_unique<Impl>();
  const std::size_t n = mesh.vertices.size();
  impl->input = input;
  impl->num_vertices = n;
  impl->default_threads = detail::resolveThreads(options.threads);
  const auto locator_start = Clock::now();
  if (cloud) {
    impl->cloud_index = std::make_unique<detail::PointIndex>(impl->input.vertices);
  } else {
    impl->locator = std::make_unique<SurfaceLocator>(impl->input, impl->default_threads);
    impl->tiny = heat::TinyComponents::find(impl->input);
  }
  impl->stats.locator_ms = msSince(locator_start);

  // The input's edges sorted once, for h here, its boundary and the flips.
  SortedHalfedges input_halfedges = sortedHalfedges(mesh.faces);
  const std::vector<std::uint64_t>& input_edges = input_halfedges.keys;
  OperatorMesh op;
  op.lengths = edgeLengths(mesh, meanEdgeLength(mesh, input_edges));
  op.mesh = &mesh;
  const double h = op.lengths.mean_edge_length;
  if (!(h > 0)) throw Error(ErrorCode::kInvalidMesh, "mesh has zero mean edge length");
  // t follows the input's mean edge length for cotan and flips, so that a
  // time factor means the same smoothing for both; a size-bounded
  // refinement takes its own (intrinsicStep).
  op.t = options.time_factor * h * h;
  impl->stats.laplacian = options.laplacian;
  const bool tufted =
      cloud || options.laplacian == LaplacianKind::kTufted ||
      (options.laplacian == LaplacianKind::kAuto && needsTufted(mesh, input_halfedges));
  if (tufted || options.laplacian != LaplacianKind::kCotan) {
    progress(PreparePhase::kIntrinsic);
    intrinsicStep(mesh, options, tufted, cloud, input_halfedges, h, op, *impl);
  }
  // From here on every per-vertex quantity covers the operators' vertices.
  const std::size_t n_op = op.mesh->vertices.size();
  impl->num_operator_vertices = n_op;
  const bool check_range = options.far_field && worthFullRange(mesh, n_op, op.t);
  // Compact factors: half the bytes a solve reads, for a perturbation of
  // about 2^-21 relative (docs/performance-solver.md#prepare-policy).
  const CholeskyConfig config = factorConfig(options, n_op, impl->default_threads);
  FactorJob job{
      .assemble =
          [&] {
            // A cloud's soup has edges of one face everywhere: no boundary.
            const std::vector<std::uint64_t> none;
            return assembleSystems(op, cloud ? none : input_edges, n, check_range, options.boundary,
                                   *impl);
          },
      .analyze = [&] { return analyze(op, input_edges, n_op, config); },
      .heat = {.check_range = check_range, .compact = options.compact_factors},
      .poisson = {.compact = options.compact_factors},
      .progress = &progress,
  };
  // The heat and Poisson factorizations are two pieces: side by side on a
  // budget of two threads or more.
  const Systems systems =
      impl->default_threads >= 2 ? factorSideBySide(job, *impl) : factorSerial(job, *impl);
  if (op.mesh != &mesh) impl->intrinsic_faces = std::move(op.intrinsic.faces);
  if (tufted) {
    // The tufted cover doubles every face (and a soup may repeat some): one
    // copy of each for the queries (face_merge.cpp).
    impl->stats.merged_faces =
        heat::mergeCongruentFaces(op.lengths, n_op, impl->intrinsic_faces, impl->face_gradient);
  }
  finish(options, systems, op, h, config, *impl);
  setQueryOrder(*impl);
  impl->bytes = countBytes(*impl);
  // Give the preparation's freed temporaries (matrices, flip structures,
  // CHOLMOD workspace) back to the system, so that the process's resident
  // memory tracks bytesHeld(), which the server's cache budgets by.
  if (n_op >= tuning::kTrimMin) malloc_trim(0);
  const bool check = options.check_accuracy && !cloud &&
                     options.laplacian == LaplacianKind::kAuto &&
                     n >= tuning::kAccuracyCheckMinVertices &&
                     n <= tuning::kAccuracyCheckMaxVertices;
  auto solver = std::shared_ptr<HeatSolver>(new HeatSolver(std::move(impl)));
  if (check) solver->impl_->stats.accuracy = heat::checkAccuracy(*solver, solver->impl_->tiny.get());
  solver->impl_->stats.prepare_ms = msSince(start);
  progress(PreparePhase::kDone);
  return solver;
}

}  // namespace heatgeo::core
