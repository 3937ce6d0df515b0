// A cloud's neighbourhoods: every point's k nearest others, and the tangent
// frame the nearest of them give (the point-cloud Laplacian's local
// triangulations and the surface fit before them share both).
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cstdint>
#include <vector>

#include "../parallel.h"
#include "../tuning.h"
#include "heatgeo/mesh.h"
#include "kd_tree.h"

namespace heatgeo::core::detail {

inline Eigen::Vector3d point3(const Vec3& p) { return {p[0], p[1], p[2]}; }

// Runs visit(i, neighbours, squared distances) for every point with its k
// nearest others, nearest first, split over `threads`.
template <class Visit>
void forEachNeighborhood(const std::vector<Vec3>& points, std::size_t k, unsigned threads,
                         const Visit& visit) {
  const CloudAdaptor adaptor{points};
  const CloudTree tree(3, adaptor,
                       nanoflann::KDTreeSingleIndexAdaptorParams(tuning::kCloudTreeLeaf));
  const std::size_t n = points.size();
  const std::size_t want = std::min(k + 1, n);
  const std::size_t parts = std::min<std::size_t>(resolveThreads(threads), 1 + n / 4096);
  runParts(parts, [&](std::size_t part, std::size_t count) {
    const auto [begin, end] = partOf(n, part, count);
    std::vector<std::uint32_t> index(want), others;
    std::vector<double> dist2(want), other_dist2;
    for (std::size_t i = begin; i < end; ++i) {
      const std::size_t found = tree.knnSearch(points[i].data(), want, index.data(), dist2.data());
      others.clear();
      other_dist2.clear();
      for (std::size_t j = 0; j < found; ++j) {
        if (index[j] == i) continue;
        others.push_back(index[j]);
        other_dist2.push_back(dist2[j]);
      }
      if (others.size() > k) {  // i itself was not among the results (ties)
        others.resize(k);
        other_dist2.resize(k);
      }
      visit(i, others, other_dist2);
    }
  });
}

struct TangentFrame {
  Eigen::Vector3d normal, u, w;  // orthonormal; u along the largest spread
};

// The PCA frame of point i with its nearest tuning::kCloudTangentNeighbors
// of `nb` (nearest first): the k of a triangulation reach across creases and
// thin parts, which tilts a plane fit to all of them.
inline TangentFrame tangentFrame(const std::vector<Vec3>& points, std::size_t i,
                                 const std::vector<std::uint32_t>& nb) {
  const Eigen::Vector3d p = point3(points[i]);
  const std::size_t nn = std::min(nb.size(), tuning::kCloudTangentNeighbors);
  Eigen::Vector3d mean = p;
  for (std::size_t j = 0; j < nn; ++j) mean += point3(points[nb[j]]);
  mean /= static_cast<double>(nn + 1);
  Eigen::Matrix3d cov = (p - mean) * (p - mean).transpose();
  for (std::size_t j = 0; j < nn; ++j) {
    const Eigen::Vector3d d = point3(points[nb[j]]) - mean;
    cov += d * d.transpose();
  }
  // The eigenvalues come in increasing order: the normal is the first.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  return {eig.eigenvectors().col(0), eig.eigenvectors().col(2), eig.eigenvectors().col(1)};
}

}  // namespace heatgeo::core::detail
