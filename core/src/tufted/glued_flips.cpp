// intrinsicDelaunayGlued (intrinsic.h): the flips of intrinsic.cpp on a
// gluing given explicitly, as a tufted cover's.
#include "heatgeo/error.h"
#include "heatgeo/intrinsic.h"
#include "intrinsic_halfedges.h"

namespace heatgeo::core {

using detail::finished;
using detail::flipAll;
using detail::Halfedges;
using detail::unglued;

IntrinsicTriangulation intrinsicDelaunayGlued(const std::vector<Triangle>& faces,
                                              const EdgeLengths& lengths,
                                              const std::vector<std::int64_t>& twins,
                                              std::size_t num_vertices, bool allow_loops,
                                              const RefineOptions* refine) {
  const std::size_t nh = faces.size() * 3;
  if (lengths.lengths.size() != faces.size() || twins.size() != nh) {
    throw Error(ErrorCode::kInvalidInput,
                "glued triangulation: faces, lengths and twins differ in size");
  }
  if (refine != nullptr && allow_loops) {
    throw Error(ErrorCode::kInvalidInput,
                "glued triangulation: refinement needs faces of three distinct corners (no loops)");
  }
  Halfedges he = unglued(faces, lengths);
  for (std::size_t h = 0; h < nh; ++h) {
    // Only a proper gluing (twin of twin is itself, another face, the other
    // way) is flippable; anything else stays blocked.
    const auto t = static_cast<std::size_t>(twins[h]);
    if (twins[h] < 0 || t >= nh || twins[t] != static_cast<std::int64_t>(h) || t / 3 == h / 3 ||
        he.tail[h] != he.head(t) || he.head(h) != he.tail[t]) {
      continue;
    }
    he.twin[h] = twins[h];
  }
  std::size_t flips = 0;
  flipAll(he, flips, allow_loops);
  if (refine != nullptr) return detail::refineFlipped(he, num_vertices, *refine, lengths, flips);
  return finished(he, lengths, flips, num_vertices);
}
}  // namespace heatgeo::core
