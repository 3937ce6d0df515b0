// A nanoflann k-d tree over a cloud's points (read in place, not copied):
// the point-cloud Laplacian's neighbourhoods and PointIndex both search one.
#pragma once

#include <cstdint>
#include <nanoflann.hpp>
#include <vector>

#include "../tuning.h"
#include "heatgeo/mesh.h"

namespace heatgeo::core::detail {

struct CloudAdaptor {
  const std::vector<Vec3>& points;
  std::size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return points[i][d]; }
  template <class Box>
  bool kdtree_get_bbox(Box& /*box*/) const {
    return false;  // nanoflann computes the bounds itself
  }
};

using CloudTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, CloudAdaptor>,
                                        CloudAdaptor, 3, std::uint32_t>;

}  // namespace heatgeo::core::detail
