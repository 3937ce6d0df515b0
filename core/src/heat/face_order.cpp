// The order in which the field step visits faces (prepare sets it once).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "heat/solver_impl.h"
#include "tuning.h"

namespace heatgeo::core::heat {

using Frame = HeatSolver::Impl::FaceFrame;

// A counting sort by the sum of the corners' rows (stable: ties keep their
// order). Faces then come in about the order of their rows, and the field
// step's reads and writes of the per-vertex work vectors move through them
// in order (docs/performance-solver.md#field-step).
void sortFacesByRank(std::vector<Triangle>& faces, std::vector<Frame>& frames, std::size_t n) {
  std::vector<std::size_t> start(3 * n + 1, 0);
  for (const Triangle& t : faces) ++start[std::size_t{t[0]} + t[1] + t[2] + 1];
  for (std::size_t k = 0; k < 3 * n; ++k) start[k + 1] += start[k];
  std::vector<Triangle> sorted_faces(faces.size());
  std::vector<Frame> sorted_frames;
  sorted_frames.reserve(frames.size());
  std::vector<std::uint32_t> order(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Triangle& t = faces[f];
    order[start[std::size_t{t[0]} + t[1] + t[2]]++] = static_cast<std::uint32_t>(f);
  }
  for (std::size_t i = 0; i < order.size(); ++i) {
    sorted_faces[i] = faces[order[i]];
    sorted_frames.push_back(frames[order[i]]);
  }
  faces = std::move(sorted_faces);
  frames = std::move(sorted_frames);
}

// The row r with every corner below r, or every corner at or above it, for
// at least kFaceSplitMinSidePercent of the faces on each side and the fewest
// straddling r. Faces (and frames) are then reordered stably into those
// three runs; returns {low_end, high_end}, or {} when more than
// kMaxStraddling of them straddle. In the factors' order (nested dissection
// or minimum degree) few do.
std::pair<std::size_t, std::size_t> bestFaceSplit(std::vector<Triangle>& faces,
                                                  std::vector<Frame>& frames, std::size_t n) {
  const std::size_t nf = faces.size();
  if (nf < 2 || n < 2) return {0, 0};
  // below[r]: faces whose largest corner is below r; smallest_below[r]:
  // faces whose smallest corner is below r.
  std::vector<std::size_t> below(n + 1, 0), smallest_below(n + 1, 0);
  for (const Triangle& t : faces) {
    ++below[std::size_t{std::max({t[0], t[1], t[2]})} + 1];
    ++smallest_below[std::size_t{std::min({t[0], t[1], t[2]})} + 1];
  }
  for (std::size_t r = 0; r < n; ++r) {
    below[r + 1] += below[r];
    smallest_below[r + 1] += smallest_below[r];
  }
  constexpr std::size_t kMinSide = tuning::kFaceSplitMinSidePercent;
  std::size_t best_r = 0, best_straddling = nf;
  for (std::size_t r = 1; r < n; ++r) {
    const std::size_t low = below[r], high = nf - smallest_below[r];
    if (100 * low < kMinSide * nf || 100 * high < kMinSide * nf) continue;
    if (nf - low - high < best_straddling) {
      best_straddling = nf - low - high;
      best_r = r;
    }
  }
  if (best_r == 0 ||
      static_cast<double>(best_straddling) > tuning::kMaxStraddling * static_cast<double>(nf)) {
    return {0, 0};
  }
  std::vector<Triangle> sorted_faces;
  std::vector<Frame> sorted_frames;
  sorted_faces.reserve(nf);
  sorted_frames.reserve(nf);
  const auto r = static_cast<std::uint32_t>(best_r);
  for (int run = 0; run < 3; ++run) {
    for (std::size_t f = 0; f < nf; ++f) {
      const Triangle& t = faces[f];
      const int side = std::max({t[0], t[1], t[2]}) < r    ? 0
                       : std::min({t[0], t[1], t[2]}) >= r ? 1
                                                           : 2;
      if (side != run) continue;
      sorted_faces.push_back(t);
      sorted_frames.push_back(frames[f]);
    }
  }
  faces = std::move(sorted_faces);
  frames = std::move(sorted_frames);
  return {below[best_r], nf - best_straddling};
}

}  // namespace heatgeo::core::heat
