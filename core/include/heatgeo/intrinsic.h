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
#include <vector>

#include "heatgeo/mesh.h"
#include "heatgeo/operators.h"

namespace heatgeo::core {

struct IntrinsicTriangulation {
  // Faces over the input's vertices (a face may repeat no vertex; faces may
  // share more than one edge, as intrinsic triangulations can).
  std::vector<Triangle> faces;
  EdgeLengths lengths;  // lengths[f][k]: the edge opposite corner k of faces[f]
  std::size_t flips = 0;
  // Interior edges still not Delaunay when the flip budget ran out (0 unless
  // the input is pathological) or whose flip was refused (it would have made
  // a face with a repeated vertex).
  std::size_t non_delaunay_edges = 0;
};

// Flips from the input's mollified lengths (operators.h). Boundary edges,
// nonmanifold edges and edges between inconsistently oriented faces are never
// flipped. Terminates on every input: the flip count is capped at
// 50 × (number of edges) + 1000, and an edge counts as non-Delaunay only when
// its cotangent sum is below -1e-12 (so round-off cannot cycle).
IntrinsicTriangulation intrinsicDelaunay(const Mesh& mesh, const EdgeLengths& lengths);

// Sum of the cotangents opposite each interior edge of `faces` (for tests):
// one value per interior edge, each ≥ 0 on a Delaunay triangulation.
std::vector<double> interiorCotanSums(const std::vector<Triangle>& faces,
                                      const EdgeLengths& lengths);

}  // namespace heatgeo::core
