// A point cloud's local triangulations, computed once for its report and
// its preparation (point_cloud.h).
#include <cstring>

#include "../tuning.h"
#include "heatgeo/point_cloud.h"
#include "heatgeo/topology.h"

namespace heatgeo::core {

namespace {

// FNV-1a over the coordinates' bytes: tells one cloud from another.
std::uint64_t fingerprintOf(const std::vector<Vec3>& points) {
  std::uint64_t h = 1469598103934665603ull;
  for (const Vec3& p : points) {
    for (double x : p) {
      std::uint64_t bits;
      std::memcpy(&bits, &x, sizeof bits);
      for (int b = 0; b < 8; ++b) h = (h ^ ((bits >> (8 * b)) & 0xffu)) * 1099511628211ull;
    }
  }
  return h;
}

}  // namespace

bool CloudTriangulation::isOf(const std::vector<Vec3>& points) const {
  return soup.vertices.size() == points.size() && fingerprint == fingerprintOf(points);
}

std::shared_ptr<const CloudTriangulation> triangulateCloud(const Mesh& cloud, unsigned threads) {
  validatePointCloud(cloud);
  auto out = std::make_shared<CloudTriangulation>();
  out->fingerprint = fingerprintOf(cloud.vertices);
  out->soup = localTriangulationSoup(fitPointsToSurface(cloud.vertices, threads),
                                     tuning::kCloudNeighbors, threads);
  out->components = connectedComponents(cloud.vertices.size(), out->soup.faces).count;
  return out;
}

}  // namespace heatgeo::core
