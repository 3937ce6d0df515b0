// Discrete operators of a triangle mesh, as free functions of a const mesh
// (after pmp-library's laplace.h). All are built from intrinsic edge lengths,
// so that the same code serves any triangulation whose lengths are known.
//
// Degenerate triangles. A zero-area face (collinear or coincident corners)
// has infinite cotangents. Rather than dropping such faces (which can
// disconnect the mesh) or clamping weights (which breaks positive
// semidefiniteness), we apply intrinsic mollification (Sharp & Crane, "A
// Laplacian for Nonmanifold Triangle Meshes", SGP 2020, Sec. 4.5): the
// smallest δ ≥ 0 is added to every edge length so that every face satisfies
// the triangle inequality with margin ε = kMollifyEpsilon·h. This changes
// nothing on a mesh without near-degenerate faces (δ = 0) and keeps every
// cotangent finite on any input, needles and slivers included.
//
// Nonmanifold edges need no special case: every operator is a sum of per-face
// terms, so an edge shared by three or more faces simply collects all of
// them, and the Laplacian stays symmetric positive semidefinite.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <array>
#include <cstdint>
#include <vector>

#include "heatgeo/mesh.h"

namespace heatgeo::core {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;
using RowSparseMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;

// Margin of the triangle inequality after mollification, relative to the
// mean edge length.
inline constexpr double kMollifyEpsilon = 1e-6;

// Per-face intrinsic edge lengths: lengths[f][k] is the length of the edge
// opposite corner k of face f (between corners k+1 and k+2).
struct EdgeLengths {
  std::vector<std::array<double, 3>> lengths;
  double mean_edge_length = 0;  // h, over unique edges, before mollification
  double mollify_delta = 0;     // δ added to every length
};

// Lengths from the vertex positions, then mollified as described above.
EdgeLengths edgeLengths(const Mesh& mesh);
// The same with h already known (meanEdgeLength below).
EdgeLengths edgeLengths(const Mesh& mesh, double mean_edge_length);

// Mean edge length over unique edges.
double meanEdgeLength(const Mesh& mesh);
// The same from the mesh's sortedEdgeKeys (topology.h), which a caller that
// needs them anyway computes once: sorting the edges is most of the cost.
double meanEdgeLength(const Mesh& mesh, const std::vector<std::uint64_t>& sorted_keys);

// The cotangent Laplacian as a positive semidefinite matrix L = -Lc:
// L_ij = -(cot α_ij + cot β_ij)/2 for an edge ij, L_ii = -Σ_j L_ij. Symmetric,
// L·1 = 0. Every diagonal entry is stored, even when zero.
SparseMatrix cotanLaplacian(const Mesh& mesh, const EdgeLengths& lengths);

// Lumped (barycentric) mass: a third of each incident face's area.
Eigen::VectorXd lumpedMass(const Mesh& mesh, const EdgeLengths& lengths);

// The area of a triangle with side lengths a, b, c (Kahan, "Miscalculating
// Area and Angles of a Needle-like Triangle": stable for needles, where the
// textbook Heron formula cancels catastrophically); 0 if the sides violate
// the triangle inequality.
double triangleArea(double a, double b, double c);

// Face areas from the intrinsic lengths (Kahan's stable Heron formula).
Eigen::VectorXd faceAreas(const EdgeLengths& lengths);

// The gradient of each corner's hat function on each face, in the face's
// own orthonormal 2D frame (as gradientOperator below), and the face's area:
// the gradient in face-corner form, which a query reads in one pass.
struct FaceGradient {
  double gx[3];
  double gy[3];
  double area;
};
std::vector<FaceGradient> faceGradients(const EdgeLengths& lengths);

// Per-face gradient of a piecewise-linear function, in each face's own
// orthonormal 2D frame (corner 0 at the origin, corner 1 on the +x axis,
// corner 2 at y > 0): rows 2f and 2f+1 are the x and y components of the
// gradient on face f. Orientation-independent, so inconsistently oriented
// and nonorientable meshes need no special care.
RowSparseMatrix gradientOperator(const Mesh& mesh, const EdgeLengths& lengths);

// Integrated divergence of a per-face vector field given in the same frames:
// div = Gᵀ·diag(A) (V × 2F), so that div·(G u) = L u. This is minus the
// paper's ∇· (which is negative semidefinite: ∇·∇ = Lc).
SparseMatrix divergenceOperator(const RowSparseMatrix& gradient, const Eigen::VectorXd& areas);

}  // namespace heatgeo::core
