// The tufted cover of a triangle mesh and its Laplacian: a cotan Laplacian
// for any triangle soup (nonmanifold edges and vertices, inconsistently
// oriented or duplicated faces), after Sharp & Crane, "A Laplacian for
// Nonmanifold Triangle Meshes", SGP 2020, Sec. 4. Every face is doubled into
// a front and a back copy; around each edge the copies are glued in the
// cyclic order of the edge's faces about it, which gives an edge-manifold,
// oriented, closed cover whose vertices are the input's. Its intrinsic
// Delaunay triangulation (intrinsic.h) has nonnegative cotan weights, and
// its Laplacian and mass, halved for the doubling, live on the input's
// vertices. On a manifold, consistently oriented mesh without boundary the
// cover is two copies of the mesh, so the halved operators are those of the
// mesh's intrinsic Delaunay triangulation.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "heatgeo/intrinsic.h"
#include "heatgeo/mesh.h"
#include "heatgeo/operators.h"
#include "heatgeo/topology.h"

namespace heatgeo::core {

struct TuftedCover {
  // Face f of the input becomes faces 2f (its front, the same corners) and
  // 2f + 1 (its back, corners 0, 2, 1).
  std::vector<Triangle> faces;
  EdgeLengths lengths;
  // twins[3g + k]: the cover halfedge glued to side k (corner k → k + 1) of
  // cover face g. Every side is glued (the cover has no boundary); a
  // boundary edge of the input glues a face's front to its back.
  std::vector<std::int64_t> twins;
};

// The cover from the input's positions (which fix the cyclic order of the
// faces about each edge) and its lengths (edgeLengths(mesh), mollified).
// Precondition: validateMesh(mesh). `sorted`: sortedHalfedges(mesh.faces),
// if the caller has it.
TuftedCover tuftedCover(const Mesh& mesh, const EdgeLengths& lengths,
                        const SortedHalfedges* sorted = nullptr);

// tuftedCover, then intrinsic Delaunay flips on it (intrinsicDelaunayGlued,
// loops as `allow_loops` says): 2F faces over the input's vertices; with
// `refine`, refined (intrinsicDelaunayGlued), inserted vertices after them.
IntrinsicTriangulation tuftedDelaunay(const Mesh& mesh, const EdgeLengths& lengths,
                                      const SortedHalfedges* sorted = nullptr,
                                      bool allow_loops = false,
                                      const RefineOptions* refine = nullptr);

struct TuftedOperators {
  SparseMatrix laplacian;  // PSD, L·1 = 0, as cotanLaplacian (operators.h)
  Eigen::VectorXd mass;    // lumped; sums to the input's total face area
  std::size_t flips = 0;
};

// The tufted Laplacian and lumped mass of `mesh` on its vertices: those of
// tuftedDelaunay, divided by 2 for the doubled faces (Sec. 4.4).
TuftedOperators tuftedLaplacian(const Mesh& mesh);

// Whether the mesh needs the tufted cover: an edge with three or more faces,
// or an edge whose two faces run it the same way (inconsistently oriented).
// From sortedHalfedges(mesh.faces).
bool needsTufted(const Mesh& mesh, const SortedHalfedges& sorted);

}  // namespace heatgeo::core
