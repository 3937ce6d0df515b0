// Geodesic paths on surfaces whose geodesics are known in closed form: a flat
// square (straight lines, exact to round-off, also on an irregular
// triangulation whose edges run every way), an open cylinder (intrinsically
// flat: straight lines in its unrolling, across the seam where that is
// shorter), the sphere (great circles, to within a tolerance that shrinks
// under refinement), and the failure cases.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <numbers>
#include <random>
#include <thread>
#include <vector>

#include "heatgeo/error.h"
#include "heatgeo/generators.h"
#include "heatgeo/geodesic_path.h"
#include "heatgeo/heat_solver.h"
#include "path_checks.h"
#include "test_support.h"

namespace {

using heatgeo::core::Error;
using heatgeo::core::ErrorCode;
using heatgeo::core::GeodesicPath;
using heatgeo::core::geodesicPaths;
using heatgeo::core::HeatSolver;
using heatgeo::core::Mesh;
using heatgeo::core::Source;
using heatgeo::core::Vec3;
using heatgeo::test::at;
using heatgeo::test::dist3;
using heatgeo::test::expectValidPath;

Vec3 endXyz(const Mesh& m, const Source& s) {
  return s.kind == Source::Kind::kVertex ? m.vertices[s.vertex] : at(m, s.point);
}

// Random surface points and vertices of `m`, `count` of each.
std::vector<Source> randomEnds(const Mesh& m, int count, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::uint32_t> face(0,
                                                    static_cast<std::uint32_t>(m.numFaces() - 1));
  std::uniform_int_distribution<std::uint32_t> vertex(
      0, static_cast<std::uint32_t>(m.numVertices() - 1));
  std::uniform_real_distribution<double> w(0.0, 1.0);
  std::vector<Source> out;
  for (int i = 0; i < count; ++i) {
    out.push_back(Source::atVertex(vertex(rng)));
    const double a = w(rng), b = w(rng), c = w(rng);
    out.push_back(Source::atPoint(face(rng), {a / (a + b + c), b / (a + b + c), c / (a + b + c)}));
  }
  return out;
}

// On a flat convex region every path must be the straight segment.
void expectStraight(const Mesh& m, double scale, std::uint32_t seed) {
  const auto solver = HeatSolver::prepare(m);
  const std::vector<Source> ends = randomEnds(m, 12, seed);
  for (std::size_t i = 0; i < 4; ++i) {
    const Source& source = ends[i];
    const auto paths = geodesicPaths(*solver, source, ends);
    ASSERT_EQ(paths.size(), ends.size());
    for (std::size_t k = 0; k < ends.size(); ++k) {
      ASSERT_TRUE(paths[k].has_value());
      const Vec3 a = endXyz(m, source), b = endXyz(m, ends[k]);
      expectValidPath(m, *paths[k], a, b, scale);
      EXPECT_NEAR(paths[k]->length, dist3(a, b), 1e-9 * (1 + dist3(a, b)))
          << "source " << i << " target " << k;
    }
  }
}

TEST(GeodesicPath, StraightOnAGrid) {
  expectStraight(heatgeo::core::grid(24, 12, 2.0, 1.0), 0.08, 1);
}

TEST(GeodesicPath, StraightOnAnIrregularSquare) {
  expectStraight(heatgeo::core::irregularSquare(30, 1.0, 0.35, 3), 0.03, 2);
}

TEST(GeodesicPath, StraightWithSlivers) {
  expectStraight(heatgeo::core::addSlivers(heatgeo::core::grid(16, 16), 0.5, 4), 0.06, 3);
}

// The open cylinder's unrolling is a flat strip of width around × chord,
// periodic: the exact distance is the shortest of the straight lines to the
// target's copies.
TEST(GeodesicPath, CylinderAcrossTheSeam) {
  const int around = 40, along = 12;
  const double length = 2.0;
  const Mesh m = heatgeo::core::cylinder(around, along, 1.0, length);
  const double chord = 2 * std::sin(std::numbers::pi / around);
  auto coords = [&](std::uint32_t v) {
    return std::pair<double, double>{(v % around) * chord, length * (v / around) / along};
  };
  const auto solver = HeatSolver::prepare(m);
  const std::uint32_t source = 3 + 2 * around;
  std::vector<Source> targets;
  for (std::uint32_t v = 0; v < m.numVertices(); v += 7) targets.push_back(Source::atVertex(v));
  targets.push_back(Source::atVertex(around - 4 + 9 * around));  // across the seam
  const auto paths = geodesicPaths(*solver, Source::atVertex(source), targets);
  int across = 0;
  for (std::size_t k = 0; k < targets.size(); ++k) {
    ASSERT_TRUE(paths[k].has_value());
    const auto [s0, z0] = coords(source);
    const auto [s1, z1] = coords(targets[k].vertex);
    double exact = std::numeric_limits<double>::infinity();
    for (int wrap = -1; wrap <= 1; ++wrap) {
      exact = std::min(exact, std::hypot(s1 + wrap * around * chord - s0, z1 - z0));
    }
    if (std::abs(s1 - s0) > around * chord / 2) ++across;
    expectValidPath(m, *paths[k], m.vertices[source], m.vertices[targets[k].vertex], chord);
    EXPECT_NEAR(paths[k]->length, exact, 1e-9 * (1 + exact)) << "target " << targets[k].vertex;
  }
  EXPECT_GT(across, 10);
}

// A polyhedral geodesic on an inscribed icosphere tends to the great circle
// as it is refined: the error at each level is bounded by one that shrinks.
TEST(GeodesicPath, SphereGreatCircles) {
  double previous = 1.0;
  for (int level = 3; level <= 5; ++level) {
    const Mesh m = heatgeo::core::icosphere(level);
    const auto solver = HeatSolver::prepare(m);
    const std::uint32_t source = 0;
    std::vector<Source> targets;
    for (std::uint32_t v = 1; v < m.numVertices();
         v += static_cast<std::uint32_t>(m.numVertices() / 40)) {
      targets.push_back(Source::atVertex(v));
    }
    const auto paths = geodesicPaths(*solver, Source::atVertex(source), targets);
    double worst = 0;
    for (std::size_t k = 0; k < targets.size(); ++k) {
      ASSERT_TRUE(paths[k].has_value());
      const Vec3& a = m.vertices[source];
      const Vec3& b = m.vertices[targets[k].vertex];
      expectValidPath(m, *paths[k], a, b, 0.1);
      const double gc = heatgeo::test::greatCircle(a, b, 1.0);
      if (gc < 0.5) continue;  // near antipodes and neighbours say little
      worst = std::max(worst, std::abs(paths[k]->length - gc) / gc);
    }
    EXPECT_LT(worst, previous / 2.5) << "level " << level;
    EXPECT_LT(worst, 0.02 / std::pow(4.0, level - 3)) << "level " << level;
    previous = worst;
  }
}

// Ends given as positions in space snap to the closest surface point: on a
// flat grid, a position above a point of the square gives the straight path
// from that point.
TEST(GeodesicPath, PositionsSnapToTheSurface) {
  const Mesh m = heatgeo::core::grid(20, 20);
  const auto solver = HeatSolver::prepare(m);
  const Vec3 from{0.21, 0.33, 0.5};
  const Vec3 to{0.87, 0.64, -0.25};
  const auto paths =
      geodesicPaths(*solver, Source::atPosition(from), std::vector<Source>{Source::atPosition(to)});
  ASSERT_TRUE(paths[0].has_value());
  const double straight = std::hypot(to[0] - from[0], to[1] - from[1]);
  EXPECT_NEAR(paths[0]->length, straight, 1e-9);
  EXPECT_NEAR(paths[0]->points.front().xyz[0], from[0], 1e-12);
  EXPECT_NEAR(paths[0]->points.back().xyz[1], to[1], 1e-12);
}

// An L-shaped flat domain: a path between the two arms wraps the reflex
// boundary corner, so its length is the two straight pieces through it.
TEST(GeodesicPath, AroundABoundaryCorner) {
  const Mesh full = heatgeo::core::grid(20, 20, 2.0, 2.0);
  Mesh m;
  std::vector<std::uint32_t> index(full.numVertices(), 0xffffffffu);
  for (const auto& t : full.faces) {
    const Vec3 c{(full.vertices[t[0]][0] + full.vertices[t[1]][0] + full.vertices[t[2]][0]) / 3,
                 (full.vertices[t[0]][1] + full.vertices[t[1]][1] + full.vertices[t[2]][1]) / 3, 0};
    if (c[0] > 1 && c[1] > 1) continue;  // the removed quadrant
    heatgeo::core::Triangle out;
    for (int k = 0; k < 3; ++k) {
      if (index[t[k]] == 0xffffffffu) {
        index[t[k]] = static_cast<std::uint32_t>(m.vertices.size());
        m.vertices.push_back(full.vertices[t[k]]);
      }
      out[k] = index[t[k]];
    }
    m.faces.push_back(out);
  }
  auto at = [&](int i, int j) { return index[static_cast<std::size_t>(j * 21 + i)]; };
  const auto solver = HeatSolver::prepare(m);
  const Vec3 corner{1, 1, 0};
  const std::vector<std::pair<int, int>> ends{{18, 5}, {12, 2}, {19, 9}, {14, 0}};
  std::vector<Source> targets;
  for (auto [i, j] : ends) targets.push_back(Source::atVertex(at(i, j)));
  for (auto [si, sj] : std::vector<std::pair<int, int>>{{5, 18}, {2, 12}, {9, 19}}) {
    const Source source = Source::atVertex(at(si, sj));
    const auto paths = geodesicPaths(*solver, source, targets);
    for (std::size_t k = 0; k < targets.size(); ++k) {
      ASSERT_TRUE(paths[k].has_value());
      const Vec3& a = m.vertices[source.vertex];
      const Vec3& b = m.vertices[targets[k].vertex];
      expectValidPath(m, *paths[k], a, b, 0.1);
      // Straight where the segment stays in the L, else through the corner:
      // min(x - 1, y - 1) is concave along it, so its largest value is at an
      // end or where x = y.
      auto inside = [&](double t) {
        return std::min(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])) - 1;
      };
      double reach = std::max(inside(0), inside(1));
      const double den = (b[0] - a[0]) - (b[1] - a[1]);
      if (den != 0) {
        const double t = (a[1] - a[0]) / den;
        if (t > 0 && t < 1) reach = std::max(reach, inside(t));
      }
      const double exact = reach > 0 ? dist3(a, corner) + dist3(corner, b) : dist3(a, b);
      EXPECT_NEAR(paths[k]->length, exact, 1e-9 * exact) << si << "," << sj << " to " << k;
    }
  }
}

// Slivers, a zero-area face and coincident corners: paths still end where
// asked, lie on the faces and are never shorter than the straight line. The
// face on coincident corners makes the grid edge (12, 13) nonmanifold, which
// paths do not cross: a path the straight line would take across it goes
// round its ends instead, a little longer (at most 0.2% here).
TEST(GeodesicPath, DegenerateFacesDoNotBreakPaths) {
  const Mesh m = heatgeo::test::degenerateSliverGrid();
  const auto solver = HeatSolver::prepare(m);
  const std::vector<Source> ends = randomEnds(m, 15, 11);
  const auto paths = geodesicPaths(*solver, Source::atVertex(0), ends);
  for (std::size_t k = 0; k < ends.size(); ++k) {
    ASSERT_TRUE(paths[k].has_value());
    const Vec3 a = m.vertices[0], b = endXyz(m, ends[k]);
    expectValidPath(m, *paths[k], a, b, 0.1);
    EXPECT_TRUE(std::isfinite(paths[k]->length));
    EXPECT_GE(paths[k]->length, dist3(a, b) * (1 - 1e-12));
    EXPECT_LE(paths[k]->length, dist3(a, b) * 1.005);
  }
}

TEST(GeodesicPath, CoincidentEndsGiveOnePoint) {
  const Mesh m = heatgeo::core::grid(6, 6);
  const auto solver = HeatSolver::prepare(m);
  const std::vector<Source> targets{Source::atVertex(8), Source::atPoint(3, {0.2, 0.3, 0.5})};
  auto paths = geodesicPaths(*solver, Source::atVertex(8), targets);
  ASSERT_TRUE(paths[0].has_value());
  EXPECT_EQ(paths[0]->points.size(), 1u);
  EXPECT_EQ(paths[0]->length, 0.0);
  paths = geodesicPaths(*solver, Source::atPoint(3, {0.2, 0.3, 0.5}), targets);
  ASSERT_TRUE(paths[1].has_value());
  EXPECT_EQ(paths[1]->points.size(), 1u);
  EXPECT_EQ(paths[1]->length, 0.0);
}

TEST(GeodesicPath, OtherComponentIsUnreachable) {
  Mesh b = heatgeo::core::grid(5, 5);
  for (Vec3& p : b.vertices) p[0] += 3.0;
  const Mesh m = heatgeo::core::concatenate(heatgeo::core::grid(5, 5), b);
  const auto solver = HeatSolver::prepare(m);
  const std::uint32_t far = static_cast<std::uint32_t>(m.numVertices() - 1);
  const std::vector<Source> targets{
      Source::atVertex(far), Source::atVertex(7),
      Source::atPoint(static_cast<std::uint32_t>(m.numFaces() - 1), {1, 1, 1})};
  const auto paths = geodesicPaths(*solver, Source::atVertex(0), targets);
  EXPECT_FALSE(paths[0].has_value());
  ASSERT_TRUE(paths[1].has_value());
  EXPECT_NEAR(paths[1]->length, dist3(m.vertices[0], m.vertices[7]), 1e-12);
  EXPECT_FALSE(paths[2].has_value());
}

TEST(GeodesicPath, BadInputThrows) {
  const Mesh m = heatgeo::core::grid(4, 4);
  const auto solver = HeatSolver::prepare(m);
  const std::vector<Source> none;
  auto code = [&](auto&& call) {
    try {
      call();
    } catch (const Error& e) {
      return e.code();
    }
    return ErrorCode::kInternal;
  };
  EXPECT_EQ(code([&] { geodesicPaths(*solver, Source::atVertex(0), none); }),
            ErrorCode::kInvalidInput);
  const std::vector<Source> bad{Source::atVertex(1000)};
  EXPECT_EQ(code([&] { geodesicPaths(*solver, Source::atVertex(0), bad); }),
            ErrorCode::kOutOfRange);
  const std::vector<Source> ok{Source::atVertex(3)};
  EXPECT_EQ(code([&] { geodesicPaths(*solver, Source::atVertex(1000), ok); }),
            ErrorCode::kOutOfRange);
}

// Threads split the targets only: every count gives the same paths.
TEST(GeodesicPath, ThreadCountDoesNotChangePaths) {
  const Mesh m = heatgeo::core::icosphere(3);
  const auto solver = HeatSolver::prepare(m);
  const std::vector<Source> targets = randomEnds(m, 20, 9);
  heatgeo::core::QueryOptions one, four;
  one.threads = 1;
  four.threads = 4;
  const auto a = geodesicPaths(*solver, Source::atVertex(5), targets, one);
  const auto b = geodesicPaths(*solver, Source::atVertex(5), targets, four);
  for (std::size_t k = 0; k < targets.size(); ++k) {
    ASSERT_TRUE(a[k] && b[k]);
    EXPECT_EQ(a[k]->length, b[k]->length);
    EXPECT_EQ(a[k]->points.size(), b[k]->points.size());
  }
}

// The solver builds its tracer once, on the first call, also when threads
// race for it, and counts it in bytesHeld() from then on.
TEST(GeodesicPath, SolverKeepsOneTracerCountedInItsBytes) {
  const Mesh m = heatgeo::core::icosphere(3);
  const auto solver = HeatSolver::prepare(m);
  const std::size_t before = solver->bytesHeld();
  std::vector<const heatgeo::core::PathTracer*> seen(4, nullptr);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < seen.size(); ++i) {
    threads.emplace_back([&, i] { seen[i] = &solver->pathTracer(); });
  }
  for (std::thread& t : threads) t.join();
  for (const auto* t : seen) EXPECT_EQ(t, seen[0]);
  EXPECT_EQ(&solver->pathTracer(), seen[0]);
  EXPECT_GT(seen[0]->bytesHeld(), 48 * m.numFaces());  // neighbours, angles, fans
  EXPECT_EQ(solver->bytesHeld(), before + seen[0]->bytesHeld());
  // geodesicPaths traces with it: the same paths as a tracer of its own.
  const std::vector<Source> targets = randomEnds(m, 5, 4);
  const auto cached = geodesicPaths(*solver, Source::atVertex(2), targets);
  const std::vector<double> field = solver->distance(std::vector<Source>{Source::atVertex(2)});
  const auto own = heatgeo::core::PathTracer(m).paths(field, Source::atVertex(2), targets);
  for (std::size_t k = 0; k < targets.size(); ++k) {
    ASSERT_TRUE(cached[k] && own[k]);
    EXPECT_EQ(cached[k]->length, own[k]->length);
  }
}

// The poll runs before each target and its exception ends the run: on one
// thread, the targets after the failing call are never traced.
TEST(GeodesicPath, PollStopsTheRunBetweenTargets) {
  const Mesh m = heatgeo::core::icosphere(3);
  const auto solver = HeatSolver::prepare(m);
  const std::vector<Source> targets = randomEnds(m, 20, 5);
  const Source source = Source::atVertex(1);
  const std::vector<double> field = solver->distance(std::vector<Source>{source});
  const heatgeo::core::PathTracer& tracer = solver->pathTracer();
  std::atomic<int> calls{0};
  auto stop_at_4 = [&] {
    if (++calls == 4) throw Error(ErrorCode::kInvalidInput, "stop");
  };
  EXPECT_THROW(tracer.paths(field, source, targets, 1, stop_at_4), Error);
  EXPECT_EQ(calls.load(), 4);
  calls = 0;
  EXPECT_THROW(tracer.paths(field, source, targets, 3, stop_at_4), Error);
  EXPECT_LT(calls.load(), static_cast<int>(targets.size()) + 1);
  calls = 0;
  const auto all = tracer.paths(field, source, targets, 2, [&] { ++calls; });
  EXPECT_EQ(calls.load(), static_cast<int>(targets.size()));
  EXPECT_EQ(all.size(), targets.size());
}

}  // namespace
