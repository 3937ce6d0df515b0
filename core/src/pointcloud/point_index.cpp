#include "point_index.h"

#include <cmath>
#include <vector>

#include "kd_tree.h"

namespace heatgeo::core::detail {

struct PointIndex::Impl {
  CloudAdaptor adaptor;
  CloudTree tree;
  explicit Impl(const std::vector<Vec3>& points)
      : adaptor{points}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(tuning::kCloudTreeLeaf)) {}
};

PointIndex::PointIndex(const std::vector<Vec3>& points) : impl_(std::make_unique<Impl>(points)) {}
PointIndex::~PointIndex() = default;

PointIndex::Hit PointIndex::nearestHit(const Vec3& query) const {
  Hit hit;
  impl_->tree.knnSearch(query.data(), 1, &hit.index, &hit.squared_distance);
  // nanoflann keeps the first of equally near points it visits, not the
  // lowest index: gather every point at that distance (coincident cloud
  // points, a query on a bisector) and take the lowest. The radius search
  // keeps distances strictly below its radius, hence the next double up.
  const double radius = std::nextafter(hit.squared_distance, HUGE_VAL);
  std::vector<std::pair<std::uint32_t, double>> ties;
  impl_->tree.radiusSearch(query.data(), radius, ties, nanoflann::SearchParams(32, 0, false));
  for (const auto& [index, squared] : ties) {
    if (squared == hit.squared_distance && index < hit.index) hit.index = index;
  }
  return hit;
}

std::size_t PointIndex::bytesHeld() const {
  return sizeof(Impl) + impl_->tree.usedMemory(impl_->tree);
}

}  // namespace heatgeo::core::detail
