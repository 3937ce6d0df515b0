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
  return meanEdgeLength(mesh, sortedEdgeKeys(mesh.faces));
}

double meanEdgeLength(const Mesh& mesh, const std::vector<std::uint64_t>& sorted_keys) {
  double sum = 0;
  std::size_t edges = 0;
  for (std::size_t i = 0; i < sorted_keys.size(); ++i) {
    if (i > 0 && sorted_keys[i] == sorted_keys[i - 1]) continue;  // each edge once
    const std::uint64_t key = sorted_keys[i];
    sum += dist(mesh.vertices[key >> 32], mesh.vertices[key & 0xffffffffu]);
    ++edges;
  }
  return edges ? sum / static_cast<double>(edges) : 0.0;
}

EdgeLengths edgeLengths(const Mesh& mesh) {
  return edgeLengths(mesh, meanEdgeLength(mesh));
}

EdgeLengths edgeLengths(const Mesh& mesh, double mean_edge_length) {
  EdgeLengths out;
  out.mean_edge_length = mean_edge_length;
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
  // Assembled straight into compressed columns (Eigen's setFromTriplets on
  // 12 triplets per face cost as much as all the rest of the operators): the
  // faces' half-weights keyed by edge, sorted and summed per edge, then each
  // edge written once into both of its columns.
  const std::size_t n = mesh.vertices.size();
  struct HalfWeight {
    std::uint64_t key;  // min << 32 | max
    double w;           // cot/2 of the angle facing the edge in one face
  };
  std::vector<HalfWeight> half;
  half.reserve(mesh.faces.size() * 3);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Triangle& t = mesh.faces[f];
    const auto& l = lengths.lengths[f];
    const double area = triangleArea(l[0], l[1], l[2]);
    // After mollification every face has positive area; the guard only keeps
    // a broken invariant from turning into NaN.
    if (!(area > 0)) continue;
    for (int k = 0; k < 3; ++k) {
      // The angle at corner k faces edge k, which joins corners k+1 and k+2.
      const double a = l[(k + 1) % 3], b = l[(k + 2) % 3], c = l[k];
      std::uint32_t i = t[(k + 1) % 3], j = t[(k + 2) % 3];
      if (i == j) continue;
      if (i > j) std::swap(i, j);
      half.push_back({(std::uint64_t{i} << 32) | j, 0.5 * (a * a + b * b - c * c) / (4.0 * area)});
    }
  }
  // Sorted by edge: equal keys end up adjacent (in face order) and are summed.
  std::vector<HalfWeight> sorted = keySorted(half, n, [](const HalfWeight& h) { return h.key; });
  half = {};
  std::size_t edges = 0;
  for (std::size_t e = 0; e < sorted.size(); ++e) {
    if (edges > 0 && sorted[edges - 1].key == sorted[e].key) {
      sorted[edges - 1].w += sorted[e].w;
    } else {
      sorted[edges++] = sorted[e];
    }
  }
  sorted.resize(edges);

  // Column c holds: rows a < c (edges (a, c), met in increasing a), the
  // diagonal, then rows b > c (edges (c, b), already in increasing b).
  std::vector<int> above(n, 0), below(n, 0);
  for (const HalfWeight& e : sorted) {
    ++above[e.key & 0xffffffffu];
    ++below[e.key >> 32];
  }
  SparseMatrix laplacian(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  laplacian.resizeNonZeros(static_cast<Eigen::Index>(n + 2 * edges));
  int* outer = laplacian.outerIndexPtr();
  int* inner = laplacian.innerIndexPtr();
  double* value = laplacian.valuePtr();
  outer[0] = 0;
  for (std::size_t c = 0; c < n; ++c) outer[c + 1] = outer[c] + above[c] + 1 + below[c];
  std::vector<int> upper_next(outer, outer + n);  // next free slot above the diagonal
  std::vector<int> lower_next(n);
  for (std::size_t c = 0; c < n; ++c) {
    const int d = outer[c] + above[c];
    inner[d] = static_cast<int>(c);
    value[d] = 0;
    lower_next[c] = d + 1;
  }
  for (const HalfWeight& e : sorted) {
    const auto a = static_cast<std::size_t>(e.key >> 32),
               b = static_cast<std::size_t>(e.key & 0xffffffffu);
    const int in_b = upper_next[b]++;  // row a of column b
    inner[in_b] = static_cast<int>(a);
    value[in_b] = -e.w;
    const int in_a = lower_next[a]++;  // row b of column a
    inner[in_a] = static_cast<int>(b);
    value[in_a] = -e.w;
    value[outer[a] + above[a]] += e.w;
    value[outer[b] + above[b]] += e.w;
  }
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

std::vector<FaceGradient> faceGradients(const EdgeLengths& lengths) {
  std::vector<FaceGradient> out(lengths.lengths.size());
  for (std::size_t f = 0; f < out.size(); ++f) {
    const auto& l = lengths.lengths[f];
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
    FaceGradient& g = out[f];
    g.area = area;
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3, k = (i + 2) % 3;
      g.gx[i] = -(py[k] - py[j]) * inv2a;
      g.gy[i] = (px[k] - px[j]) * inv2a;
    }
  }
  return out;
}

RowSparseMatrix gradientOperator(const Mesh& mesh, const EdgeLengths& lengths) {
  const auto faces = static_cast<Eigen::Index>(mesh.faces.size());
  RowSparseMatrix grad(2 * faces, static_cast<Eigen::Index>(mesh.vertices.size()));
  grad.reserve(Eigen::VectorXi::Constant(2 * faces, 3));
  const std::vector<FaceGradient> corners = faceGradients(lengths);
  for (Eigen::Index f = 0; f < faces; ++f) {
    const Triangle& t = mesh.faces[static_cast<std::size_t>(f)];
    const FaceGradient& g = corners[static_cast<std::size_t>(f)];
    for (int i = 0; i < 3; ++i) {
      grad.coeffRef(2 * f, t[i]) += g.gx[i];
      grad.coeffRef(2 * f + 1, t[i]) += g.gy[i];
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
