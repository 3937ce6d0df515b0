// Small helpers shared by the core tests.
#pragma once

#include <cmath>
#include <numeric>
#include <vector>

#include "heatgeo/generators.h"
#include "heatgeo/mesh.h"

namespace heatgeo::test {

// A sliver-heavy 10 × 10 grid with a zero-area face (a vertex on an edge)
// and a face with two coincident corners: degenerate input every
// triangulation step must survive.
inline core::Mesh degenerateSliverGrid() {
  core::Mesh mesh = core::addSlivers(core::grid(10, 10), 0.9, 2);
  const auto n = static_cast<std::uint32_t>(mesh.vertices.size());
  mesh.vertices.push_back({0.05, 0.0, 0.0});   // on the edge (0, 1): a zero-area face
  mesh.vertices.push_back(mesh.vertices[12]);  // coincides with vertex 12
  mesh.faces.push_back({0, n, 1});
  mesh.faces.push_back({12, n + 1, 13});
  return mesh;
}

inline double norm(const core::Vec3& a) {
  return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

inline double distance3(const core::Vec3& a, const core::Vec3& b) {
  return norm({a[0] - b[0], a[1] - b[1], a[2] - b[2]});
}

// Great-circle distance on the sphere of `radius` about the origin.
inline double greatCircle(const core::Vec3& p, const core::Vec3& q, double radius) {
  const double c = (p[0] * q[0] + p[1] * q[1] + p[2] * q[2]) / (norm(p) * norm(q));
  return radius * std::acos(std::clamp(c, -1.0, 1.0));
}

struct ErrorStats {
  double mean_relative = 0;  // mean over vertices with truth > cutoff of |d - t| / t
  double max_absolute = 0;
};

// Relative errors are taken only where the true distance exceeds `cutoff`
// (near a source the relative error of any discretization is unbounded).
inline ErrorStats compare(const std::vector<double>& d, const std::vector<double>& truth,
                          double cutoff) {
  ErrorStats s;
  double sum = 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double err = std::abs(d[i] - truth[i]);
    s.max_absolute = std::max(s.max_absolute, err);
    if (truth[i] > cutoff) {
      sum += err / truth[i];
      ++count;
    }
  }
  s.mean_relative = count ? sum / static_cast<double>(count) : 0;
  return s;
}

// The vertex nearest to p.
inline std::uint32_t nearestVertex(const core::Mesh& mesh, const core::Vec3& p) {
  std::uint32_t best = 0;
  double best_d = INFINITY;
  for (std::uint32_t v = 0; v < mesh.vertices.size(); ++v) {
    const double dv = distance3(mesh.vertices[v], p);
    if (dv < best_d) {
      best_d = dv;
      best = v;
    }
  }
  return best;
}

}  // namespace heatgeo::test
