#include "point_index.h"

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

std::uint32_t PointIndex::nearest(const Vec3& query) const {
  std::uint32_t index = 0;
  double squared = 0;
  impl_->tree.knnSearch(query.data(), 1, &index, &squared);
  return index;
}

std::size_t PointIndex::bytesHeld() const {
  return sizeof(Impl) + impl_->tree.usedMemory(impl_->tree);
}

}  // namespace heatgeo::core::detail
