#include "heatgeo/topology.h"

#include <algorithm>
#include <functional>
#include <numeric>
#include <utility>

namespace heatgeo::core {
namespace {

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];  // path halving
      x = parent_[x];
    }
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::uint32_t> parent_;
};

struct EdgeRecord {
  std::uint32_t a, b;  // a < b
  std::uint32_t face;
  bool operator<(const EdgeRecord& o) const {
    return a != o.a ? a < o.a : (b != o.b ? b < o.b : face < o.face);
  }
};

}  // namespace

std::vector<std::uint64_t> sortedEdgeKeys(const std::vector<Triangle>& faces) {
  std::uint32_t n = 0;
  std::vector<std::uint64_t> keys;
  keys.reserve(faces.size() * 3);
  for (const Triangle& t : faces) {
    for (int k = 0; k < 3; ++k) {
      std::uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a > b) std::swap(a, b);
      keys.push_back((std::uint64_t{a} << 32) | b);
      n = std::max(n, b + 1);
    }
  }
  return keySorted(keys, n, [](std::uint64_t key) { return key; });
}

SortedHalfedges sortedHalfedges(const std::vector<Triangle>& faces) {
  // Side i (slot i = 3f + k) gets key i; the two counting-sort passes of
  // keySorted then order the slots themselves (stable: ascending within an
  // edge), so that no (key, slot) records are copied around: 16 bytes a side
  // less in each of the three arrays.
  std::uint32_t n = 0;
  std::vector<std::uint64_t> keys(faces.size() * 3);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Triangle& t = faces[f];
    for (int k = 0; k < 3; ++k) {
      std::uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a > b) std::swap(a, b);
      keys[3 * f + static_cast<std::size_t>(k)] = (std::uint64_t{a} << 32) | b;
      n = std::max(n, b + 1);
    }
  }
  std::vector<std::uint32_t> slots(keys.size());
  std::iota(slots.begin(), slots.end(), 0u);
  SortedHalfedges out;
  out.slots = keySorted(slots, n, [&keys](std::uint32_t slot) { return keys[slot]; });
  out.keys.resize(keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) out.keys[i] = keys[out.slots[i]];
  return out;
}

Components connectedComponents(std::size_t num_vertices, const std::vector<Triangle>& faces) {
  UnionFind uf(num_vertices);
  for (const Triangle& t : faces) {
    uf.unite(t[0], t[1]);
    uf.unite(t[1], t[2]);
  }
  Components out;
  out.label.assign(num_vertices, 0);
  std::vector<std::uint32_t> root_label(num_vertices, UINT32_MAX);
  for (std::uint32_t v = 0; v < num_vertices; ++v) {
    const std::uint32_t r = uf.find(v);
    if (root_label[r] == UINT32_MAX) root_label[r] = out.count++;
    out.label[v] = root_label[r];
  }
  return out;
}

TopologyReport analyzeTopology(const Mesh& mesh) {
  TopologyReport rep;
  const std::size_t n = mesh.vertices.size();
  rep.components = connectedComponents(n, mesh.faces).count;

  std::vector<std::uint32_t> degree(n, 0);
  for (const Triangle& t : mesh.faces) {
    for (std::uint32_t v : t) ++degree[v];
  }
  rep.unreferenced_vertices =
      static_cast<std::size_t>(std::count(degree.begin(), degree.end(), 0u));

  // Duplicate faces: the same vertex set, in any order or orientation.
  {
    std::vector<Triangle> sorted(mesh.faces);
    for (Triangle& t : sorted) std::sort(t.begin(), t.end());
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t i = 1; i < sorted.size(); ++i) {
      if (sorted[i] == sorted[i - 1]) ++rep.duplicate_faces;
    }
  }

  // Edge incidence: one record per (edge, face).
  std::vector<EdgeRecord> edges;
  edges.reserve(mesh.faces.size() * 3);
  for (std::uint32_t f = 0; f < mesh.faces.size(); ++f) {
    const Triangle& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k];
      const std::uint32_t b = t[(k + 1) % 3];
      edges.push_back({std::min(a, b), std::max(a, b), f});
    }
  }
  std::sort(edges.begin(), edges.end());
  UnionFind boundary_uf(n);
  std::vector<char> on_boundary(n, 0);
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].a == edges[i].a && edges[j].b == edges[i].b) ++j;
    const std::size_t count = j - i;
    if (count == 1) {
      ++rep.boundary_edges;
      boundary_uf.unite(edges[i].a, edges[i].b);
      on_boundary[edges[i].a] = on_boundary[edges[i].b] = 1;
    } else if (count >= 3) {
      ++rep.nonmanifold_edges;
    }
    i = j;
  }
  // Boundary loops are counted as connected chains of boundary edges; a
  // pinched boundary (two loops through one vertex) counts as one.
  for (std::uint32_t v = 0; v < n; ++v) {
    if (on_boundary[v] && boundary_uf.find(v) == v) ++rep.boundary_loops;
  }

  // Nonmanifold vertices: the faces around a vertex, joined when they share an
  // edge through it, must form a single fan.
  std::vector<std::uint32_t> offset(n + 1, 0);
  for (std::size_t v = 0; v < n; ++v) offset[v + 1] = offset[v] + degree[v];
  std::vector<std::uint32_t> fill(offset.begin(), offset.end() - 1);
  std::vector<std::uint32_t> incident(offset[n]);
  for (std::uint32_t f = 0; f < mesh.faces.size(); ++f) {
    for (std::uint32_t v : mesh.faces[f]) incident[fill[v]++] = f;
  }
  std::vector<std::pair<std::uint32_t, std::uint32_t>> spokes;  // (other vertex, local face)
  std::vector<std::uint32_t> local_parent;
  for (std::uint32_t v = 0; v < n; ++v) {
    const std::uint32_t deg = degree[v];
    if (deg < 2) continue;
    spokes.clear();
    local_parent.resize(deg);
    std::iota(local_parent.begin(), local_parent.end(), 0u);
    for (std::uint32_t k = 0; k < deg; ++k) {
      const Triangle& t = mesh.faces[incident[offset[v] + k]];
      for (std::uint32_t w : t) {
        if (w != v) spokes.emplace_back(w, k);
      }
    }
    std::sort(spokes.begin(), spokes.end());
    auto find = [&](std::uint32_t x) {
      while (local_parent[x] != x) x = local_parent[x] = local_parent[local_parent[x]];
      return x;
    };
    for (std::size_t i = 1; i < spokes.size(); ++i) {
      if (spokes[i].first == spokes[i - 1].first) {
        const std::uint32_t a = find(spokes[i].second);
        const std::uint32_t b = find(spokes[i - 1].second);
        if (a != b) local_parent[std::max(a, b)] = std::min(a, b);
      }
    }
    std::uint32_t fans = 0;
    for (std::uint32_t k = 0; k < deg; ++k) {
      if (find(k) == k) ++fans;
    }
    if (fans > 1) ++rep.nonmanifold_vertices;
  }
  return rep;
}

}  // namespace heatgeo::core
