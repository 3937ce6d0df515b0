#include "point_index.h"

#include <nanoflann.hpp>

namespace heatgeo::core::detail {

namespace {

struct Adaptor {
  const std::vector<Vec3>& points;
  std::size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return points[i][d]; }
  template <class Box>
  bool kdtree_get_bbox(Box& /*box*/) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Adaptor>,
                                                 Adaptor, 3, std::uint32_t>;

}  // namespace

struct PointIndex::Impl {
  Adaptor adaptor;
  Tree tree;
  explicit Impl(const std::vector<Vec3>& points)
      : adaptor{points}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {}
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
