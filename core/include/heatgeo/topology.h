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

// `items` sorted by bucket(item) (an index below `buckets`; for mesh data an
// edge's smaller endpoint), then by `less` within a bucket: a counting sort,
// then std::sort of each bucket's few items. Linear in the mesh, where one
// std::sort of all edge keys had been the largest single cost of a small
// mesh's preparation.
template <class T, class Bucket, class Less>
std::vector<T> bucketSorted(const std::vector<T>& items, std::size_t buckets, Bucket bucket,
                            Less less) {
  std::vector<std::size_t> start(buckets + 1, 0);
  for (const T& x : items) ++start[bucket(x) + 1];
  for (std::size_t b = 0; b < buckets; ++b) start[b + 1] += start[b];
  std::vector<T> out(items.size());
  std::vector<std::size_t> next(start.begin(), start.end() - 1);
  for (const T& x : items) out[next[bucket(x)]++] = x;
  for (std::size_t b = 0; b < buckets; ++b) {
    const auto first = out.begin() + static_cast<std::ptrdiff_t>(start[b]);
    std::sort(first, out.begin() + static_cast<std::ptrdiff_t>(start[b + 1]), less);
  }
  return out;
}

// One key (min << 32 | max) per edge of every face, sorted: an edge shared
// by k faces appears k times.
std::vector<std::uint64_t> sortedEdgeKeys(const std::vector<Triangle>& faces);

// sortedEdgeKeys with each key's halfedge beside it: slot 3f + k for the side
// from corner k to corner k + 1 of face f, ascending within an edge. One sort
// serves prepare's uses of the input's edges (mean length, boundary) and the
// intrinsic triangulation's twins (intrinsic.h); each sort had cost 0.7 ms at
// 11k vertices and 3 ms at 44k, on the way to the flips.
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
