#include <gtest/gtest.h>

#include <random>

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

TEST(Topology, SortedHalfedgesListEverySideOnceByEdge) {
  // A nonmanifold fin on a disk: one edge with three sides, boundary edges
  // with one, interior edges with two.
  Mesh mesh = disk(3);
  mesh.vertices.push_back({0, 0, 1});
  mesh.faces.push_back(
      {mesh.faces[0][0], mesh.faces[0][1], static_cast<std::uint32_t>(mesh.vertices.size() - 1)});
  const SortedHalfedges sorted = sortedHalfedges(mesh.faces);
  ASSERT_EQ(sorted.keys.size(), 3 * mesh.faces.size());
  ASSERT_EQ(sorted.slots.size(), sorted.keys.size());
  EXPECT_EQ(sorted.keys, sortedEdgeKeys(mesh.faces));
  std::vector<char> seen(sorted.slots.size(), 0);
  for (std::size_t i = 0; i < sorted.keys.size(); ++i) {
    const std::uint32_t slot = sorted.slots[i];
    ASSERT_LT(slot, seen.size());
    EXPECT_FALSE(seen[slot]) << "slot " << slot << " listed twice";
    seen[slot] = 1;
    // The key is the side's own: corners k and k + 1 of its face.
    const Triangle& t = mesh.faces[slot / 3];
    const std::uint32_t a = t[slot % 3], b = t[(slot % 3 + 1) % 3];
    EXPECT_EQ(sorted.keys[i], (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b));
    if (i > 0 && sorted.keys[i] == sorted.keys[i - 1]) {
      EXPECT_LT(sorted.slots[i - 1], slot);  // ascending within an edge
    }
  }
}

// keySorted against std::stable_sort by the key: random keys with both
// halves below the bound, many repeated, each item tagged with its input
// position so that the order among equal keys is checked too.
TEST(Topology, KeySortedIsAStableSortByKey) {
  struct Item {
    std::uint64_t key;
    std::size_t position;
  };
  std::mt19937 rng(3);
  const std::uint32_t bound = 50;
  std::vector<Item> items;
  for (std::size_t i = 0; i < 5000; ++i) {
    const std::uint64_t a = rng() % bound, b = rng() % bound;
    items.push_back({(a << 32) | b, i});
  }
  std::vector<Item> expected = items;
  std::stable_sort(expected.begin(), expected.end(),
                   [](const Item& x, const Item& y) { return x.key < y.key; });
  const std::vector<Item> sorted = keySorted(items, bound, [](const Item& x) { return x.key; });
  ASSERT_EQ(sorted.size(), expected.size());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    EXPECT_EQ(sorted[i].key, expected[i].key);
    EXPECT_EQ(sorted[i].position, expected[i].position);
  }
  EXPECT_TRUE(keySorted(std::vector<Item>{}, 0, [](const Item& x) { return x.key; }).empty());
}

}  // namespace
}  // namespace heatgeo::core
