// Exact distances on a mesh's tiny components: a component of at most
// tuning::kExactComponentFaces faces has too few faces for the heat
// method's normalized gradient to follow distances (one triangle alone gets
// about 0.7 of its sides; b9_mesh's lone triangles got 0), while window
// propagation on it costs microseconds. HeatSolver's batches and tables
// overwrite those components' values with exact ones. Components with an
// edge of three or more faces, or that the exact method refuses, are left
// to the heat method.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "heatgeo/exact_geodesics.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/mesh.h"

namespace heatgeo::core::heat {

class TinyComponents {
 public:
  // nullptr when `mesh` has no tiny component (or no faces).
  static std::unique_ptr<TinyComponents> find(const Mesh& mesh);

  // Each set's field, exact on the tiny components its sources are on
  // (positions already resolved to surface points).
  void patchFields(const Mesh& mesh, std::span<const std::vector<Source>> sets,
                   std::span<std::vector<double>> fields) const;
  // The same for a row-major table at `targets` (vertices or surface points).
  void patchTable(const Mesh& mesh, std::span<const std::vector<Source>> sets,
                  std::span<const Source> targets, double* table) const;

  // Whether vertex v is on one of these components (answered exactly).
  bool contains(std::uint32_t v) const { return part_of_[v] >= 0; }
  std::size_t bytesHeld() const;

 private:
  // A group of whole tiny components under one exact solver (up to
  // tuning::kExactGroupFaces faces). Its components are disjoint, so a
  // source reaches only its own, and the others' infinities are what the
  // heat method gives them too.
  struct Part {
    std::vector<std::uint32_t> vertices;  // local index -> the mesh's vertex
    std::unique_ptr<ExactGeodesics> exact;
  };
  // Per set, the exact field of every group its sources touch (group, field).
  std::vector<std::pair<std::int32_t, std::vector<double>>> fieldsOf(
      const Mesh& mesh, const std::vector<Source>& set) const;

  std::vector<Part> parts_;
  std::vector<std::int32_t> part_of_;    // per vertex: its group, or -1
  std::vector<std::uint32_t> local_of_;  // per vertex of a group: its index there
  std::vector<std::uint32_t> local_face_;  // per face of a group: its index there
};

}  // namespace heatgeo::core::heat
