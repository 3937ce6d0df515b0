// A point on a triangle mesh's surface, as a face and barycentric weights.
#pragma once

#include <array>
#include <cstdint>

namespace heatgeo::core {

// A point on the surface: a face and barycentric weights on its three
// corners, in the order of the face's vertices. Weights must be finite and
// nonnegative; they are normalized to sum to 1.
struct SurfacePoint {
  std::uint32_t face = 0;
  std::array<double, 3> bary{1.0, 0.0, 0.0};
};

}  // namespace heatgeo::core
