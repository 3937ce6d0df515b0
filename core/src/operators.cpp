#include "heatgeo/operators.h"

#include <algorithm>
#include <cmath>

#include "heatgeo/topology.h"

namespace heatgeo::core {
namespace {

double dist(const Vec3& a, const Vec3& b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

}  // namespace

double triangleArea(double a, double b, double c) {
  if (a < b) std::swap(a, b);
  if (b < c) std::swap(b, c);
  if (a < b) std::swap(a, b);
  const double p = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
  return p > 0 ? 0.25 * std::sqrt(p) : 0.0;
}

double meanEdgeLength(const Mesh& mesh) {
  std::vector<std::uint64_t> keys = sortedEdgeKeys(mesh.faces);
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  if (keys.empty()) return 0;
  double sum = 0;
  for (std::uint64_t key : keys) {
    sum += dist(mesh.vertices[key >> 32], mesh.vertices[key & 0xffffffffu]);
  }
  return sum / static_cast<double>(keys.size());
}

EdgeLengths edgeLengths(const Mesh& mesh) {
  EdgeLengths out;
  out.mean_edge_length = meanEdgeLength(mesh);
  out.lengths.resize(mesh.faces.size());
  const double eps = kMollifyEpsilon * out.mean_edge_length;
  double delta = 0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Triangle& t = mesh.faces[f];
    auto& l = out.lengths[f];
    for (int k = 0; k < 3; ++k) {
      l[k] = dist(mesh.vertices[t[(k + 1) % 3]], mesh.vertices[t[(k + 2) % 3]]);
    }
    for (int k = 0; k < 3; ++k) {
      const double slack = l[(k + 1) % 3] + l[(k + 2) % 3] - l[k];
      delta = std::max(delta, eps - slack);
    }
  }
  if (delta > 0) {
    for (auto& l : out.lengths) {
      for (double& x : l) x += delta;
    }
    out.mollify_delta = delta;
  }
  return out;
}

Eigen::VectorXd faceAreas(const EdgeLengths& lengths) {
  Eigen::VectorXd areas(static_cast<Eigen::Index>(lengths.lengths.size()));
  for (std::size_t f = 0; f < lengths.lengths.size(); ++f) {
    const auto& l = lengths.lengths[f];
    areas[static_cast<Eigen::Index>(f)] = triangleArea(l[0], l[1], l[2]);
  }
  return areas;
}

SparseMatrix cotanLaplacian(const Mesh& mesh, const EdgeLengths& lengths) {
  const auto n = static_cast<Eigen::Index>(mesh.vertices.size());
  std::vector<Eigen::Triplet<double, int>> triplets;
  triplets.reserve(mesh.faces.size() * 12 + mesh.vertices.size());
  for (Eigen::Index v = 0; v < n; ++v) triplets.emplace_back(v, v, 0.0);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Triangle& t = mesh.faces[f];
    const auto& l = lengths.lengths[f];
    const double area = triangleArea(l[0], l[1], l[2]);
    // After mollification every face has positive area; the guard only keeps
    // a broken invariant from turning into NaN.
    if (!(area > 0)) continue;
    for (int k = 0; k < 3; ++k) {
      // The angle at corner k faces edge k, which joins corners i and j.
      const double a = l[(k + 1) % 3], b = l[(k + 2) % 3], c = l[k];
      const double w = 0.5 * (a * a + b * b - c * c) / (4.0 * area);  // cot/2
      const auto i = static_cast<int>(t[(k + 1) % 3]);
      const auto j = static_cast<int>(t[(k + 2) % 3]);
      triplets.emplace_back(i, j, -w);
      triplets.emplace_back(j, i, -w);
      triplets.emplace_back(i, i, w);
      triplets.emplace_back(j, j, w);
    }
  }
  SparseMatrix laplacian(n, n);
  laplacian.setFromTriplets(triplets.begin(), triplets.end());
  laplacian.makeCompressed();
  return laplacian;
}

Eigen::VectorXd lumpedMass(const Mesh& mesh, const EdgeLengths& lengths) {
  Eigen::VectorXd mass = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(mesh.vertices.size()));
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& l = lengths.lengths[f];
    const double third = triangleArea(l[0], l[1], l[2]) / 3.0;
    for (std::uint32_t v : mesh.faces[f]) mass[v] += third;
  }
  return mass;
}

RowSparseMatrix gradientOperator(const Mesh& mesh, const EdgeLengths& lengths) {
  const auto faces = static_cast<Eigen::Index>(mesh.faces.size());
  RowSparseMatrix grad(2 * faces, static_cast<Eigen::Index>(mesh.vertices.size()));
  grad.reserve(Eigen::VectorXi::Constant(2 * faces, 3));
  for (Eigen::Index f = 0; f < faces; ++f) {
    const Triangle& t = mesh.faces[static_cast<std::size_t>(f)];
    const auto& l = lengths.lengths[static_cast<std::size_t>(f)];
    const double area = triangleArea(l[0], l[1], l[2]);
    // Corner 0 at the origin, corner 1 at (l2, 0), corner 2 at (x, y), y > 0.
    const double l0 = l[0], l1 = l[1], l2 = l[2];
    double px[3] = {0, l2, 0}, py[3] = {0, 0, 0};
    if (area > 0 && l2 > 0) {
      px[2] = (l2 * l2 + l1 * l1 - l0 * l0) / (2 * l2);
      py[2] = 2 * area / l2;
    }
    // ∇φ_i = rot90(p_k - p_j) / (2A) for corners (i, j, k) counterclockwise.
    const double inv2a = area > 0 ? 1.0 / (2 * area) : 0.0;
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3, k = (i + 2) % 3;
      const double ex = px[k] - px[j], ey = py[k] - py[j];
      grad.insert(2 * f, t[i]) = -ey * inv2a;
      grad.insert(2 * f + 1, t[i]) = ex * inv2a;
    }
  }
  grad.makeCompressed();
  return grad;
}

SparseMatrix divergenceOperator(const RowSparseMatrix& gradient, const Eigen::VectorXd& areas) {
  Eigen::VectorXd weights(gradient.rows());
  for (Eigen::Index f = 0; f < areas.size(); ++f) {
    weights[2 * f] = weights[2 * f + 1] = areas[f];
  }
  SparseMatrix div = gradient.transpose() * weights.asDiagonal();
  div.makeCompressed();
  return div;
}

}  // namespace heatgeo::core
