// The halfedge arrays under intrinsic.cpp's flips and refinement, shared
// with the tufted cover's flips (core/src/tufted/): internal to the core.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "heatgeo/intrinsic.h"
#include "heatgeo/mesh.h"
#include "heatgeo/operators.h"

namespace heatgeo::core::detail {

// Twin of a halfedge without a flippable partner.
constexpr std::int64_t kBoundary = -1;  // on an edge of exactly one face: may be split
constexpr std::int64_t kBlocked = -2;   // nonmanifold or inconsistently oriented: left alone

// Halfedges of face f occupy slots 3f, 3f+1, 3f+2 in cyclic order; slot
// 3f+k runs from corner k to corner k+1 of the face.
struct Halfedges {
  std::vector<std::uint32_t> tail;
  std::vector<std::int64_t> twin;  // kBoundary, kBlocked, or the opposite halfedge
  std::vector<double> length;
  // While refining: per vertex, the slot of a boundary halfedge leaving it
  // (-1 if none), kept up to date by put().
  std::vector<std::int64_t> boundary_out;

  static std::size_t next(std::size_t h) { return h - h % 3 + (h % 3 + 1) % 3; }
  std::uint32_t head(std::size_t h) const { return tail[next(h)]; }
  std::size_t numFaces() const { return tail.size() / 3; }
};
// The faces' halfedges, none glued yet (every twin kBlocked).
Halfedges unglued(const std::vector<Triangle>& faces, const EdgeLengths& lengths);

// Flips every glued edge of `he` until Delaunay (or the flip budget of
// intrinsicDelaunay runs out); adds the flips made to `flips`. A flip whose
// new edge would be a loop (both faces' apexes one vertex) is refused unless
// `allow_loops`: then faces may repeat a vertex.
void flipAll(Halfedges& he, std::size_t& flips, bool allow_loops = false);

// Intrinsic Delaunay refinement (intrinsicDelaunayRefined) of a flipped
// `he` whose vertices are [0, num_vertices): `flips` made so far.
IntrinsicTriangulation refineFlipped(Halfedges& he, std::size_t num_vertices,
                                     const RefineOptions& options, const EdgeLengths& lengths,
                                     std::size_t flips);

// The triangulation `he` describes, with its statistics.
IntrinsicTriangulation finished(const Halfedges& he, const EdgeLengths& lengths, std::size_t flips,
                                std::size_t num_vertices);

}  // namespace heatgeo::core::detail
