#include <gtest/gtest.h>

#include "heatgeo/generators.h"
#include "heatgeo/topology.h"
#include "test_support.h"

namespace heatgeo::core {
namespace {

TEST(Generators, IcosphereCountsAndRadius) {
  for (int level = 0; level <= 4; ++level) {
    const Mesh m = icosphere(level, 3.0);
    const std::size_t expect = 10 * (std::size_t{1} << (2 * level)) + 2;
    EXPECT_EQ(m.numVertices(), expect);
    EXPECT_EQ(m.numFaces(), 20 * (std::size_t{1} << (2 * level)));
    for (const Vec3& v : m.vertices) EXPECT_NEAR(test::norm(v), 3.0, 1e-12);
    EXPECT_NO_THROW(validateMesh(m));
  }
}

TEST(Generators, AllValid) {
  for (const Mesh& m : {grid(5, 3), irregularSquare(8), cylinder(12, 5), disk(4), torus(10, 6),
                        addSlivers(icosphere(2), 0.5)}) {
    EXPECT_NO_THROW(validateMesh(m));
  }
}

TEST(Generators, SubdivisionEulerCharacteristic) {
  const Mesh m = subdivide(torus(9, 5));
  // V - E + F = 0 on a torus; E = 3F/2 on a closed triangle mesh.
  const auto v = static_cast<long>(m.numVertices()), f = static_cast<long>(m.numFaces());
  EXPECT_EQ(v - 3 * f / 2 + f, 0);
  EXPECT_EQ(analyzeTopology(m).nonmanifold_edges, 0u);
}

TEST(Generators, DiskIsAManifoldDisk) {
  const Mesh m = disk(7);
  const TopologyReport rep = analyzeTopology(m);
  EXPECT_EQ(rep.boundary_loops, 1u);
  EXPECT_EQ(rep.nonmanifold_edges, 0u);
  EXPECT_EQ(rep.nonmanifold_vertices, 0u);
  // Euler characteristic of a disk: V - E + F = 1.
  const auto v = static_cast<long>(m.numVertices()), f = static_cast<long>(m.numFaces());
  const long e = (3 * f + static_cast<long>(rep.boundary_edges)) / 2;
  EXPECT_EQ(v - e + f, 1);
}

}  // namespace
}  // namespace heatgeo::core
