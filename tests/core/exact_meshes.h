// Polyhedra with known geometry for the exact-geodesics tests: the surface
// of a union of unit voxels (a cube, an L-shaped prism with saddle vertices
// along its reflex edge), consistently oriented, outward normals.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <set>
#include <vector>

#include "heatgeo/mesh.h"

namespace heatgeo::test {

using Cell = std::array<int, 3>;

// Every face of a cell whose neighbour across it is not in `cells`, as two
// triangles; corners at integer coordinates times `scale`.
inline core::Mesh voxelSurface(const std::set<Cell>& cells, double scale = 1.0) {
  core::Mesh mesh;
  std::map<Cell, std::uint32_t> index;
  auto vertex = [&](const Cell& p) {
    auto [it, added] = index.emplace(p, static_cast<std::uint32_t>(mesh.vertices.size()));
    if (added) mesh.vertices.push_back({p[0] * scale, p[1] * scale, p[2] * scale});
    return it->second;
  };
  for (const Cell& c : cells) {
    for (int a = 0; a < 3; ++a) {
      for (int s : {1, -1}) {
        Cell n = c;
        n[a] += s;
        if (cells.count(n)) continue;
        const int b = (a + 1) % 3, d = (a + 2) % 3;
        Cell base = c;
        if (s > 0) base[a] += 1;
        Cell p1 = base, p2 = base, p3 = base;
        p1[b] += 1;
        p2[b] += 1;
        p2[d] += 1;
        p3[d] += 1;
        std::array<std::uint32_t, 4> q{vertex(base), vertex(p1), vertex(p2), vertex(p3)};
        if (s < 0) std::swap(q[1], q[3]);
        mesh.faces.push_back({q[0], q[1], q[2]});
        mesh.faces.push_back({q[0], q[2], q[3]});
      }
    }
  }
  return mesh;
}

inline core::Mesh unitCube() { return voxelSurface({{0, 0, 0}}); }

// Three cells in an L: the edge x = y = 1 from z = 0 to z = 1 is reflex, and
// its two ends are saddles (angle sum 5π/2).
inline core::Mesh lPrism() { return voxelSurface({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}); }

// The index of the vertex at `p`; -1 if none.
inline int findVertex(const core::Mesh& mesh, const core::Vec3& p) {
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& v = mesh.vertices[i];
    if (std::abs(v[0] - p[0]) + std::abs(v[1] - p[1]) + std::abs(v[2] - p[2]) < 1e-12) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

// `count` open cones, far apart, each an apex over kConeSides rim vertices
// on a unit circle (more faces than tuning::kExactComponentFaces, so the
// heat method answers them), of heights 8 to 12: cone k's apex is vertex
// kConeVertices * k, its rim vertices the next kConeSides. Their points
// are sharp (a total angle of 45° or less), and the heat method misses
// their distances by far more than the accuracy check's bounds, while
// each unfolds to a convex fan, where geodesics are straight
// (coneDistance).
constexpr std::uint32_t kConeSides = 72, kConeVertices = kConeSides + 1;
inline double coneHeight(std::uint32_t k, std::uint32_t count) {
  return 8.0 + 4.0 * k / count;
}
inline core::Mesh sharpCones(std::uint32_t count) {
  core::Mesh mesh;
  const double pi = 3.14159265358979323846;
  for (std::uint32_t k = 0; k < count; ++k) {
    const std::uint32_t apex = kConeVertices * k;
    const double x = 5.0 * k;
    mesh.vertices.push_back({x, 0, coneHeight(k, count)});
    for (std::uint32_t i = 0; i < kConeSides; ++i) {
      const double a = 2 * pi * i / kConeSides;
      mesh.vertices.push_back({x + std::cos(a), std::sin(a), 0});
      mesh.faces.push_back({apex, apex + 1 + i, apex + 1 + (i + 1) % kConeSides});
    }
  }
  return mesh;
}
// The geodesic distance on cone k between rim vertices i and j (0 to
// kConeSides - 1): the chord between them in the unfolded fan, whose
// triangles each have apex angle 2 asin(side / 2L), L the slant height.
inline double coneDistance(std::uint32_t k, std::uint32_t count, std::uint32_t i,
                           std::uint32_t j) {
  const double pi = 3.14159265358979323846;
  const double h = coneHeight(k, count), slant = std::sqrt(h * h + 1);
  const double side = 2 * std::sin(pi / kConeSides);
  const double beta = 2 * std::asin(side / (2 * slant));
  const std::uint32_t m = std::min(i > j ? i - j : j - i, kConeSides - (i > j ? i - j : j - i));
  return 2 * slant * std::sin(m * beta / 2);
}

}  // namespace heatgeo::test
