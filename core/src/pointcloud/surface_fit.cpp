// Each cloud point moved onto a quadratic fit of its neighbourhood before
// the local triangulations (point_cloud.h: fitPointsToSurface).
#include <Eigen/Cholesky>
#include <cmath>

#include "heatgeo/point_cloud.h"
#include "neighborhoods.h"

namespace heatgeo::core {

std::vector<Vec3> fitPointsToSurface(const std::vector<Vec3>& points, unsigned threads) {
  using Basis = Eigen::Matrix<double, 6, 1>;
  std::vector<Vec3> out = points;
  detail::forEachNeighborhood(
      points, tuning::kCloudFitNeighbors, threads,
      [&](std::size_t i, const std::vector<std::uint32_t>& nb, const std::vector<double>& dist2) {
        if (nb.size() < tuning::kCloudFitNeighbors) return;  // too few to fit six terms well
        const Eigen::Vector3d p = detail::point3(points[i]);
        const detail::TangentFrame f = detail::tangentFrame(points, i, nb);
        // Height over the tangent plane through p, z = c·(1, x, y, x², xy, y²),
        // by least squares with Gaussian weights that fade out towards the
        // farthest neighbour, p itself at weight 1.
        const double width2 = tuning::kCloudFitWidth * tuning::kCloudFitWidth * dist2.back();
        Eigen::Matrix<double, 6, 6> normal = Eigen::Matrix<double, 6, 6>::Zero();
        Basis rhs = Basis::Zero();
        normal(0, 0) = 1;
        for (std::size_t j = 0; j < nb.size(); ++j) {
          const Eigen::Vector3d d = detail::point3(points[nb[j]]) - p;
          const double x = d.dot(f.u), y = d.dot(f.w), weight = std::exp(-dist2[j] / width2);
          Basis b;
          b << 1, x, y, x * x, x * y, y * y;
          normal.noalias() += weight * b * b.transpose();
          rhs += (weight * d.dot(f.normal)) * b;
        }
        const Basis c = normal.ldlt().solve(rhs);
        if (!std::isfinite(c[0])) return;  // a degenerate neighbourhood keeps its point
        const Eigen::Vector3d q = p + c[0] * f.normal;
        out[i] = {q[0], q[1], q[2]};
      });
  return out;
}

}  // namespace heatgeo::core
