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

// --- Point clouds (docs/point-clouds.md) ---
// Neighbours of each point for its tangent plane and local Delaunay
// triangulation: Sharp & Crane 2020's 30. Fewer help on coarse thin parts and
// creases (elephant's vertices 3.34% at 20 vs 3.46%, fandisk 1.43% vs 2.07%
// mean relative error) but cost on random samples (a nonuniform sphere: 3.25%
// at 20 vs 2.07%) and irregular ones (sphere966 at 12: 2.90% vs 1.92%).
constexpr std::size_t kCloudNeighbors = 30;
// Of those, the nearest this many give the tangent plane (PCA): all 30 tilt
// it across creases and thin parts (nine real meshes' vertices as clouds,
// summed mean relative errors: 48.2% with 30, 45.9% with 12, 46.0% with 15,
// 45.5% with 10, which costs elephant 3.21% against 2.80%).
constexpr std::size_t kCloudTangentNeighbors = 12;
// Before triangulating, each point moves along its normal onto a quadratic
// fit of this many nearest neighbours (moving least squares, one step):
// nine clouds of real meshes' vertices, five noise seeds, summed mean
// relative errors of the five sampled finely enough 7.11% → 6.18% clean and
// 8.49% → 7.82% noisy (elephant's noisy over clean 1.52 → 1.32); 20 and 30
// did less (docs/point-clouds.md).
constexpr std::size_t kCloudFitNeighbors = 24;
// The fit's Gaussian weights: their width over the farthest of those
// neighbours' distance (0.5 rounded fandisk's creases: 1.75% → 2.28% clean).
constexpr double kCloudFitWidth = 0.35;
// A cloud of fewer points is refined as a small mesh is, to about this many
// vertices (t = 0.15 h'², ∇log u): nine clouds of real meshes' vertices,
// mean relative errors summed 36.0% at 20k against 45.8% with the flips alone
// (elephant 1.16% against 2.79%, bull 2.18% against 3.06%); 50k gains a
// little more (elephant 0.98%) but not on noisy clouds (docs/point-clouds.md).
constexpr std::size_t kCloudRefineVertices = 20'000;
// Points per leaf of the clouds' k-d trees (nanoflann's usual range is 10
// to 50): small leaves suit the few-neighbour searches made of them.
constexpr std::size_t kCloudTreeLeaf = 16;

// --- Prepare: factor kind, ordering, refinement (#prepare-policy) ---
// From here supernodal factors answer queries faster than simplicial ones
// and hold fewer bytes; below it kAuto converts them to simplicial.
constexpr std::size_t kSupernodalThreshold = 20'000;
// Below this many vertices the simplicial factorization itself is faster.
constexpr std::size_t kSimplicialFactorMax = 15'000;
// From here METIS's smaller factors outweigh its slower, serial analysis.
constexpr std::size_t kMetisThreshold = 300'000;
// A refined mesh of under kRefineAlwaysMax vertices is refined to about this
// many: on the 33 real meshes of bench/accuracy-meshes.txt 29 are then within 1%
// mean and 2% max error, against 13 at 20k and 24 at 60k, for about 2 s of
// preparation and 20-90 ms a query (docs/accuracy.md).
constexpr double kRefineMinVertices = 100'000;
// kAuto refines every mesh of this many vertices and up to kRefineAlwaysMax,
// whatever its quality: the flips alone miss 1% on 25 of those 33 meshes.
// Smaller meshes (toys and tests) refine only where their faces are bad.
constexpr std::size_t kRefineAlwaysMin = 1'000;
// From here kAuto refines only meshes with many bad faces, and a refinement
// keeps its size bound, t = h'² and ∇u: large meshes keep their prepare time.
constexpr std::size_t kRefineAlwaysMax = 50'000;
// A refined mesh under kRefineAlwaysMax takes t scaled by this and X from
// ∇(log u): the flat optimum of the accuracy benchmark (#refinement).
constexpr double kRefinedTimeScale = 0.15;
// A component of at most this many faces is answered exactly
// (heat/tiny_components.h): the heat method's few gradients there cannot
// follow distances (one triangle alone gets 0.68 and 0.92 for sides 1 and
// 1.25; boeing's components of a few dozen faces, mean relative error
// 3.12% with 16 here, 0.62% with 64), while window propagation on it takes
// microseconds (docs/accuracy.md#tiny-components).
constexpr std::size_t kExactComponentFaces = 64;
// Those components share an exact solver per this many faces: one each cost
// 810 bytes a face on a soup of separate triangles (the heat method's own:
// 580), while a query's set-up on a group this size stays microseconds.
constexpr std::size_t kExactGroupFaces = 4096;
// PrepareOptions::check_accuracy's range: from the meshes kAuto always
// refines, up to where three exact runs cost about a tenth of a second each
// (bench/exact.sh: 80-200 ms at 5-6k vertices) against 1-3 s of prepare.
constexpr std::size_t kAccuracyCheckMinVertices = kRefineAlwaysMin;
constexpr std::size_t kAccuracyCheckMaxVertices = 10'000;
// Sources of the check: three, as bench/accuracy.sh, but spread by the golden
// ratio rather than evenly, so that the check is not the benchmark's sample.
constexpr std::size_t kAccuracyCheckSources = 3;
// Trusted below these, with a fifth of margin under the 1% mean and 2% max
// targets for the sources the check did not try (docs/accuracy.md).
constexpr double kAccuracyCheckMeanBound = 0.008;
constexpr double kAccuracyCheckMaxBound = 0.016;
// From this many vertices prepare returns freed memory to the system, so
// that resident memory tracks bytesHeld().
constexpr std::size_t kTrimMin = 100'000;

// --- Far field (#far-field) ---
// A vertex's heat is trusted while above this fraction of its peak: 13
// orders above underflow, where an M-matrix's solves still carry full
// relative precision.
constexpr double kTrustRatio = 1e-295;
// Full-range heat: right-hand sides scaled to peak near this (18 orders
// of headroom below DBL_MAX), trusted down to kTrustFloor absolute.
constexpr double kHeatPeak = 1e290;
constexpr double kTrustFloor = 1e-295;
// The full-range check costs 10-30% of a heat factorization: run it from
// this many vertices, or where the mesh's extent reaches kFullRangeCheckReach
// √t (heat that far from a source can fall below the relative threshold).
constexpr std::size_t kFullRangeCheckMin = 100'000;
constexpr double kFullRangeCheckReach = 500;
// The most continuation solves a query takes.
constexpr int kMaxContinuations = 64;

// --- Threads (#threads) ---
// Below this many rows a query's solves, field step and scans stay on one
// thread: a thread costs more than it saves.
constexpr std::ptrdiff_t kParallelSolveMin = 20'000;
// Values per thread below which the log of the heat (∇log u directions)
// stays on fewer threads: starting one costs about as much as this many logs.
constexpr std::ptrdiff_t kParallelLogMin = 65'536;
// Each of two independent solves side by side (Neumann and Dirichlet heat)
// gets half the budget, but never fewer threads than this.
constexpr unsigned kSideBySideSolveMinThreads = 2;

// --- Batches (#batches-and-chunks) ---
// The most source sets solved together: keeps the BLAS-3 gains and the
// chunk's work matrices closer to the caches.
constexpr std::size_t kBatchChunk = 8;
// Chunks run side by side (one thread each) below this many vertices; from
// here the extra chunks' work matrices cost more memory than they save time.
constexpr std::size_t kSideBySideMaxVertices = 1'000'000;
// How many vertices ahead a batch's read-out prefetches its rows of φ.
constexpr std::size_t kOutputPrefetch = 16;

// --- Field step (#field-step) ---
// Faces per block when a single query's field step deals its faces out to
// threads in turn.
constexpr std::size_t kFieldBlock = 4096;
// How many faces ahead the field step prefetches its corners' rows.
constexpr std::size_t kFieldPrefetch = 16;
// A face split (two runs of faces on disjoint rows) needs at least this
// share of the faces, in percent, on each side...
constexpr std::size_t kFaceSplitMinSidePercent = 40;
// ...and at most this share of them straddling the split row.
constexpr double kMaxStraddling = 0.1;
// Nested face splits, one level per doubling of the prepare budget, at
// most this deep (2^3 = 8 runs side by side).
constexpr int kMaxFaceSplitLevels = 3;

// --- Work memory (#work-memory; core/src/work_pool.h) ---
// Blocks from this size are advised for transparent huge pages.
constexpr std::size_t kAdviseMinBytes = std::size_t{4} << 20;
// Work blocks from this size are mappings of their own (glibc's default
// mmap threshold), and the pool keeps them for reuse.
constexpr std::size_t kMapMinBytes = std::size_t{128} << 10;
constexpr std::size_t kPoolMinBytes = kMapMinBytes;
// The most idle bytes the work pool keeps.
constexpr std::size_t kWorkPoolBytes = std::size_t{512} << 20;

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

// The shares of a preparation's wall time that PrepareProgress reports for
// each phase (operators, intrinsic flips and refinement, assembly and
// ordering, the factorizations): about what a 1M-vertex grid spent on 2
// shared cores (under 5%, 5%, 55%, 35%). Only an estimate for the user,
// never used by the numerics; phases that do not run are skipped.
constexpr double kProgressOperators = 0.05;
constexpr double kProgressIntrinsic = 0.1;
constexpr double kProgressAnalyze = 0.5;
constexpr double kProgressFactor = 0.35;

// ---------------------------------------------------------------------------
// Exact geodesics (core/src/exact/; evidence: docs/algorithm.md#exact-geodesics-method-exact)
// ---------------------------------------------------------------------------
// A face whose height is below this fraction of its longest edge is flat:
// no window enters it (the unfolding would divide by its height).
constexpr double kExactFlatFace = 1e-12;
// A vertex is a saddle (a pseudo-source) when its angle sum exceeds 2π by
// more than this fraction: far above the sum's round-off (1e-15), so the
// flat vertices of subdivided meshes are not; a saddle below it shades a
// wedge too thin to hide a vertex from kExactVertexSlack.
constexpr double kExactFlatVertex = 1e-12;
// A window is pruned only when a vertex beats it by this fraction of its
// distance: round-off never drops a window that carries the shortest path.
constexpr double kExactPruneSlack = 1e-12;
// A window shorter than this fraction of its edge is dropped (it carries a
// single ray, which only a vertex could continue).
constexpr double kExactEdgeSlack = 1e-12;
// A vertex within this fraction of the edge length beyond a window's end is
// reached through it: the straight distance then undercounts the true one by
// the square of the miss, under 1e-14 of the edge, and a ray through a flat
// vertex reaches what lies behind it from either side.
constexpr double kExactVertexSlack = 1e-7;
// A saddle emits into the cone where geodesics through it may go on,
// widened by this angle (radians) on each side: far above the round-off of
// the arrival's direction (1e-13) and twice the turn a vertex reached
// through the slack may have (else it emits everywhere), far below the
// cones of real saddles.
constexpr double kExactConeSlack = 1e-9;
// ExactOptions::poll is called every this many window events: about a
// millisecond of work, so a time limit is kept to within that.
constexpr std::size_t kExactPollEvents = 4096;
// Records an edge keeps per chunk of the query's record pool: most edges
// get a few windows, so a chunk or two holds them without wasting much (4
// and 8 cost the same instructions on the test meshes, 4 less memory).
constexpr std::size_t kExactRecordChunk = 4;
// Chunks per block of the record pool: a block of some 60 kB is one
// allocation, and a query holds at most one block it does not use.
constexpr std::size_t kExactChunkBlock = 256;
// The window queue's buckets span this fraction of the mean edge length:
// a few windows to some tens a bucket on the test meshes (1/16 to 1/256
// tried on bull, fandisk and mech-holes-shark: 1/64 to 1/256 the fastest).
constexpr double kExactQueueWidth = 1.0 / 128;
// Buckets of the window queue per longest edge at most (the width grows on
// a mesh whose edges differ more in length): the queue spans the keys
// waiting, a few longest edges, so this bounds its bucket array (24 bytes a
// bucket) to some megabytes.
constexpr std::size_t kExactQueueSpan = std::size_t{1} << 14;
// ---------------------------------------------------------------------------
// Geodesic paths (core/src/path/; docs/algorithm.md#paths)
// ---------------------------------------------------------------------------
// Rounds of rerouting a path's strip around vertices it wrongly wraps: each
// round shortens the path; far above what the test meshes need, a bound
// against round-off cycling.
constexpr std::size_t kPathMaxReroutes = 10'000;
// A bend is rerouted when the vertex's angle on its other side is below π by
// more than this (radians): round-off in an angle sum, not a real shortcut.
constexpr double kPathAngleSlack = 1e-9;
// Rings of the target's neighbours a path's descent also starts from: a
// target near the source's cut locus has neighbours across it, whose descents
// take the other route where the heat field's error chose wrongly, and
// their strips widen the exact corridor (kPathCorridorRings): on the CGAL
// demo meshes one path stays 0.86% above exact with one ring, none over 0.5%
// with two.
constexpr int kPathStartRings = 2;
// Rings of faces round the candidates' strips in the submesh on which exact
// distances choose a path's route (core/src/path/corridor.cpp): room for the
// other way round a saddle or hole the candidates missed (all CGAL demo test
// paths within 0.5% of exact with 3; one at 0.54% with 1).
constexpr int kPathCorridorRings = 3;

// ---------------------------------------------------------------------------
// Closest surface points (SurfaceLocator; evidence: docs/nearest.md)
// ---------------------------------------------------------------------------

// The search radius's margin over the best distance so far, in
// single-precision units of the mesh's extent: covers the rounding of
// Embree's float bounds and query point (under 2 units) several times over.
constexpr double kLocatorMargin = 16;
// Queries per thread below which a batch of closest points runs on fewer
// threads: a query takes microseconds, a thread's start about ten.
constexpr std::size_t kLocatorPartMin = 256;

}  // namespace heatgeo::core::tuning
