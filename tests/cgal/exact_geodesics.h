// Reference distances from CGAL, for the accuracy tests and the benchmark.
//
// Nothing from CGAL appears in this header: only exact_geodesics.cpp includes
// CGAL (it is heavy to compile, and GPL: it stays in tests/ and bench/).
// Every class builds a CGAL::Surface_mesh<Epick::Point_3> from the same
// arrays as the heatgeo::core::Mesh, vertex i to vertex i, face f to face f,
// so distances come back in the heatgeo mesh's vertex order.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "heatgeo/heat_solver.h"
#include "heatgeo/mesh.h"

namespace heatgeo::cgal_oracle {

// Exact polyhedral geodesic distance (CGAL::Surface_mesh_shortest_path, the
// Chen-Han / Xin-Wang window propagation of Mitchell-Mount-Papadimitriou).
// Precondition: the faces form a manifold CGAL::Surface_mesh (every add_face
// succeeds); the constructor throws std::runtime_error naming the face
// otherwise. Slow on large meshes: O(n^2) worst case in time and memory.
class ExactGeodesics {
 public:
  explicit ExactGeodesics(const core::Mesh& mesh);
  ~ExactGeodesics();
  ExactGeodesics(const ExactGeodesics&) = delete;
  ExactGeodesics& operator=(const ExactGeodesics&) = delete;

  // Distance from the nearest source to every vertex; +infinity where no
  // source is reachable (another component). Point sources use the heatgeo
  // convention: barycentric weights in the order of the face's vertices in
  // the heatgeo mesh (they are permuted to CGAL's halfedge order here).
  std::vector<double> distances(std::span<const core::Source> sources);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// CGAL's Heat_method_3 (Crane et al., the implementation by Vaz, Crane and
// Fabri), in either mode. Both modes choose t themselves: t = h^2 with h the
// mean edge length (each undirected edge counted once), computed in the
// constructor; CGAL offers no way to set it (m_time_step is private and set
// in build()), so heatgeo is matched to it, not the other way round. In the
// intrinsic Delaunay mode h is the mean length of the flipped intrinsic edges.
// Precondition (Direct): no degenerate faces, no unreferenced vertices (CGAL
// would fail to factor M + tL); multi-component meshes give NaN off the
// source's component (CGAL normalizes a zero gradient).
class CgalHeatMethod {
 public:
  enum class Mode { kDirect, kIntrinsicDelaunay };

  // Builds CGAL's operators and factors both systems, as CGAL's constructor
  // does; the time this takes is CGAL's "prepare".
  CgalHeatMethod(const core::Mesh& mesh, Mode mode);
  ~CgalHeatMethod();
  CgalHeatMethod(const CgalHeatMethod&) = delete;
  CgalHeatMethod& operator=(const CgalHeatMethod&) = delete;

  // Heat-method distance from the vertex set (CGAL: clear_sources,
  // add_sources, estimate_geodesic_distances). With several sources CGAL
  // takes min_s |phi - phi(s)|, which is only approximately a distance.
  std::vector<double> distances(std::span<const std::uint32_t> sources);

  // The t CGAL computed (CGAL's formula, reproduced: the member is private).
  double timeStep() const;
  Mode mode() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// CGAL Heat_method_3's time step for the Direct mode, h^2 with h the mean
// length of the mesh's undirected edges (Surface_mesh_geodesic_distances_3::
// build(): (sum of edge lengths / num_edges)^2). Needs no CGAL.
double cgalDirectTimeStep(const core::Mesh& mesh);

struct ErrorStats {
  double mean_relative = 0;  // mean of |a - e| / e over compared vertices
  double max_relative = 0;
  double l1_relative = 0;    // sum |a - e| / sum e: not dominated by vertices near a source
  double max_abs = 0;
  std::size_t compared = 0;    // finite e > 0
  std::size_t mismatched_infinite = 0;  // one side +inf (or NaN) and not the other
  std::size_t nan = 0;         // NaN in `approx`
};

// Compares an approximation with exact distances over the vertices where the
// exact distance is finite and positive (sources and unreachable vertices are
// left out of the means; infinite and NaN disagreements are counted apart).
ErrorStats compareDistances(std::span<const double> approx, std::span<const double> exact);

}  // namespace heatgeo::cgal_oracle
