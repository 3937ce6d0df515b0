// The intrinsic Delaunay triangulation of a mesh: the same vertices, edges
// flipped on their intrinsic lengths until every interior edge is locally
// Delaunay (the opposite angles sum to at most π). Its cotan Laplacian has
// nonnegative weights, so it satisfies the maximum principle and M + tL is an
// M-matrix, whatever the input's triangle quality. Bobenko & Springborn, "A
// Discrete Laplace-Beltrami Operator for Simplicial Surfaces", 2007; Fisher,
// Springborn, Schröder, Bobenko, "An Algorithm for the Construction of
// Intrinsic Delaunay Triangulations with Applications to Digital Geometry
// Processing", 2006; Sharp, Soliman, Crane, "Navigating Intrinsic
// Triangulations", 2019.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "heatgeo/mesh.h"
#include "heatgeo/operators.h"
#include "heatgeo/topology.h"

namespace heatgeo::core {

struct IntrinsicTriangulation {
  // Faces over the input's vertices, then any inserted ones (a face may
  // repeat no vertex, except after intrinsicDelaunayGlued with loops; faces may share
  // more than one edge, as intrinsic triangulations can).
  std::vector<Triangle> faces;
  EdgeLengths lengths;  // lengths[f][k]: the edge opposite corner k of faces[f]
  // Each edge's key (min << 32 | max), unsorted: an edge between two faces
  // once, a boundary edge once, an edge of three or more faces or between
  // inconsistently oriented ones once per face. Half of what sorting the
  // faces' edges would handle, for an operator's sparsity pattern.
  std::vector<std::uint64_t> edges;
  std::size_t flips = 0;
  // Interior edges still not Delaunay when the flip budget ran out (0 unless
  // the input is pathological) or whose flip was refused (it would have made
  // a face with a repeated vertex).
  std::size_t non_delaunay_edges = 0;

  // Refinement (intrinsicDelaunayRefined) only. Vertices are the input's
  // [0, n) followed by the inserted ones [n, num_vertices).
  bool refined = false;     // false: min_bad_fraction kept the flips' triangulation
  double bad_fraction = 0;  // faces under the angle bound after the flips
  std::size_t num_vertices = 0;
  std::size_t inserted = 0;
  std::vector<std::uint32_t> inserted_on_boundary;  // inserted vertices that split a boundary edge
  // Faces still below the angle bound at the end, and why they were left.
  std::size_t left_small_cone = 0;  // a corner at a vertex of total angle < 60°
  std::size_t left_small = 0;       // circumradius, or the boundary edge it would
                                    // split, under the size floor
  std::size_t left_trace = 0;       // the circumcenter lies past a nonmanifold or
                                    // inconsistently oriented edge, or the trace failed
  std::size_t left_budget = 0;      // the inserted-vertex budget ran out
  double refine_ms = 0;             // time spent refining, after the flips
};

struct RefineOptions {
  // Faces with a smallest angle below this are refined. Chew's second
  // algorithm terminates for bounds up to about 26.5° without small input
  // angles (Shewchuk 2002); geometry-central's default is 25°.
  double min_angle_degrees = 25.0;
  // At most budget × (input vertices) + 16 vertices are inserted.
  double budget = 1.0;
  // Faces whose circumradius is below this × h are left as they are (h the
  // input's mean edge length): a floor on the new edges' lengths.
  double min_circumradius = 0.02;
  // Faces whose circumradius is above this × h are refined too, whatever
  // their angles (0: no size bound): a finer intrinsic mesh, on which a
  // smaller time step is accurate.
  double max_circumradius = 0;
  // Refine only if more than this fraction of the flipped triangulation's
  // faces have an angle below the bound (0: always). Delaunay-quality meshes
  // then keep the flips' triangulation, and their cost.
  double min_bad_fraction = 0;
};

// Flips from the input's mollified lengths (operators.h). Boundary edges,
// nonmanifold edges and edges between inconsistently oriented faces are never
// flipped. Terminates on every input: the flip count is capped at
// 50 × (number of edges) + 1000, and an edge counts as non-Delaunay only when
// its cotangent sum is below -1e-12 (so round-off cannot cycle).
// `sorted`: sortedHalfedges(mesh.faces) (topology.h), if the caller has it.
IntrinsicTriangulation intrinsicDelaunay(const Mesh& mesh, const EdgeLengths& lengths,
                                         const SortedHalfedges* sorted = nullptr);

// intrinsicDelaunay, then intrinsic Delaunay refinement (Chew's second
// algorithm, intrinsically: Sharp, Soliman, Crane 2019, Sec. 5.2): while a
// face has an angle below the bound, its circumcenter is found by tracing a
// straight line across the unfolded triangulation from the face's centroid
// and inserted as a new vertex (into the face or edge it lands in), then
// edges are flipped back to Delaunay. A trace that reaches a boundary edge
// splits that edge at its midpoint instead. The input's vertices stay
// vertices (with their indices), so a function on the refined triangulation
// is read back at them directly. Never splits or crosses nonmanifold or
// inconsistently oriented edges. Terminates on every input: the insertions
// are capped by the budget and the flips as in intrinsicDelaunay, and a face
// is skipped (counted in left_*) rather than refined wherever the guards
// say (see RefineOptions and IntrinsicTriangulation).
IntrinsicTriangulation intrinsicDelaunayRefined(const Mesh& mesh, const EdgeLengths& lengths,
                                                const RefineOptions& options = {},
                                                const SortedHalfedges* sorted = nullptr);

// Flips to intrinsic Delaunay on a triangulation whose gluing is given
// rather than read from shared vertex pairs: twins[3f + k] is the halfedge
// glued to the side from corner k to corner k + 1 of face f (a tufted cover,
// tufted.h). A side whose twin is negative, out of range, not glued back,
// in its own face or running the same way is never flipped. With
// `allow_loops` it makes loops: a boundary edge's front and back, glued
// copies of one obtuse triangle, become Delaunay only by an edge from the
// apex to itself, so faces may then repeat a vertex (their loop edge carries
// no Laplacian weight). Point clouds take it (a cloud of bull.off's vertices,
// its soup's repeated triangles kept and no loops: 11840 edges left
// non-Delaunay, 7.4% mean relative error; each triangle once and loops: 2 and
// 3.1%); soups whose repeated faces glue into such pockets do not (the loop
// faces' gradients run across the true one: sphere966 as a soup 2.62%
// with loops, 2.15% without). Terminates as intrinsicDelaunay; num_vertices
// is copied to the result. With `refine` (and without `allow_loops`:
// Error(kInvalidInput)), the flips are followed by intrinsicDelaunayRefined's
// refinement, min_bad_fraction ignored: a small point cloud's cover.
IntrinsicTriangulation intrinsicDelaunayGlued(const std::vector<Triangle>& faces,
                                              const EdgeLengths& lengths,
                                              const std::vector<std::int64_t>& twins,
                                              std::size_t num_vertices, bool allow_loops = false,
                                              const RefineOptions* refine = nullptr);

// The smallest corner angle of each face, in radians (for tests).
std::vector<double> minimumAngles(const EdgeLengths& lengths);

// Sum of the cotangents opposite each interior edge of `faces` (for tests):
// one value per interior edge, each ≥ 0 on a Delaunay triangulation.
std::vector<double> interiorCotanSums(const std::vector<Triangle>& faces,
                                      const EdgeLengths& lengths);

}  // namespace heatgeo::core
