// Exact geodesics (heatgeo/exact_geodesics.h) against analytic distances:
// flat meshes (Euclidean, also with slivers and jitter), a long strip flat
// and folded (its unfolding), a cube (its
// unfolding), an L-shaped prism (around its saddle vertices), several
// components, and the input checks. CGAL comparisons: tests/cgal/test_exact.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "exact_meshes.h"
#include "heatgeo/error.h"
#include "heatgeo/exact_geodesics.h"
#include "heatgeo/generators.h"
#include "test_support.h"

namespace {

using heatgeo::core::Error;
using heatgeo::core::ErrorCode;
using heatgeo::core::ExactGeodesics;
using heatgeo::core::ExactOptions;
using heatgeo::core::Mesh;
using heatgeo::core::Source;
using heatgeo::core::Vec3;
using heatgeo::test::distance3;
using heatgeo::test::findVertex;

constexpr double kTol = 1e-10;  // relative; the method itself is exact up to round-off

double relative(double got, double want) { return std::abs(got - want) / std::max(want, 1e-12); }

// Every vertex against the Euclidean distance from `p` (a flat convex mesh).
void expectEuclidean(const Mesh& mesh, const std::vector<double>& d, const Vec3& p) {
  ASSERT_EQ(d.size(), mesh.numVertices());
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double want = distance3(mesh.vertices[i], p);
    EXPECT_LE(std::abs(d[i] - want), kTol * std::max(want, 1.0)) << "vertex " << i;
  }
}

Vec3 pointOf(const Mesh& mesh, std::uint32_t f, std::array<double, 3> w) {
  Vec3 p{0, 0, 0};
  const double sum = w[0] + w[1] + w[2];
  for (int c = 0; c < 3; ++c) {
    for (int j = 0; j < 3; ++j) p[j] += w[c] / sum * mesh.vertices[mesh.faces[f][c]][j];
  }
  return p;
}

TEST(ExactGeodesics, FlatGridIsEuclidean) {
  const Mesh mesh = heatgeo::core::grid(16, 12, 2.0, 1.5);
  const ExactGeodesics exact(mesh);
  expectEuclidean(mesh, exact.distance(std::vector{Source::atVertex(0)}), mesh.vertices[0]);
  const std::uint32_t mid = 6 * 17 + 8;
  expectEuclidean(mesh, exact.distance(std::vector{Source::atVertex(mid)}), mesh.vertices[mid]);
  const std::array<double, 3> w{0.2, 0.5, 0.3};
  expectEuclidean(mesh, exact.distance(std::vector{Source::atPoint(40, w)}), pointOf(mesh, 40, w));
  const std::array<double, 3> edge{0.3, 0.7, 0.0};  // on an edge: both faces beside it
  expectEuclidean(mesh, exact.distance(std::vector{Source::atPoint(41, edge)}),
                  pointOf(mesh, 41, edge));
}

TEST(ExactGeodesics, JitteredAndSliverSquaresAreEuclidean) {
  // Obtuse triangles, needles and slivers: still a flat convex square (the
  // jitter keeps every triangle the right way up; a folded one would not be flat).
  for (const Mesh& mesh : {heatgeo::core::irregularSquare(14, 1.0, 0.3, 3),
                           heatgeo::core::addSlivers(heatgeo::core::grid(12, 12), 0.8, 5)}) {
    const ExactGeodesics exact(mesh);
    for (std::uint32_t s : {0u, static_cast<std::uint32_t>(mesh.numVertices() / 2)}) {
      expectEuclidean(mesh, exact.distance(std::vector{Source::atVertex(s)}), mesh.vertices[s]);
    }
  }
}

TEST(ExactGeodesics, FaceOrientationDoesNotMatter) {
  // Frames come from edge lengths alone: flipping faces changes nothing.
  Mesh mesh = heatgeo::core::irregularSquare(10, 1.0, 0.3, 9);
  for (std::size_t f = 0; f < mesh.numFaces(); f += 3) std::swap(mesh.faces[f][0], mesh.faces[f][1]);
  const ExactGeodesics exact(mesh);
  expectEuclidean(mesh, exact.distance(std::vector{Source::atVertex(17)}), mesh.vertices[17]);
}

TEST(ExactGeodesics, SeveralSourcesTakeTheNearest) {
  const Mesh mesh = heatgeo::core::grid(10, 10);
  const ExactGeodesics exact(mesh);
  const std::vector<Source> s{Source::atVertex(0), Source::atVertex(120),
                              Source::atPoint(150, {1, 1, 1})};
  const auto d = exact.distance(s);
  const Vec3 p = pointOf(mesh, 150, {1, 1, 1});
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double want = std::min({distance3(mesh.vertices[i], mesh.vertices[0]),
                                  distance3(mesh.vertices[i], mesh.vertices[120]),
                                  distance3(mesh.vertices[i], p)});
    EXPECT_NEAR(d[i], want, kTol) << i;
  }
}

TEST(ExactGeodesics, CubeUnfoldings) {
  for (int level = 0; level <= 2; ++level) {
    Mesh cube = heatgeo::test::unitCube();
    for (int k = 0; k < level; ++k) cube = heatgeo::core::subdivide(cube);
    const ExactGeodesics exact(cube);
    const int o = findVertex(cube, {0, 0, 0}), far = findVertex(cube, {1, 1, 1});
    const auto d = exact.distance(std::vector{Source::atVertex(static_cast<std::uint32_t>(o))});
    // Corner to opposite corner: across two faces, the unfolded diagonal of a 2 x 1 rectangle.
    EXPECT_LE(relative(d[far], std::sqrt(5.0)), kTol) << "level " << level;
    // On the three faces through the source corner: straight lines.
    for (std::size_t i = 0; i < d.size(); ++i) {
      const Vec3& v = cube.vertices[i];
      if (v[0] == 0 || v[1] == 0 || v[2] == 0) {
        EXPECT_LE(std::abs(d[i] - heatgeo::test::norm(v)), kTol) << "vertex " << i;
      }
    }
  }
  // The bottom face's centre (on its diagonal: a point on an edge) to the
  // top corners: 0.5 across the bottom, then up a side face and across.
  const Mesh cube = heatgeo::test::unitCube();
  int bottom = -1;
  for (std::size_t f = 0; f < cube.numFaces(); ++f) {
    const Vec3 c = pointOf(cube, static_cast<std::uint32_t>(f), {1, 1, 1});
    if (std::abs(c[2]) < 1e-12) bottom = static_cast<int>(f);
  }
  ASSERT_GE(bottom, 0);
  // Weights on the two corners of the face's diagonal (those at (0,0) and (1,1)).
  std::array<double, 3> w{};
  for (int c = 0; c < 3; ++c) {
    const Vec3& v = cube.vertices[cube.faces[bottom][c]];
    w[c] = v[0] == v[1] ? 0.5 : 0.0;
  }
  const ExactGeodesics exact(cube);
  const auto d = exact.distance(std::vector{Source::atPoint(static_cast<std::uint32_t>(bottom), w)});
  for (const Vec3 corner : {Vec3{0, 0, 1}, Vec3{1, 0, 1}, Vec3{0, 1, 1}, Vec3{1, 1, 1}}) {
    EXPECT_LE(relative(d[findVertex(cube, corner)], std::sqrt(2.5)), kTol);
  }
  for (const Vec3 corner : {Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{1, 1, 0}}) {
    EXPECT_LE(relative(d[findVertex(cube, corner)], std::sqrt(0.5)), kTol);
  }
}

TEST(ExactGeodesics, AroundTheSaddlesOfAnLPrism) {
  // On the L-shaped top face the straight segment from (2, 0.5) to (0.5, 2)
  // crosses the notch: the geodesic bends at the reflex corner (1, 1, 1), a
  // saddle vertex, and is 2 sqrt(1.25) long.
  Mesh prism = heatgeo::core::subdivide(heatgeo::core::subdivide(heatgeo::test::lPrism()));
  const ExactGeodesics exact(prism);
  const int s = findVertex(prism, {2, 0.5, 1}), t = findVertex(prism, {0.5, 2, 1});
  ASSERT_GE(s, 0);
  ASSERT_GE(t, 0);
  const auto d = exact.distance(std::vector{Source::atVertex(static_cast<std::uint32_t>(s))});
  EXPECT_LE(relative(d[t], 2 * std::sqrt(1.25)), kTol);
  EXPECT_LE(relative(d[findVertex(prism, {1, 1, 1})], std::sqrt(1.25)), kTol);
}

TEST(ExactGeodesics, OtherComponentsAreUnreachable) {
  const Mesh a = heatgeo::core::grid(6, 6);
  const Mesh mesh = heatgeo::core::concatenate(a, heatgeo::core::icosphere(1));
  const ExactGeodesics exact(mesh);
  const auto d = exact.distance(std::vector{Source::atVertex(3)});
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (i < a.numVertices()) {
      EXPECT_NEAR(d[i], distance3(mesh.vertices[i], mesh.vertices[3]), kTol);
    } else {
      EXPECT_EQ(d[i], std::numeric_limits<double>::infinity());
    }
  }
}

TEST(ExactGeodesics, DegenerateFacesGiveNoNaN) {
  const Mesh mesh = heatgeo::test::degenerateSliverGrid();
  const ExactGeodesics exact(mesh);
  const auto d = exact.distance(std::vector{Source::atVertex(0)});
  for (double x : d) EXPECT_FALSE(std::isnan(x));
  EXPECT_NEAR(d[120], distance3(mesh.vertices[120], mesh.vertices[0]), 1e-9);
}

TEST(ExactGeodesics, ChecksItsInput) {
  const Mesh mesh = heatgeo::core::grid(4, 4);
  const ExactGeodesics exact(mesh);
  auto code = [&](const std::vector<Source>& s) {
    try {
      exact.distance(s);
    } catch (const Error& e) {
      return e.code();
    }
    return ErrorCode::kInternal;
  };
  EXPECT_EQ(code({}), ErrorCode::kInvalidInput);
  EXPECT_EQ(code({Source::atVertex(25)}), ErrorCode::kOutOfRange);
  EXPECT_EQ(code({Source::atPoint(32, {1, 0, 0})}), ErrorCode::kOutOfRange);
  EXPECT_EQ(code({Source::atPoint(0, {-1, 1, 1})}), ErrorCode::kInvalidInput);
  EXPECT_EQ(code({Source::atPoint(0, {0, 0, 0})}), ErrorCode::kInvalidInput);
  Mesh bad = mesh;
  bad.faces.push_back({0, 0, 1});
  EXPECT_THROW(ExactGeodesics{bad}, Error);
}

TEST(ExactGeodesics, PollCanStopARun) {
  const Mesh mesh = heatgeo::core::icosphere(3);
  const ExactGeodesics exact(mesh);
  int calls = 0;
  ExactOptions options;
  options.poll = [&calls] {
    if (++calls == 2) throw std::runtime_error("stop");
  };
  EXPECT_THROW(exact.distance(std::vector{Source::atVertex(0)}, options), std::runtime_error);
  EXPECT_EQ(calls, 2);
  // The same object answers the next query in full.
  const auto d = exact.distance(std::vector{Source::atVertex(0)});
  EXPECT_EQ(d[0], 0.0);
  EXPECT_GT(exact.bytesHeld(), mesh.numFaces() * 3 * sizeof(double));
}

}  // namespace

namespace {

TEST(ExactGeodesics, LongStripFlatAndFolded) {
  // A strip 40 long and 0.1 wide in triangles of aspect 8, then the same
  // strip folded twice by right angles (a developable surface whose fold
  // vertices have angle sum 2π): distances are those of the flat strip, a
  // convex shape in which every shortest path is straight.
  const Mesh flat = heatgeo::core::grid(50, 1, 40.0, 0.1);  // columns 0.8 apart
  Mesh folded = flat;
  for (auto& p : folded.vertices) {
    const double x = p[0];  // folds at the columns x = 8 and x = 32
    if (x > 8 && x <= 32) p = Vec3{8, p[1], x - 8};
    if (x > 32) p = Vec3{8 - (x - 32), p[1], 24};
  }
  for (const Mesh* mesh : std::vector<const Mesh*>{&flat, &folded}) {
    const ExactGeodesics exact(*mesh);
    for (const std::uint32_t s : {0u, 26u, 77u}) {
      const std::vector<double> d = exact.distance(std::vector{Source::atVertex(s)});
      for (std::size_t i = 0; i < d.size(); ++i) {
        const double want = distance3(flat.vertices[i], flat.vertices[s]);
        EXPECT_LE(std::abs(d[i] - want), kTol * std::max(want, 1.0))
            << (mesh == &flat ? "flat" : "folded") << ", source " << s << ", vertex " << i;
      }
    }
    const std::array<double, 3> w{0.1, 0.6, 0.3};
    const std::vector<double> d = exact.distance(std::vector{Source::atPoint(60, w)});
    expectEuclidean(flat, d, pointOf(flat, 60, w));
  }
}

}  // namespace
