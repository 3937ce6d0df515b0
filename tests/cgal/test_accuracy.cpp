// Accuracy of heatgeo's heat method against CGAL's exact polyhedral geodesics
// (Surface_mesh_shortest_path), and against CGAL's own heat method
// (Heat_method_3, Direct mode) at the same time step, on the real meshes of
// libcgal-demo. The heat method is an approximation: what is tested is that
// its mean relative error stays within a stated bound per mesh, and that
// heatgeo is no worse than CGAL's implementation of the same method (Crane et al. 2013, Sec. 3;
// 2017, Sec. 3.3 for boundaries).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "exact_geodesics.h"
#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/mesh.h"

namespace {

using heatgeo::cgal_oracle::CgalHeatMethod;
using heatgeo::cgal_oracle::compareDistances;
using heatgeo::cgal_oracle::ErrorStats;
using heatgeo::cgal_oracle::ExactGeodesics;
using heatgeo::core::HeatSolver;
using heatgeo::core::LaplacianKind;
using heatgeo::core::Mesh;
using heatgeo::core::PrepareOptions;
using heatgeo::core::Source;

// heatgeo may be a little worse than CGAL on a mesh and still be right: the
// two differ in details that are choices, not bugs (CGAL adds 1e-8 to L's
// diagonal where heatgeo pins a vertex; heatgeo averages Neumann and
// Dirichlet heat on meshes with boundary, which costs up to 0.22 points on
// blobby_3cc). A third of a percentage point of mean relative error is well
// below the method's own error and above what those choices change.
constexpr double kSlackVsCgal = 0.003;

constexpr double kInf = std::numeric_limits<double>::infinity();

Mesh loadMesh(const std::string& name) {
  return heatgeo::core::readMeshFile(std::filesystem::path(HEATGEO_MESH_DIR) / name).mesh;
}

// A few sources spread over the vertex order (files list vertices in scan
// or construction order, so these land on different parts of the shape).
std::vector<std::uint32_t> spreadVertices(std::size_t n, std::size_t count) {
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < count; ++i) out.push_back(static_cast<std::uint32_t>(i * n / count));
  return out;
}

bool anyNan(const std::vector<double>& d) {
  return std::any_of(d.begin(), d.end(), [](double x) { return std::isnan(x); });
}

struct MeshCase {
  const char* file;
  // Bound on heatgeo's mean relative error (mean over the compared vertices
  // of |d - d_exact| / d_exact, averaged over the sources) at m = 1, t = h².
  double tolerance;
  // The same bound for the point and multi-source sets (set by set).
  double point_tolerance;
  const char* why;
};

std::ostream& operator<<(std::ostream& os, const MeshCase& c) {
  return os << c.file;
}

// Tolerances: each about 20% above the error measured at m = 1 (CGAL's own
// time step) on three spread sources, so that a real regression fails and
// noise from a reordered sum does not; "measured" is heatgeo / CGAL Direct
// for the vertex sources, then the worst point or multi-source set. Every
// run prints the current numbers.
const MeshCase kCases[] = {
    {"elephant.off", 0.028, 0.065,
     "closed, fairly regular: vertex 2.32% / 2.32%, point sets up to 5.4%"},
    {"cow.off", 0.023, 0.08,
     "closed, 3077 obtuse corners (negative cotan weights): heatgeo 1.91% with the default "
     "intrinsic Delaunay Laplacian (cotan 3.7% thanks to the far-field trust test, which treats "
     "u <= 0 as untrusted), CGAL Direct 4.6%, CGAL iDT 2.0%"},
    {"fandisk.off", 0.015, 0.03,
     "CAD model, sharp creases, long thin triangles: 1.26% / 1.26%, point sets up to 2.2%"},
    {"blobby_3cc.off", 0.028, 0.07,
     "three components with boundary, compared on the source's component: 2.36% / 2.14% "
     "(averaged Neumann/Dirichlet heat vs CGAL's Neumann), point sets up to 5.8%"},
    {"elephant-with-holes.off", 0.042, 0.08,
     "1353 boundary edges, where the boundary condition matters most: 3.55% / 3.46%, point "
     "sets up to 6.9%"},
    {"cube_quad.off", 0.12, 0.6,
     "8 vertices: t = h² smooths over the whole cube, the method cannot resolve it: "
     "9.7% / 9.7%, a point source inside a face up to 49%"},
    {"sphere966.off", 0.024, 0.08,
     "smooth and regular: intrinsic Delaunay (336 flips) 1.96% here / CGAL iDT 1.94%, cotan "
     "1.56% / CGAL Direct 1.56% (over other sources bench_accuracy finds iDT the better one); "
     "point sources up to 6.8% (the smoothed cone tip costs more between vertices)"},
};

class ExactComparison : public ::testing::TestWithParam<MeshCase> {};

// Single-vertex sources: error against exact geodesics, zero at the source,
// no NaN, +inf exactly where no path exists, and no worse than CGAL's heat
// method at the same t.
TEST_P(ExactComparison, VertexSourcesMatchExactGeodesics) {
  const MeshCase& c = GetParam();
  const Mesh mesh = loadMesh(c.file);
  // heatgeo's intrinsic Delaunay flips are held against CGAL's intrinsic
  // Delaunay mode, and heatgeo's cotan Laplacian against CGAL's Direct mode,
  // at the same t. (The default, kAuto, refines these meshes, with its own
  // t; Default.* and bench_accuracy hold that against exact.)
  PrepareOptions idt_options;
  idt_options.laplacian = LaplacianKind::kIntrinsicDelaunay;
  const auto solver = HeatSolver::prepare(mesh, idt_options);
  PrepareOptions cotan_options;
  cotan_options.laplacian = LaplacianKind::kCotan;
  const auto cotan = HeatSolver::prepare(mesh, cotan_options);
  CgalHeatMethod cgal(mesh, CgalHeatMethod::Mode::kDirect);
  CgalHeatMethod cgal_idt(mesh, CgalHeatMethod::Mode::kIntrinsicDelaunay);
  ExactGeodesics exact(mesh);

  // Same t on both sides: heatgeo's t = m h² with h over undirected edges is
  // CGAL's formula at m = 1, so the defaults already agree.
  const double t = cgal.timeStep();
  ASSERT_NEAR(solver->stats().time_step, t, 1e-12 * t) << "heatgeo and CGAL time steps differ";

  double hg_sum = 0, cg_sum = 0, idt_sum = 0, hg_l1 = 0, cot_sum = 0;
  const auto sources = spreadVertices(mesh.numVertices(), 3);
  for (std::uint32_t s : sources) {
    const std::vector<Source> set{Source::atVertex(s)};
    const std::vector<double> e = exact.distances(set);
    const std::vector<double> d = solver->distance(set);
    const std::vector<double> dc = cotan->distance(set);
    const std::vector<double> g = cgal.distances(std::span(&s, 1));
    const std::vector<double> gi = cgal_idt.distances(std::span(&s, 1));

    EXPECT_EQ(d[s], 0.0) << "source " << s;
    EXPECT_FALSE(anyNan(d)) << "source " << s;
    const ErrorStats hs = compareDistances(d, e);
    EXPECT_EQ(hs.mismatched_infinite, 0u) << "source " << s << ": +inf must mark exactly "
                                          << "the vertices no surface path reaches";
    ASSERT_GT(hs.compared, 0u);
    const ErrorStats gs = compareDistances(g, e);
    const ErrorStats is = compareDistances(gi, e);
    hg_sum += hs.mean_relative;
    cot_sum += compareDistances(dc, e).mean_relative;
    hg_l1 += hs.l1_relative;
    cg_sum += gs.mean_relative;
    idt_sum += is.mean_relative;
  }
  const double n = static_cast<double>(sources.size());
  const double hg = hg_sum / n, cg = cg_sum / n, idt = idt_sum / n, cot = cot_sum / n;
  std::printf(
      "[accuracy] %-24s V=%-6zu t=%.4g  mean rel. error: heatgeo %.4f (L1 %.4f, "
      "cotan %.4f)  CGAL direct %.4f  CGAL iDT %.4f\n",
      c.file, mesh.numVertices(), t, hg, hg_l1 / n, cot, cg, idt);
  RecordProperty("heatgeo_mean_relative_error", std::to_string(hg));
  RecordProperty("cgal_direct_mean_relative_error", std::to_string(cg));
  RecordProperty("cgal_idt_mean_relative_error", std::to_string(idt));
  EXPECT_LE(hg, c.tolerance) << c.why;
  EXPECT_LE(hg, idt + kSlackVsCgal)
      << "heatgeo (intrinsic Delaunay) is worse than CGAL's intrinsic Delaunay mode at the same t";
  EXPECT_LE(cot, cg + kSlackVsCgal)
      << "heatgeo (cotan) is worse than CGAL's Direct mode at the same t";
}

// Surface-point sources (inside a face, on an edge) and a multi-vertex
// source set, against CGAL's exact distances from the same points.
TEST_P(ExactComparison, PointAndMultiSourcesMatchExactGeodesics) {
  const MeshCase& c = GetParam();
  const Mesh mesh = loadMesh(c.file);
  const auto solver = HeatSolver::prepare(mesh);
  ExactGeodesics exact(mesh);
  const auto nf = static_cast<std::uint32_t>(mesh.numFaces());
  const auto nv = mesh.numVertices();

  const std::vector<std::vector<Source>> sets = {
      {Source::atPoint(nf / 2, {1.0, 1.0, 1.0})},  // centroid; weights are normalized
      {Source::atPoint(nf / 5, {0.1, 0.3, 0.6})},
      {Source::atPoint((4 * nf) / 5, {0.5, 0.0, 0.5})},  // on an edge
      {Source::atVertex(0), Source::atVertex(static_cast<std::uint32_t>(nv / 2)),
       Source::atPoint(nf - 1, {0.2, 0.2, 0.6})},
  };
  double sum = 0;
  for (std::size_t k = 0; k < sets.size(); ++k) {
    const std::vector<double> e = exact.distances(sets[k]);
    const std::vector<double> d = solver->distance(sets[k]);
    EXPECT_FALSE(anyNan(d)) << "set " << k;
    const ErrorStats s = compareDistances(d, e);
    EXPECT_EQ(s.mismatched_infinite, 0u) << "set " << k;
    // Error near a point source is no larger than near a vertex, so the
    // per-mesh bound holds set by set, with a little room for the coarse cube.
    EXPECT_LE(s.mean_relative, c.point_tolerance) << "set " << k << ": " << c.why;
    std::printf("[accuracy] %-24s source set %zu: heatgeo mean rel. error %.4f\n", c.file, k,
                s.mean_relative);
    sum += s.mean_relative;
  }
  std::printf("[accuracy] %-24s point/multi sources: heatgeo mean rel. error %.4f\n", c.file,
              sum / static_cast<double>(sets.size()));
}

INSTANTIATE_TEST_SUITE_P(RealMeshes, ExactComparison, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<MeshCase>& param_info) {
                           std::string name = param_info.param.file;
                           name = name.substr(0, name.find('.'));
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

// The default settings' bounds (docs/accuracy.md): on a real mesh, a mean
// relative error of at most 1% and a largest absolute error of at most 2% of
// the largest exact distance from the sources, against CGAL's exact
// distances from three spread vertices. bench/accuracy.sh holds the same
// bounds on every libcgal-demo mesh of 2k-50k vertices; here the test
// suite's meshes but cube_quad, whose 8 vertices keep the bound of kCases.
// With the server's accuracy check (PrepareOptions::check_accuracy), whose
// mean, from other sources, must agree with CGAL's measurement here to half
// of it (plus 0.2 points); its max depends more on where the sources are.
struct Measured {
  double mean = 0;      // the sources' mean relative errors, averaged
  double max_abs = 0;   // the largest absolute error over the sources
  double diameter = 0;  // the largest exact distance from them
};

Measured measure(const HeatSolver& solver, ExactGeodesics& exact,
                 const std::vector<std::uint32_t>& sources) {
  Measured m;
  for (std::uint32_t s : sources) {
    const std::vector<Source> set{Source::atVertex(s)};
    const std::vector<double> e = exact.distances(set);
    const ErrorStats stats = compareDistances(solver.distance(set), e);
    EXPECT_EQ(stats.mismatched_infinite, 0u);
    EXPECT_EQ(stats.nan, 0u);
    m.mean += stats.mean_relative / static_cast<double>(sources.size());
    m.max_abs = std::max(m.max_abs, stats.max_abs);
    for (double x : e) {
      if (std::isfinite(x)) m.diameter = std::max(m.diameter, x);
    }
  }
  return m;
}

// The default as the server prepares it: with the accuracy check.
std::shared_ptr<const HeatSolver> checkedSolver(const Mesh& mesh) {
  PrepareOptions options;
  options.check_accuracy = true;
  return HeatSolver::prepare(mesh, options);
}

TEST(Default, WithinOnePercentOfExact) {
  for (const char* file : {"elephant.off", "cow.off", "fandisk.off", "blobby_3cc.off",
                           "elephant-with-holes.off", "sphere966.off"}) {
    SCOPED_TRACE(file);
    const Mesh mesh = loadMesh(file);
    const auto solver = checkedSolver(mesh);
    ExactGeodesics exact(mesh);
    const Measured m = measure(*solver, exact, spreadVertices(mesh.numVertices(), 3));
    std::printf("[accuracy] %-24s default: mean rel. error %.4f, max abs / diameter %.4f\n", file,
                m.mean, m.max_abs / m.diameter);
    EXPECT_LE(m.mean, 0.01);
    EXPECT_LE(m.max_abs, 0.02 * m.diameter);
    const heatgeo::core::AccuracyCheck& check = solver->stats().accuracy;
    const std::size_t n = mesh.numVertices();
    EXPECT_EQ(check.checked, n >= 1000 && n <= 10'000) << n;
    if (check.checked) {
      std::printf("[accuracy] %-24s check: mean rel. error %.4f, max %.4f, %s\n", file,
                  check.mean_relative_error, check.max_error,
                  check.within_bounds ? "heat" : "exact");
      EXPECT_EQ(check.sources, 3u);
      EXPECT_NEAR(check.mean_relative_error, m.mean, 0.5 * m.mean + 0.002);
    }
  }
}

// The check's numbers, recomputed from its documented sources (vertex
// ⌊(0.25 + k/φ mod 1)·(n - 1)⌋, k = 0, 1, 2) with CGAL's exact distances.
TEST(AccuracyCheck, MatchesCgalFromItsSources) {
  for (const char* file : {"elephant.off", "blobby_3cc.off"}) {
    SCOPED_TRACE(file);
    const Mesh mesh = loadMesh(file);
    const auto solver = checkedSolver(mesh);
    ExactGeodesics exact(mesh);
    const std::size_t n = mesh.numVertices();
    std::vector<std::uint32_t> sources;
    for (int k = 0; k < 3; ++k) {
      const double at = std::fmod(0.25 + k / std::numbers::phi, 1.0);
      sources.push_back(static_cast<std::uint32_t>(at * static_cast<double>(n - 1)));
    }
    const Measured m = measure(*solver, exact, sources);
    const heatgeo::core::AccuracyCheck& check = solver->stats().accuracy;
    ASSERT_TRUE(check.checked);
    EXPECT_NEAR(check.mean_relative_error, m.mean, 1e-9);
    EXPECT_NEAR(check.max_error, m.max_abs / m.diameter, 1e-9);
    EXPECT_EQ(check.within_bounds, m.mean <= 0.008 && m.max_abs / m.diameter <= 0.016);
  }
}

// blobby_3cc has three components: distances are +inf exactly on those
// without a source, finite (and exact-like) on the others.
TEST(Components, InfinityExactlyOnComponentsWithoutSource) {
  const Mesh mesh = loadMesh("blobby_3cc.off");
  const auto solver = HeatSolver::prepare(mesh);
  ExactGeodesics exact(mesh);
  ASSERT_EQ(solver->stats().components, 3u);

  // One source; then sources on two components, found from the exact
  // distances (what the first source cannot reach is another component).
  const std::vector<Source> one{Source::atVertex(0)};
  const std::vector<double> e1 = exact.distances(one);
  const auto other = static_cast<std::uint32_t>(
      std::find_if(e1.begin(), e1.end(), [](double x) { return std::isinf(x); }) - e1.begin());
  ASSERT_LT(other, mesh.numVertices()) << "expected unreachable vertices";
  const std::vector<Source> two{Source::atVertex(0), Source::atVertex(other)};

  for (const auto& set : {one, two}) {
    const std::vector<double> e = exact.distances(set);
    const std::vector<double> d = solver->distance(set);
    std::size_t inf = 0;
    for (std::size_t v = 0; v < d.size(); ++v) {
      ASSERT_FALSE(std::isnan(d[v])) << v;
      ASSERT_EQ(std::isinf(d[v]), std::isinf(e[v])) << "vertex " << v;
      if (std::isinf(d[v])) {
        EXPECT_EQ(d[v], std::numeric_limits<double>::infinity()) << v;
        ++inf;
      }
    }
    EXPECT_GT(inf, 0u);
    for (const Source& s : set) EXPECT_EQ(d[s.vertex], 0.0);  // one source per component
    EXPECT_LE(compareDistances(d, e).mean_relative, 0.035);
  }
}

// Intrinsic Delaunay refinement against exact geodesics on sliver-heavy
// versions of two real meshes (bench_accuracy's "+slivers": half the faces
// split at a random point just inside an edge), one closed, one with
// boundary and three components. The refined solver must be clearly closer
// to exact than the flips alone and than CGAL's intrinsic Delaunay mode.
// Bounds about 20% above the measured values (printed), as above.
TEST(Refinement, SliverMeshesCloserToExactThanFlips) {
  struct Case {
    const char* file;
    double bound;        // on the refined solver's mean relative error
    double point_bound;  // on its error from a surface point
  };
  // Measured (mean relative error, three spread vertex sources):
  // elephant+slivers refined 1.06%, flips 2.01%, CGAL iDT 1.82%, point
  // source refined 2.3% (flips 2.8%); blobby_3cc+slivers refined 1.09%,
  // flips 1.56%, CGAL iDT 1.42%, point source refined 6.6% (flips 6.9%: a
  // point between vertices of a coarse component, see kCases). (Before
  // small meshes were refined to about 20k vertices: 1.12% and 1.15%.)
  for (const Case& c :
       {Case{"elephant.off", 0.0078, 0.03}, Case{"blobby_3cc.off", 0.0088, 0.085}}) {
    SCOPED_TRACE(c.file);
    const Mesh mesh = heatgeo::core::addSlivers(loadMesh(c.file), 0.5, 7);
    PrepareOptions refined_options;
    refined_options.laplacian = LaplacianKind::kIntrinsicDelaunayRefined;
    const auto refined = HeatSolver::prepare(mesh, refined_options);
    PrepareOptions flip_options;
    flip_options.laplacian = LaplacianKind::kIntrinsicDelaunay;
    const auto flips = HeatSolver::prepare(mesh, flip_options);
    CgalHeatMethod cgal_idt(mesh, CgalHeatMethod::Mode::kIntrinsicDelaunay);
    ExactGeodesics exact(mesh);
    double ref_sum = 0, flip_sum = 0, cgal_sum = 0;
    const auto sources = spreadVertices(mesh.numVertices(), 3);
    for (std::uint32_t s : sources) {
      const std::vector<Source> set{Source::atVertex(s)};
      const std::vector<double> e = exact.distances(set);
      const std::vector<double> d = refined->distance(set);
      ASSERT_EQ(d.size(), mesh.numVertices());
      EXPECT_EQ(d[s], 0.0);
      const ErrorStats rs = compareDistances(d, e);
      EXPECT_EQ(rs.mismatched_infinite, 0u);
      EXPECT_EQ(rs.nan, 0u);
      ref_sum += rs.mean_relative;
      flip_sum += compareDistances(flips->distance(set), e).mean_relative;
      cgal_sum += compareDistances(cgal_idt.distances(std::span(&s, 1)), e).mean_relative;
    }
    const double n = static_cast<double>(sources.size());
    const double ref = ref_sum / n, flip = flip_sum / n, cgal = cgal_sum / n;
    // A surface point inside a face: against the exact distance from it.
    const std::vector<Source> point{Source::atPoint(11, {0.2, 0.3, 0.5})};
    const std::vector<double> point_exact = exact.distances(point);
    const double point_err = compareDistances(refined->distance(point), point_exact).mean_relative;
    const double point_flips = compareDistances(flips->distance(point), point_exact).mean_relative;
    std::printf(
        "[refinement] %s+slivers V=%zu inserted %zu: mean rel. error refined %.4f, flips %.4f, "
        "CGAL iDT %.4f; point source refined %.4f, flips %.4f\n",
        c.file, mesh.numVertices(), refined->stats().inserted_vertices, ref, flip, cgal, point_err,
        point_flips);
    EXPECT_GT(refined->stats().inserted_vertices, 0u);
    EXPECT_LE(ref, c.bound);
    EXPECT_LT(ref, 0.85 * flip) << "refinement should be clearly closer to exact than flips";
    EXPECT_LT(ref, cgal) << "refinement should beat CGAL's intrinsic Delaunay mode here";
    EXPECT_LE(point_err, c.point_bound);
    EXPECT_LE(point_err, point_flips + kSlackVsCgal);
  }
}

// The unit square with the square hole [0.4, 0.6]² cut out of a 40×40 grid
// (whole cells, so the hole's sides are mesh edges), optionally with slivers
// (addSlivers puts its vertices inside faces, so the domain stays the same).
// The exact distance in it is known: a straight segment where it misses the
// hole, else the shortest path through the hole's corners (a visibility graph
// of the source, the four corners and the target).
struct HoledSquare {
  static constexpr double kLo = 0.4, kHi = 0.6;
  Mesh mesh;

  explicit HoledSquare(bool slivers) {
    const Mesh g = heatgeo::core::grid(40, 40, 1.0, 1.0);
    std::vector<std::int64_t> index(g.numVertices(), -1);
    for (const auto& f : g.faces) {
      double cx = 0, cy = 0;
      for (std::uint32_t v : f) cx += g.vertices[v][0] / 3, cy += g.vertices[v][1] / 3;
      if (cx > kLo && cx < kHi && cy > kLo && cy < kHi) continue;
      heatgeo::core::Triangle t;
      for (int k = 0; k < 3; ++k) {
        if (index[f[k]] < 0) {
          index[f[k]] = static_cast<std::int64_t>(mesh.vertices.size());
          mesh.vertices.push_back(g.vertices[f[k]]);
        }
        t[k] = static_cast<std::uint32_t>(index[f[k]]);
      }
      mesh.faces.push_back(t);
    }
    if (slivers) mesh = heatgeo::core::addSlivers(mesh, 0.5, 7);
  }

  // Whether the segment pq passes through the open hole (touching its sides
  // or corners is allowed: shortest paths run along them).
  static bool crossesHole(double px, double py, double qx, double qy) {
    double t0 = 0, t1 = 1;
    const double d[2] = {qx - px, qy - py}, p[2] = {px, py};
    for (int axis = 0; axis < 2; ++axis) {  // clip to the closed square, slab by slab
      if (d[axis] == 0) {
        if (p[axis] < kLo || p[axis] > kHi) return false;
        continue;
      }
      double a = (kLo - p[axis]) / d[axis], b = (kHi - p[axis]) / d[axis];
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
    }
    if (!(t1 - t0 > 1e-12)) return false;
    const double tm = 0.5 * (t0 + t1), mx = px + tm * d[0], my = py + tm * d[1];
    constexpr double kEps = 1e-12;
    return mx > kLo + kEps && mx < kHi - kEps && my > kLo + kEps && my < kHi - kEps;
  }

  // Dijkstra over the source, the hole's corners and the target.
  static double distance(double sx, double sy, double tx, double ty) {
    const double pts[6][2] = {{sx, sy}, {kLo, kLo}, {kLo, kHi}, {kHi, kLo}, {kHi, kHi}, {tx, ty}};
    double dist[6] = {0, kInf, kInf, kInf, kInf, kInf};
    bool done[6] = {};
    for (int round = 0; round < 6; ++round) {
      int u = -1;
      for (int i = 0; i < 6; ++i) {
        if (!done[i] && (u < 0 || dist[i] < dist[u])) u = i;
      }
      done[u] = true;
      for (int v = 0; v < 6; ++v) {
        if (done[v] || crossesHole(pts[u][0], pts[u][1], pts[v][0], pts[v][1])) continue;
        dist[v] =
            std::min(dist[v], dist[u] + std::hypot(pts[u][0] - pts[v][0], pts[u][1] - pts[v][1]));
      }
    }
    return dist[5];
  }

  std::uint32_t nearestVertex(double x, double y) const {
    std::uint32_t best = 0;
    double best_d = kInf;
    for (std::uint32_t v = 0; v < mesh.numVertices(); ++v) {
      const double d = std::hypot(mesh.vertices[v][0] - x, mesh.vertices[v][1] - y);
      if (d < best_d) best_d = d, best = v;
    }
    return best;
  }

  // Sources: one with the hole between it and the far side, one in a
  // corner (paths wrap around two sides of the hole), one beside the hole.
  std::vector<std::uint32_t> sources() const {
    return {nearestVertex(0.1, 0.5), nearestVertex(0.05, 0.05), nearestVertex(0.5, 0.3)};
  }

  std::vector<double> truth(std::uint32_t s) const {
    std::vector<double> out(mesh.numVertices());
    const auto& p = mesh.vertices[s];
    for (std::size_t v = 0; v < out.size(); ++v) {
      out[v] = distance(p[0], p[1], mesh.vertices[v][0], mesh.vertices[v][1]);
    }
    return out;
  }
};

// The oracle on a domain with a hole, where shortest paths bend at boundary
// vertices (the hole's corners): it must equal the analytic distance, with
// and without slivers (whose vertices lie just inside an edge: 1e-4 to 1e-2
// of the way to the opposite corner).
TEST(Oracle, SquareWithHoleMatchesVisibilityGraph) {
  for (bool slivers : {false, true}) {
    SCOPED_TRACE(slivers ? "with slivers" : "grid");
    const HoledSquare square(slivers);
    ExactGeodesics exact(square.mesh);
    for (std::uint32_t s : square.sources()) {
      const std::vector<double> d = exact.distances(std::vector<Source>{Source::atVertex(s)});
      const std::vector<double> truth = square.truth(s);
      double worst = 0;
      for (std::size_t v = 0; v < d.size(); ++v) worst = std::max(worst, std::abs(d[v] - truth[v]));
      EXPECT_LT(worst, 1e-9) << "source " << s;  // measured: 1e-15 (the side is 1)
    }
  }
}

// Refinement on meshes with holes, by default (auto refines both: a third of
// their faces are slivers) against exact distances.
//  - The holed square with slivers against its analytic distance: measured
//    0.63% mean relative error, CGAL Direct 1.85%.
//  - elephant-with-holes+slivers (106 holes, half of its vertices on the
//    boundary) against CGAL's exact geodesics: measured 1.17%, CGAL Direct
//    2.77% (from these sources; bench_accuracy's give 1.21% and 2.68%).
//    The bound asks for half of CGAL Direct's error, which this mesh reaches
//    because the refined mesh takes its directions from log u with a
//    smaller t (tuning::kRefinedTimeScale): the heat method's own smoothing
//    near the holes shrinks only like √t.
// The bounds hold what is reached: about 15% above the measured errors, and
// ratios to CGAL Direct (measured 0.34 and 0.42) with the same margin, which
// for elephant-with-holes+slivers is the 0.5.
TEST(Refinement, MeshesWithHolesAgainstExact) {
  struct Case {
    const char* name;
    double bound;       // on the default's mean relative error
    double cgal_ratio;  // ... and on its ratio to CGAL Direct's
  };
  for (const Case& c : {Case{"holed square+slivers", 0.0073, 0.40},
                        Case{"elephant-with-holes.off+slivers", 0.0135, 0.50}}) {
    SCOPED_TRACE(c.name);
    const bool square = std::string(c.name).rfind("holed", 0) == 0;
    std::optional<HoledSquare> holed;
    if (square) holed.emplace(true);
    const Mesh mesh = square
                          ? holed->mesh
                          : heatgeo::core::addSlivers(loadMesh("elephant-with-holes.off"), 0.5, 7);
    const auto solver = HeatSolver::prepare(mesh);
    EXPECT_EQ(solver->stats().laplacian, LaplacianKind::kIntrinsicDelaunayRefined);
    CgalHeatMethod cgal(mesh, CgalHeatMethod::Mode::kDirect);
    std::optional<ExactGeodesics> exact;
    if (!square) exact.emplace(mesh);
    const std::vector<std::uint32_t> sources =
        square ? holed->sources() : spreadVertices(mesh.numVertices(), 3);
    double sum = 0, cgal_sum = 0;
    for (std::uint32_t s : sources) {
      const std::vector<Source> set{Source::atVertex(s)};
      const std::vector<double> truth = square ? holed->truth(s) : exact->distances(set);
      const ErrorStats stats = compareDistances(solver->distance(set), truth);
      EXPECT_EQ(stats.mismatched_infinite, 0u);
      EXPECT_EQ(stats.nan, 0u);
      sum += stats.mean_relative;
      cgal_sum += compareDistances(cgal.distances(std::span(&s, 1)), truth).mean_relative;
    }
    const double err = sum / 3, cgal_err = cgal_sum / 3;
    std::printf("[holes] %s V=%zu inserted %zu: mean rel. error default %.4f, CGAL Direct %.4f\n",
                c.name, mesh.numVertices(), solver->stats().inserted_vertices, err, cgal_err);
    EXPECT_LE(err, c.bound);
    EXPECT_LE(err, c.cgal_ratio * cgal_err);
  }
}

// The oracle itself: on the cube the exact distances from a corner are known
// (edge a: a to a neighbor, a·√2 across a face, a·√5 to the opposite corner,
// unfolding two faces), and a point source at a corner equals that vertex
// source, whatever the corner's position in CGAL's halfedge order.
TEST(Oracle, CubeCornersAreExact) {
  const Mesh mesh = loadMesh("cube_quad.off");
  ASSERT_EQ(mesh.numVertices(), 8u);
  ASSERT_EQ(mesh.numFaces(), 12u);
  ExactGeodesics exact(mesh);
  const std::vector<double> d = exact.distances(std::vector<Source>{Source::atVertex(0)});
  const auto& p0 = mesh.vertices[0];
  double a = 0;  // the edge: every coordinate differs from p0's by 0 or a
  for (const auto& p : mesh.vertices) {
    for (int i = 0; i < 3; ++i) a = std::max(a, std::abs(p[i] - p0[i]));
  }
  for (std::size_t v = 0; v < 8; ++v) {
    int differ = 0;
    for (int i = 0; i < 3; ++i) differ += std::abs(mesh.vertices[v][i] - p0[i]) > 1e-12 * a;
    const double expected[] = {0, a, a * std::sqrt(2.0), a * std::sqrt(5.0)};
    EXPECT_NEAR(d[v], expected[differ], 1e-9 * a) << "vertex " << v;
  }

  const Mesh elephant = loadMesh("elephant.off");
  ExactGeodesics ex(elephant);
  const std::uint32_t f = 100;
  for (int corner = 0; corner < 3; ++corner) {
    std::array<double, 3> bary{0, 0, 0};
    bary[static_cast<std::size_t>(corner)] = 1;
    const auto by_point = ex.distances(std::vector<Source>{Source::atPoint(f, bary)});
    const auto by_vertex = ex.distances(
        std::vector<Source>{Source::atVertex(elephant.faces[f][static_cast<std::size_t>(corner)])});
    for (std::size_t v = 0; v < by_point.size(); v += 97) {
      EXPECT_NEAR(by_point[v], by_vertex[v], 1e-9) << "corner " << corner << ", vertex " << v;
    }
  }
}

// Polyhedral distances on sphere966 are close to great-circle distances: a
// check that the oracle measures on the surface, not through space.
TEST(Oracle, SphereIsCloseToGreatCircles) {
  const Mesh mesh = loadMesh("sphere966.off");
  ExactGeodesics exact(mesh);
  const std::vector<double> d = exact.distances(std::vector<Source>{Source::atVertex(0)});
  auto norm = [](const heatgeo::core::Vec3& p) {
    return std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
  };
  double radius = 0;
  for (const auto& p : mesh.vertices) radius += norm(p);
  radius /= static_cast<double>(mesh.numVertices());
  const auto& p0 = mesh.vertices[0];
  double sum = 0;
  std::size_t count = 0;
  for (std::size_t v = 1; v < mesh.numVertices(); ++v) {
    const auto& p = mesh.vertices[v];
    const double c = (p0[0] * p[0] + p0[1] * p[1] + p0[2] * p[2]) / (norm(p0) * norm(p));
    const double great = radius * std::acos(std::clamp(c, -1.0, 1.0));
    if (great < 0.2 * radius) continue;  // near the source the faceting dominates
    sum += std::abs(d[v] - great) / great;
    ++count;
  }
  EXPECT_LT(sum / static_cast<double>(count), 0.02);
}

}  // namespace
