// The nearest point of a cloud to a position in space: a k-d tree
// (nanoflann) over the cloud's points, for Source::kPosition on a point
// cloud, which has no surface to snap to. Immutable once built: lookups are
// const and safe from many threads.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "heatgeo/mesh.h"

namespace heatgeo::core::detail {

class PointIndex {
 public:
  // Indexes `points`, which must outlive the index (read at query time).
  explicit PointIndex(const std::vector<Vec3>& points);
  PointIndex(std::vector<Vec3>&&) = delete;  // it would outlive its points
  ~PointIndex();
  PointIndex(const PointIndex&) = delete;
  PointIndex& operator=(const PointIndex&) = delete;

  struct Hit {
    std::uint32_t index = 0;
    double squared_distance = 0;
  };
  // The point nearest `query` (the lowest index among ties, as a brute-force
  // scan in index order finds it); `query` must have finite coordinates.
  Hit nearestHit(const Vec3& query) const;
  std::uint32_t nearest(const Vec3& query) const { return nearestHit(query).index; }
  std::size_t bytesHeld() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace heatgeo::core::detail
