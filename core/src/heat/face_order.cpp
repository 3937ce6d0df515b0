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

namespace {

// Faces [begin, end) of `faces`, all with corners in rows [lo, hi): the row
// r with every corner below r, or every corner at or above it, for at least
// kFaceSplitMinSidePercent of them on each side and the fewest straddling
// r. They are then reordered stably into those three runs; returns
// {low_end, high_end} (absolute indices), or {0, 0} when more than
// kMaxStraddling of them straddle. In the factors' order (nested dissection
// or minimum degree) few do.
std::pair<std::size_t, std::size_t> bestFaceSplit(std::vector<Triangle>& faces,
                                                  std::vector<Frame>& frames, std::size_t begin,
                                                  std::size_t end, std::size_t lo, std::size_t hi) {
  const std::size_t nf = end - begin, n = hi - lo;
  if (nf < 2 || n < 2) return {0, 0};
  // below[r - lo]: faces whose largest corner is below r; smallest_below[r -
  // lo]: faces whose smallest corner is below r.
  std::vector<std::size_t> below(n + 1, 0), smallest_below(n + 1, 0);
  for (std::size_t f = begin; f < end; ++f) {
    const Triangle& t = faces[f];
    ++below[std::size_t{std::max({t[0], t[1], t[2]})} - lo + 1];
    ++smallest_below[std::size_t{std::min({t[0], t[1], t[2]})} - lo + 1];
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
  const auto r = static_cast<std::uint32_t>(best_r + lo);
  for (int run = 0; run < 3; ++run) {
    for (std::size_t f = begin; f < end; ++f) {
      const Triangle& t = faces[f];
      const int side = std::max({t[0], t[1], t[2]}) < r    ? 0
                       : std::min({t[0], t[1], t[2]}) >= r ? 1
                                                           : 2;
      if (side != run) continue;
      sorted_faces.push_back(t);
      sorted_frames.push_back(frames[f]);
    }
  }
  std::copy(sorted_faces.begin(), sorted_faces.end(), faces.begin() + begin);
  std::copy(sorted_frames.begin(), sorted_frames.end(), frames.begin() + begin);
  return {begin + below[best_r], begin + nf - best_straddling};
}

// Splits node `index` (rows [lo, hi)) and its children, `levels` deep.
void splitNode(HeatSolver::Impl::FaceRuns& runs, std::size_t index, std::vector<Triangle>& faces,
               std::vector<Frame>& frames, std::size_t lo, std::size_t hi, int levels) {
  if (levels <= 0) return;
  const std::size_t begin = runs.nodes[index].begin, end = runs.nodes[index].end;
  const auto [low_end, high_end] = bestFaceSplit(faces, frames, begin, end, lo, hi);
  if (high_end == 0) return;
  // The split row: the low run's corners lie below it, the high run's at or above.
  std::uint32_t row = static_cast<std::uint32_t>(hi);
  for (std::size_t f = low_end; f < high_end; ++f) {
    row = std::min({row, faces[f][0], faces[f][1], faces[f][2]});
  }
  const int low = static_cast<int>(runs.nodes.size());
  runs.nodes.push_back({.begin = begin, .end = low_end, .straddle = low_end});
  runs.nodes.push_back({.begin = low_end, .end = high_end, .straddle = high_end});
  runs.nodes[index].low = low;
  runs.nodes[index].high = low + 1;
  runs.nodes[index].straddle = high_end;
  splitNode(runs, static_cast<std::size_t>(low), faces, frames, lo, row, levels - 1);
  splitNode(runs, static_cast<std::size_t>(low + 1), faces, frames, row, hi, levels - 1);
}

}  // namespace

HeatSolver::Impl::FaceRuns splitFaces(std::vector<Triangle>& faces, std::vector<Frame>& frames,
                                      std::size_t n, int levels) {
  HeatSolver::Impl::FaceRuns runs;
  runs.nodes.push_back({.begin = 0, .end = faces.size(), .straddle = faces.size()});
  splitNode(runs, 0, faces, frames, 0, n, levels);
  if (!runs.split()) runs.nodes.clear();
  return runs;
}

}  // namespace heatgeo::core::heat
