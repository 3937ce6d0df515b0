#include <gtest/gtest.h>

#include "heatgeo/generators.h"
#include "heatgeo/topology.h"

namespace heatgeo::core {
namespace {

TEST(Topology, ClosedSurfaces) {
  for (const Mesh& mesh : {icosphere(2), torus(12, 8)}) {
    const TopologyReport rep = analyzeTopology(mesh);
    EXPECT_EQ(rep.components, 1u);
    EXPECT_EQ(rep.boundary_edges, 0u);
    EXPECT_EQ(rep.boundary_loops, 0u);
    EXPECT_EQ(rep.nonmanifold_edges, 0u);
    EXPECT_EQ(rep.nonmanifold_vertices, 0u);
    EXPECT_EQ(rep.duplicate_faces, 0u);
  }
}

TEST(Topology, BoundaryLoops) {
  EXPECT_EQ(analyzeTopology(disk(5)).boundary_loops, 1u);
  EXPECT_EQ(analyzeTopology(disk(5)).boundary_edges, 30u);  // 6·rings edges on the rim
  EXPECT_EQ(analyzeTopology(cylinder(10, 4)).boundary_loops, 2u);
  EXPECT_EQ(analyzeTopology(grid(3, 2)).boundary_edges, 10u);
}

TEST(Topology, ComponentsAndUnreferencedVertices) {
  Mesh mesh = concatenate(icosphere(1), concatenate(disk(3), torus(8, 5)));
  mesh.vertices.push_back({9, 9, 9});
  const TopologyReport rep = analyzeTopology(mesh);
  EXPECT_EQ(rep.components, 4u);  // three surfaces and the lone vertex
  EXPECT_EQ(rep.unreferenced_vertices, 1u);
  const Components comps = connectedComponents(mesh.numVertices(), mesh.faces);
  EXPECT_EQ(comps.count, 4u);
  EXPECT_EQ(comps.label[0], 0u);
  EXPECT_NE(comps.label.back(), comps.label[0]);
}

TEST(Topology, NonmanifoldEdgeAndVertex) {
  Mesh fin;  // three faces on one edge
  fin.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  fin.faces = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  EXPECT_EQ(analyzeTopology(fin).nonmanifold_edges, 1u);

  Mesh bowtie;  // two triangles sharing only vertex 0
  bowtie.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}};
  bowtie.faces = {{0, 1, 2}, {0, 3, 4}};
  const TopologyReport rep = analyzeTopology(bowtie);
  EXPECT_EQ(rep.nonmanifold_vertices, 1u);
  EXPECT_EQ(rep.nonmanifold_edges, 0u);
}

TEST(Topology, DuplicateFacesInAnyOrder) {
  Mesh mesh = grid(1, 1);
  mesh.faces.push_back({mesh.faces[0][2], mesh.faces[0][1], mesh.faces[0][0]});
  EXPECT_EQ(analyzeTopology(mesh).duplicate_faces, 1u);
}

}  // namespace
}  // namespace heatgeo::core
