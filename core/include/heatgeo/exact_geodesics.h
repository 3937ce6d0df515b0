// Exact polyhedral geodesic distance by window propagation: the Chen-Han
// algorithm (Chen & Han, "Shortest Paths on a Polyhedron", SoCG 1990) with
// the improvements of Xin & Wang ("Improving Chen and Han's Algorithm on the
// Discrete Geodesic Problem", ACM TOG 2009): windows are processed in the
// order of their least distance from a priority queue, and a window is
// dropped when a vertex of the triangles on either side of its edge already
// reaches every point of it by a shorter path. Saddle vertices (angle sum of
// 2π or more) and boundary vertices become pseudo-sources. Distances are
// those of the straight lines in the unfolded triangle strips: exact up to
// floating-point round-off (docs/algorithm.md#exact-geodesics-method-exact).
//
// A prepared ExactGeodesics is immutable: distance() is const and safe to
// call from many threads at once (each call has its own queue; one thread
// a call).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "heatgeo/heat_solver.h"
#include "heatgeo/mesh.h"

namespace heatgeo::core {

struct ExactOptions {
  // Called every tuning::kExactPollEvents window events (and once at the
  // start); an exception it throws ends the run and leaves distance() as it
  // is, with every buffer freed. The server bounds time per request so.
  std::function<void()> poll;
};

struct ExactStats {
  std::size_t windows_created = 0;     // windows pushed on the queue (after pruning)
  std::size_t windows_propagated = 0;  // windows taken from the queue and propagated
  std::size_t windows_pruned = 0;      // windows dropped by the vertex tests
  std::size_t pseudo_sources = 0;      // vertices that emitted windows (sources included)
  std::size_t peak_queue = 0;          // most windows on the queue at once
  std::size_t peak_bytes = 0;          // the queue, edge records and distances at that point
  double total_ms = 0;
};

class ExactGeodesics {
 public:
  // Precomputes topology, edge lengths, the triangles' planar layouts and
  // which vertices are pseudo-sources. Throws Error(kInvalidMesh) when the
  // mesh fails validateMesh. An edge with more than two faces is treated as
  // a boundary of each; windows never cross a degenerate (zero-area) face,
  // whose vertices are pseudo-sources instead. O(F) time and memory.
  explicit ExactGeodesics(const Mesh& mesh);
  ~ExactGeodesics();
  ExactGeodesics(const ExactGeodesics&) = delete;
  ExactGeodesics& operator=(const ExactGeodesics&) = delete;

  // Exact geodesic distance from the nearest of `sources` (vertices and
  // surface points, as HeatSolver::distance takes them) to every vertex;
  // +infinity where no source is reachable. Never NaN. Throws
  // Error(kOutOfRange) for an index outside the mesh and
  // Error(kInvalidInput) for an empty set or bad barycentric weights, as
  // HeatSolver::checkSources does. Time O(W log W) for W windows: about
  // O(n^1.5) on typical meshes, O(n^2) in the worst case.
  std::vector<double> distance(std::span<const Source> sources, const ExactOptions& options = {},
                               ExactStats* stats = nullptr) const;

  void checkSources(std::span<const Source> sources) const;

  std::size_t numVertices() const;
  std::size_t numFaces() const;
  // Bytes of the precomputed arrays (a query's own memory is in ExactStats).
  std::size_t bytesHeld() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace heatgeo::core
