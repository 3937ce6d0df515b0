// Internals of geodesic paths (geodesic_path.h): the topology they walk,
// the trace down the distance field and the straightening of a face strip.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <unordered_set>
#include <vector>

#include "heatgeo/geodesic_path.h"
#include "heatgeo/mesh.h"

namespace heatgeo::core::path {

constexpr std::uint32_t kNone = 0xffffffffu;

inline Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(const Vec3& a) {
  return std::sqrt(dot(a, a));
}

// An end of a path: a point of `face` with weights `bary`, and the vertex it
// sits on (kNone unless a weight is 1).
struct Endpoint {
  std::uint32_t face = 0;
  std::array<double, 3> bary{1, 0, 0};
  std::uint32_t vertex = kNone;
};

struct Topology {
  explicit Topology(const Mesh& m);

  const Mesh& mesh;
  // opposite[f][i]: the face across the edge opposite corner i of f, kNone
  // on a boundary or nonmanifold edge (paths do not cross those).
  std::vector<std::array<std::uint32_t, 3>> opposite;
  std::vector<std::array<double, 3>> corner_angle;  // interior angle at each corner
  std::vector<double> angle_sum;                    // per vertex: sum of its corner angles
  // Per vertex: on a boundary or nonmanifold edge (no closed fan around it).
  std::vector<std::uint8_t> open_fan;
  std::vector<std::uint32_t> vertex_face_start;  // CSR: faces around each vertex
  std::vector<std::uint32_t> vertex_faces;

  int cornerOf(std::uint32_t f, std::uint32_t v) const {
    const Triangle& t = mesh.faces[f];
    return t[0] == v ? 0 : t[1] == v ? 1 : t[2] == v ? 2 : -1;
  }
  std::span<const std::uint32_t> facesAround(std::uint32_t v) const {
    return {vertex_faces.data() + vertex_face_start[v],
            vertex_faces.data() + vertex_face_start[v + 1]};
  }
  Vec3 position(std::uint32_t f, const std::array<double, 3>& b) const;

  // The faces met walking around v from `from` (excluded) to `to`
  // (included), leaving `from` across its edge (v, x) where x is not `keep`;
  // empty when the walk meets an open edge or does not arrive.
  std::vector<std::uint32_t> fanWalk(std::uint32_t v, std::uint32_t from, std::uint32_t keep,
                                     std::uint32_t to) const;
};

// The strip of faces from the target's face to the source's, each sharing
// an edge with the next, traced down `field` (trace.cpp). Falls back to a
// shortest path in the face-adjacency graph where the descent stalls.
// With a `lead` (a chain of mesh edges from a vertex of the target's face,
// or the target vertex) the descent starts at the lead's last vertex, and the
// strip is empty where it stalls.
std::vector<std::uint32_t> traceStrip(const Topology& topo, std::span<const double> field,
                                      const Endpoint& source, const Endpoint& target,
                                      std::span<const std::uint32_t> lead = {});

// Shortest paths along mesh edges from the source (Dijkstra): a second
// guess at a path's route, independent of the heat field's errors.
struct VertexTree {
  std::vector<double> dist;
  std::vector<std::uint32_t> parent;  // kNone at the source's vertices
};
// Stops once every vertex of `needed` is settled (empty: the whole
// component): their distances and chains are final by then, and a request's
// targets usually lie much closer than the far side of the mesh.
VertexTree edgeTree(const Topology& topo, const Endpoint& source,
                    std::span<const std::uint32_t> needed = {});
// The strip along the tree's chain from the target to the source (target's
// face first); empty when the chain cannot be followed.
std::vector<std::uint32_t> treeStrip(const Topology& topo, const VertexTree& tree,
                                     const Endpoint& source, const Endpoint& target);

// The locally shortest path from source to target through `strip` (source's
// face first), rerouting the strip around vertices it wrongly wraps
// (strip.cpp).
// `strip` is left as the path's final strip.
GeodesicPath straighten(const Topology& topo, std::vector<std::uint32_t>& strip,
                        const Endpoint& source, const Endpoint& target);

// The path traced and straightened on exact distances (exact_geodesics.h)
// over the corridor of `strips` (each from source to target) grown by
// tuning::kPathCorridorRings rings of faces (corridor.cpp); its points on
// input faces. nullopt when the strips are empty or the trace stalls.
std::optional<GeodesicPath> corridorPath(const Topology& topo,
                                         std::span<const std::vector<std::uint32_t>> strips,
                                         const Endpoint& source, const Endpoint& target);

}  // namespace heatgeo::core::path
