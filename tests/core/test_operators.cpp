// Operator identities: L symmetric PSD with L·1 = 0, mass = surface area,
// div·grad = L, gradients of linear functions exact, degenerate faces finite.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

#include "heatgeo/generators.h"
#include "heatgeo/operators.h"
#include "test_support.h"

namespace heatgeo::core {
namespace {

void expectAllFinite(const SparseMatrix& m) {
  for (int k = 0; k < m.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(m, k); it; ++it) ASSERT_TRUE(std::isfinite(it.value()));
  }
}

TEST(Operators, LaplacianSymmetricWithZeroRowSums) {
  for (const Mesh& mesh : {icosphere(2), irregularSquare(12), torus(24, 12), disk(6)}) {
    const EdgeLengths lengths = edgeLengths(mesh);
    const SparseMatrix laplacian = cotanLaplacian(mesh, lengths);
    const SparseMatrix diff = laplacian - SparseMatrix(laplacian.transpose());
    EXPECT_LT(diff.norm(), 1e-12 * laplacian.norm());
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(laplacian.rows());
    EXPECT_LT((laplacian * ones).lpNorm<Eigen::Infinity>(), 1e-12 * laplacian.norm());
  }
}

TEST(Operators, LaplacianPositiveSemidefinite) {
  const Mesh mesh = irregularSquare(6, 1.0, 0.4, 7);
  const Eigen::MatrixXd dense = Eigen::MatrixXd(cotanLaplacian(mesh, edgeLengths(mesh)));
  const Eigen::VectorXd eig = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(dense).eigenvalues();
  EXPECT_GT(eig.minCoeff(), -1e-10);
  // One zero eigenvalue per component (here: one).
  EXPECT_LT(std::abs(eig[0]), 1e-10);
  EXPECT_GT(eig[1], 1e-6);
}

TEST(Operators, MassSumsToSurfaceArea) {
  const Mesh square = grid(10, 7, 2.0, 3.0);
  EXPECT_NEAR(lumpedMass(square, edgeLengths(square)).sum(), 6.0, 1e-12);
  // An inscribed polyhedron's area converges to 4πr² from below at O(h²).
  const Mesh sphere = icosphere(5, 2.0);
  const double area = lumpedMass(sphere, edgeLengths(sphere)).sum();
  EXPECT_LT(area, 16 * std::numbers::pi);
  EXPECT_NEAR(area, 16 * std::numbers::pi, 16 * std::numbers::pi * 2e-3);
}

TEST(Operators, DivergenceOfGradientIsLaplacian) {
  const Mesh mesh = torus(20, 10);
  const EdgeLengths lengths = edgeLengths(mesh);
  const RowSparseMatrix grad = gradientOperator(mesh, lengths);
  const SparseMatrix div = divergenceOperator(grad, faceAreas(lengths));
  const SparseMatrix laplacian = cotanLaplacian(mesh, lengths);
  const SparseMatrix diff = SparseMatrix(div * grad) - laplacian;
  EXPECT_LT(diff.norm(), 1e-10 * laplacian.norm());
}

TEST(Operators, GradientOfLinearFunctionIsExact) {
  // On a plane the gradient of f(x, y) = 3x - 2y has length √13 on every face,
  // whatever the local frame.
  const Mesh mesh = irregularSquare(10, 1.0, 0.35, 3);
  const RowSparseMatrix grad = gradientOperator(mesh, edgeLengths(mesh));
  Eigen::VectorXd f(static_cast<Eigen::Index>(mesh.numVertices()));
  for (std::size_t v = 0; v < mesh.numVertices(); ++v) {
    f[static_cast<Eigen::Index>(v)] = 3 * mesh.vertices[v][0] - 2 * mesh.vertices[v][1];
  }
  const Eigen::VectorXd g = grad * f;
  for (Eigen::Index i = 0; i < g.size() / 2; ++i) {
    EXPECT_NEAR(std::hypot(g[2 * i], g[2 * i + 1]), std::sqrt(13.0), 1e-9);
  }
}

TEST(Operators, DegenerateFacesStayFinite) {
  // A zero-area face (collinear corners), a face with two coincident corners,
  // and a needle, inside an otherwise regular grid.
  Mesh mesh = grid(4, 4);
  const auto n = static_cast<std::uint32_t>(mesh.vertices.size());
  mesh.vertices.push_back({0.5, 0.5, 0.0});    // n: collinear with 0 and a far vertex
  mesh.vertices.push_back({0.25, 0.0, 0.0});   // n+1: coincides with vertex 1
  mesh.vertices.push_back({0.5, 1e-13, 0.0});  // n+2: needle
  mesh.faces.push_back({0, n, 24});            // (0,0), (0.5,0.5), (1,1): collinear
  mesh.faces.push_back({1, n + 1, 6});         // coincident corners
  mesh.faces.push_back({0, 4, n + 2});         // needle along the bottom edge
  const EdgeLengths lengths = edgeLengths(mesh);
  EXPECT_GT(lengths.mollify_delta, 0);
  const SparseMatrix laplacian = cotanLaplacian(mesh, lengths);
  expectAllFinite(laplacian);
  const Eigen::VectorXd areas = faceAreas(lengths);
  EXPECT_GT(areas.minCoeff(), 0);
  const RowSparseMatrix grad = gradientOperator(mesh, lengths);
  for (int i = 0; i < grad.nonZeros(); ++i) EXPECT_TRUE(std::isfinite(grad.valuePtr()[i]));
}

TEST(Operators, NondegenerateMeshIsNotMollified) {
  const Mesh mesh = icosphere(3);
  EXPECT_EQ(edgeLengths(mesh).mollify_delta, 0.0);
}

TEST(Operators, NonmanifoldEdgeCollectsAllFaces) {
  // Three triangles around one edge (0, 1): the Laplacian is still
  // symmetric PSD with zero row sums.
  Mesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, -1, 0}, {0.5, 0, 1}};
  mesh.faces = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  const Eigen::MatrixXd dense = Eigen::MatrixXd(cotanLaplacian(mesh, edgeLengths(mesh)));
  EXPECT_LT((dense - dense.transpose()).norm(), 1e-12);
  EXPECT_LT((dense * Eigen::VectorXd::Ones(5)).norm(), 1e-12);
  const Eigen::VectorXd eig = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(dense).eigenvalues();
  EXPECT_GT(eig.minCoeff(), -1e-12);
}

TEST(Operators, MeanEdgeLengthOfGrid) {
  // A 1×1 grid of 2 cells: 4 unit-length axis edges... counted once each.
  const Mesh mesh = grid(1, 1, 1.0, 1.0);  // 4 sides + 1 diagonal
  EXPECT_NEAR(meanEdgeLength(mesh), (4 + std::sqrt(2.0)) / 5, 1e-15);
}

}  // namespace
}  // namespace heatgeo::core
