// A point cloud's local triangulations, computed once for its report and
// its preparation (point_cloud.h).
#include "../tuning.h"
#include "heatgeo/point_cloud.h"
#include "heatgeo/topology.h"

namespace heatgeo::core {

std::shared_ptr<const CloudTriangulation> triangulateCloud(const Mesh& cloud, unsigned threads) {
  validatePointCloud(cloud);
  auto out = std::make_shared<CloudTriangulation>();
  out->soup = localTriangulationSoup(cloud.vertices, tuning::kCloudNeighbors, threads);
  out->components = connectedComponents(cloud.vertices.size(), out->soup.faces).count;
  return out;
}

}  // namespace heatgeo::core
