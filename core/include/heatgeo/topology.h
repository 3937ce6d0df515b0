// Combinatorial facts about a mesh: connected components, boundary loops,
// nonmanifold edges and vertices. Pure functions of the face list.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "heatgeo/mesh.h"

namespace heatgeo::core {

struct Components {
  // label[v] in [0, count); a vertex referenced by no face is its own component.
  std::vector<std::uint32_t> label;
  std::uint32_t count = 0;
};

// Components of the vertex graph induced by `faces` (vertices sharing a face
// are connected). Union-find, O(F α(V)).
Components connectedComponents(std::size_t num_vertices, const std::vector<Triangle>& faces);

// `items` sorted by key(item), a 64-bit key whose halves (for mesh data an
// edge's endpoints, smaller one high) are both below `bound`; stable: items
// with equal keys keep their order. Two counting-sort passes (by the low
// half, then by the high half), linear in the mesh: a comparison sort of all
// edge keys is the largest single cost of a small mesh's preparation
// (docs/performance-solver.md).
template <class T, class Key>
std::vector<T> keySorted(const std::vector<T>& items, std::size_t bound, Key key) {
  std::vector<std::size_t> start(bound + 1);
  auto pass = [&](const std::vector<T>& in, std::vector<T>& out, unsigned shift) {
    auto digit = [&](const T& x) {
      return static_cast<std::size_t>((key(x) >> shift) & 0xffffffffu);
    };
    std::fill(start.begin(), start.end(), 0);
    for (const T& x : in) ++start[digit(x) + 1];
    for (std::size_t d = 0; d < bound; ++d) start[d + 1] += start[d];
    for (const T& x : in) out[start[digit(x)]++] = x;
  };
  std::vector<T> by_low(items.size()), out(items.size());
  pass(items, by_low, 0);
  pass(by_low, out, 32);
  return out;
}

// One key (min << 32 | max) per edge of every face, sorted: an edge shared
// by k faces appears k times.
std::vector<std::uint64_t> sortedEdgeKeys(const std::vector<Triangle>& faces);

// sortedEdgeKeys with each key's halfedge beside it: slot 3f + k for the side
// from corner k to corner k + 1 of face f, ascending within an edge. One sort
// serves prepare's uses of the input's edges (mean length, boundary) and the
// intrinsic triangulation's twins (intrinsic.h), rather than a sort for each.
struct SortedHalfedges {
  std::vector<std::uint64_t> keys;
  std::vector<std::uint32_t> slots;
};
SortedHalfedges sortedHalfedges(const std::vector<Triangle>& faces);

struct TopologyReport {
  std::size_t components = 0;  // over all vertices, unreferenced ones included
  std::size_t unreferenced_vertices = 0;
  std::size_t boundary_edges = 0;        // edges with exactly one incident face
  std::size_t boundary_loops = 0;        // closed chains of boundary edges
  std::size_t nonmanifold_edges = 0;     // edges with three or more incident faces
  std::size_t nonmanifold_vertices = 0;  // vertices whose face fan is not one disk or half-disk
  std::size_t duplicate_faces = 0;       // faces with the same vertex set as an earlier one
};

TopologyReport analyzeTopology(const Mesh& mesh);

}  // namespace heatgeo::core
